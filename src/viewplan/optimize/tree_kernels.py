"""Compiled (numba) steps of the 2^d-tree search (:mod:`viewplan.optimize.tree`).

A sample of the tree costs one bisection (:func:`split_box`, then
:func:`set_mid_corners` once the mid-plane corners are looked up) and the scoring of the
boxes it completes (:func:`push_box_gains`): a few calls here instead of a few dozen
numpy calls on rows of 2-64 numbers. Boxes are integer boxes ``[lo, hi]`` on the
grid of ``2**GRID_BITS`` steps a side, their corners numbered as the rows of
``itertools.product((0, 1), repeat=d)``: corner ``c`` takes ``hi[t]`` along axis ``t``
when bit ``d - 1 - t`` of ``c`` is set, else ``lo[t]``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

import numpy as np
from numba import njit

from viewplan.optimize import region_kernels, region_queue

Array = np.ndarray[Any, Any]
_F = TypeVar("_F", bound=Callable[..., Any])


def _compiled(function: _F) -> _F:
    """``numba.njit(cache=True)``, typed for mypy (numba ships no type hints)."""
    return cast(_F, njit(cache=True)(function))


@_compiled
def split_box(
    box: int, first: int, box_lo: Array, box_hi: Array, box_corners: Array, box_owner: Array,
    mid_keys: Array,
) -> int:  # fmt: skip
    """Bisect ``box`` across its first longest side into rows ``first`` (lower half) and
    ``first + 1`` (upper half) of ``box_lo``, ``box_hi``, ``box_corners`` (vertex ids,
    copied from the parent: the caller sets the mid-plane ones) and ``box_owner``;
    ``box`` is marked dead either way.

    Returns the axis, and writes the grid keys of the 2^(d-1) mid-plane corners, in
    corner order, into ``mid_keys`` (2^(d-1), d); -1 (nothing written) when the side is
    shorter than 2 grid steps.
    """
    box_owner[box] = -1
    d = box_lo.shape[1]
    axis, longest = 0, box_hi[box, 0] - box_lo[box, 0]
    for t in range(1, d):
        side = box_hi[box, t] - box_lo[box, t]
        if side > longest:
            axis, longest = t, side
    if longest < 2:
        return -1
    middle = (box_lo[box, axis] + box_hi[box, axis]) // 2
    upper = first + 1
    for t in range(d):
        box_lo[first, t] = box_lo[upper, t] = box_lo[box, t]
        box_hi[first, t] = box_hi[upper, t] = box_hi[box, t]
    box_hi[first, axis] = box_lo[upper, axis] = middle
    for c in range(box_corners.shape[1]):
        box_corners[first, c] = box_corners[upper, c] = box_corners[box, c]
    box_owner[first], box_owner[upper] = first, upper
    bit = 1 << (d - 1 - axis)
    row = 0
    for c in range(box_corners.shape[1]):
        if c & bit:
            for t in range(d):
                high = c & (1 << (d - 1 - t))
                mid_keys[row, t] = box_hi[box, t] if high else box_lo[box, t]
            mid_keys[row, axis] = middle
            row += 1
    return axis


@_compiled
def set_mid_corners(box_corners: Array, first: int, columns: Array, vertices: Array) -> None:
    """Set the mid-plane corners of the halves :func:`split_box` made at rows ``first``
    and ``first + 1``: ``vertices`` (h,) go to the lower half's columns ``columns[:h]``
    and to the upper half's ``columns[h:]``."""
    h = vertices.shape[0]
    for j in range(h):
        box_corners[first, columns[j]] = vertices[j]
        box_corners[first + 1, columns[h + j]] = vertices[j]


@_compiled
def push_box_gains(
    boxes: Array, box_lo: Array, box_hi: Array, box_corners: Array, vertex_values: Array,
    steps: float, F: float, L: float, nu: float, f_best: float, f_min: float, density: int,
    keys: Array, ints: Array, size: int, stamp: int, prune: float,
) -> int:  # fmt: skip
    """:func:`~viewplan.optimize.region_kernels.box_gains` of ``boxes`` (m,) pushed into
    the queue arrays ``keys``, ``ints`` (room for m more) as
    :func:`~viewplan.optimize.region_queue.push` does (a box is its own row); returns
    the new size."""
    gains = np.empty(boxes.shape[0])
    region_kernels.box_gains(
        boxes, box_lo, box_hi, box_corners, vertex_values, steps, F, L, nu, f_best, f_min,
        density, gains,
    )  # fmt: skip
    return region_queue.push(keys, ints, size, gains, boxes, boxes, stamp, prune)
