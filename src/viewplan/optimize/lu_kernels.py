"""Small dense LU factorisation with partial pivoting, compiled (numba), for the kernels
of :mod:`~viewplan.optimize.delaunay_kernels` (barycentric coordinates in the walk) and
:mod:`~viewplan.optimize.region_kernels` (circumcentres, condition bounds).

The operations and their order are those of Gaussian elimination applied to the
augmented system, so a solve here gives the same floats as eliminating ``[A | b]``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

from numba import njit

Array = Any
_F = TypeVar("_F", bound=Callable[..., Any])


def _compiled(function: _F) -> _F:
    """``numba.njit(cache=True)``, typed for mypy (numba ships no type hints)."""
    return cast(_F, njit(cache=True)(function))


@_compiled
def lu_factor(a: Array, perm: Array) -> bool:
    """In-place LU factorisation of square ``a`` with partial pivoting (``perm`` (d,)
    int: the row order, ``P a = L U`` with unit ``L`` below the diagonal and ``U`` on
    and above it); False on an exactly zero pivot."""
    d = a.shape[0]
    for i in range(d):
        perm[i] = i
    for c in range(d):
        best = c
        for r in range(c + 1, d):
            if abs(a[r, c]) > abs(a[best, c]):
                best = r
        if a[best, c] == 0.0:
            return False
        if best != c:
            for t in range(d):
                a[c, t], a[best, t] = a[best, t], a[c, t]
            perm[c], perm[best] = perm[best], perm[c]
        for r in range(c + 1, d):
            a[r, c] /= a[c, c]
            for t in range(c + 1, d):
                a[r, t] -= a[r, c] * a[c, t]
    return True


@_compiled
def lu_solve(lu: Array, perm: Array, b: Array, x: Array) -> None:
    """``x`` (d,) with ``A x = b`` from the factors ``lu``, ``perm`` of :func:`lu_factor`
    (``L y = P b``, then ``U x = y``)."""
    d = lu.shape[0]
    for r in range(d):
        acc = b[perm[r]]
        for t in range(r):
            acc -= lu[r, t] * x[t]
        x[r] = acc
    for r in range(d - 1, -1, -1):
        acc = x[r]
        for t in range(r + 1, d):
            acc -= lu[r, t] * x[t]
        x[r] = acc / lu[r, r]
