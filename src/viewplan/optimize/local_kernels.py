"""Compiled (numba) steps of the local descents of :mod:`viewplan.optimize.local`.

A Nelder–Mead iteration orders a simplex of d + 1 <= 7 vertices and reflects its worst
one: a dozen numpy calls on arrays of a few numbers, replaced by one call that follows
them operation by operation (the same numbers, bit for bit).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar, cast

from numba import njit

Array = Any
_F = TypeVar("_F", bound=Callable[..., Any])


def _compiled(function: _F) -> _F:
    """``numba.njit(cache=True)``, typed for mypy (numba ships no type hints)."""
    return cast(_F, njit(cache=True)(function))


@_compiled
def order_and_reflect(
    simplex: Array, values: Array, xtol: float, ftol: float, centroid: Array, reflected: Array
) -> bool:  # fmt: skip
    """One Nelder–Mead iteration's start on ``simplex`` (k, d) with ``values`` (k,).

    Sorts both in place by value (``values.argsort(kind="stable")``'s order; no NaN),
    then returns True if the simplex has converged (the best value not finite, every
    vertex within ``xtol`` of the best one in each coordinate, or the values within
    ``ftol``), else writes the centroid of the k - 1 best vertices (``sum(axis=0) /
    (k - 1)``) into ``centroid`` (d,) and the worst vertex reflected through it,
    ``(2 centroid - worst).clip(0, 1)``, into ``reflected`` (d,) and returns False.
    """
    k, d = simplex.shape
    for i in range(1, k):  # insertion sort: stable
        j = i
        while j > 0 and values[j - 1] > values[j]:
            values[j - 1], values[j] = values[j], values[j - 1]
            for t in range(d):
                simplex[j - 1, t], simplex[j, t] = simplex[j, t], simplex[j - 1, t]
            j -= 1
    if not math.isfinite(values[0]):
        return True
    spread = 0.0
    for i in range(1, k):
        for t in range(d):
            spread = max(spread, abs(simplex[i, t] - simplex[0, t]))
    if spread <= xtol or values[k - 1] - values[0] <= ftol:
        return True
    for t in range(d):
        total = simplex[0, t]
        for i in range(1, k - 1):
            total += simplex[i, t]
        centroid[t] = total / (k - 1)
        point = 2.0 * centroid[t] - simplex[k - 1, t]
        if point < 0.0:  # ndarray.clip(0.0, 1.0)
            point = 0.0
        elif point > 1.0:
            point = 1.0
        reflected[t] = point
    return False
