"""The region searches' priority queue: a binary heap in numpy arrays, compiled (numba).

Entries are ``(key, region, stamp, row)`` with ``key = -gain``, ordered by
``(key, region, stamp)`` as Python's heapq orders the tuples ``(key, region, stamp)``:
the pops come out in the same order as from a heapq list fed the same pushes (the
order is total up to identical entries), so a search keeps its history bit for bit.
``row`` is where the structure keeps the region: the entry is alive while
``owner[row] == region`` (a Delaunay simplex's storage row and the triangulation's
row -> id table; a tree box's index and an index table with -1 for dead boxes), so
the queue tests liveness without calling back into Python.

A stale entry (``stamp`` older than the current one) holds an upper bound of its
region's gain; :meth:`RegionQueue.head` hands back a batch of stale alive regions for
the caller to re-score (the model lives in Python) and push again.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

import numpy as np
from numba import njit

Array = np.ndarray[Any, Any]
_F = TypeVar("_F", bound=Callable[..., Any])

FOUND = 0  # head: an exact alive entry is at the top
STALE = 1  # head: stale alive regions were popped for re-scoring
EMPTY = 2  # head: nothing alive is left
STALE_BATCH = 16  # stale regions re-scored together


def _compiled(function: _F) -> _F:
    """``numba.njit(cache=True)``, typed for mypy (numba ships no type hints)."""
    return cast(_F, njit(cache=True)(function))


@_compiled
def _before(keys: Array, ints: Array, a: int, b: int) -> bool:
    """Whether entry ``a`` sorts before entry ``b``: (key, region, stamp) lexicographic."""
    if keys[a] != keys[b]:
        return bool(keys[a] < keys[b])
    if ints[a, 0] != ints[b, 0]:
        return bool(ints[a, 0] < ints[b, 0])
    return bool(ints[a, 1] < ints[b, 1])


@_compiled
def _swap(keys: Array, ints: Array, a: int, b: int) -> None:
    keys[a], keys[b] = keys[b], keys[a]
    for c in range(3):
        ints[a, c], ints[b, c] = ints[b, c], ints[a, c]


@_compiled
def _sift_up(keys: Array, ints: Array, i: int) -> None:
    while i > 0:
        parent = (i - 1) // 2
        if not _before(keys, ints, i, parent):
            return
        _swap(keys, ints, i, parent)
        i = parent


@_compiled
def _sift_down(keys: Array, ints: Array, size: int, i: int) -> None:
    while True:
        child = 2 * i + 1
        if child >= size:
            return
        if child + 1 < size and _before(keys, ints, child + 1, child):
            child += 1
        if not _before(keys, ints, child, i):
            return
        _swap(keys, ints, i, child)
        i = child


@_compiled
def _pop(keys: Array, ints: Array, size: int) -> int:
    """Remove the top entry (moved to slot ``size - 1``); returns the new size."""
    size -= 1
    _swap(keys, ints, 0, size)
    _sift_down(keys, ints, size, 0)
    return size


@_compiled
def push(
    keys: Array, ints: Array, size: int, gains: Array, regions: Array, rows: Array,
    stamp: int, prune: float,
) -> int:  # fmt: skip
    """Push ``(-gains[i], regions[i], stamp, rows[i])`` for each ``gains[i] > prune``
    (the caller reserves the room); returns the new size. IndexError where the arrays
    are full (compiled code does not check its indices: the write would corrupt
    memory)."""
    for i in range(gains.shape[0]):
        if gains[i] > prune:
            if size >= keys.shape[0] or size >= ints.shape[0]:
                raise IndexError("region queue: push beyond the room reserved")
            keys[size] = -gains[i]
            ints[size, 0] = regions[i]
            ints[size, 1] = stamp
            ints[size, 2] = rows[i]
            _sift_up(keys, ints, size)
            size += 1
    return size


@_compiled
def head(
    keys: Array, ints: Array, size: int, owner: Array, stamp: int, take: bool,
    stale: Array,
) -> tuple[int, int, float, int, int]:  # fmt: skip
    """Bring an exact alive entry to the top, dropping dead entries on the way.

    Returns (status, size, gain, region, row): FOUND with the top entry (popped if
    ``take``); STALE with up to ``STALE_BATCH`` stale alive entries popped into
    ``stale`` (rows: region, row; the count in ``region``'s place); EMPTY.
    """
    while size > 0:
        region, row = ints[0, 0], ints[0, 2]
        if ints[0, 1] == stamp:
            alive = owner[row] == region
            gain = -keys[0]
            if take or not alive:
                size = _pop(keys, ints, size)
            if alive:
                return FOUND, size, gain, region, row
            continue
        count = 0
        while size > 0 and count < STALE_BATCH and ints[0, 1] != stamp:
            region, row = ints[0, 0], ints[0, 2]
            size = _pop(keys, ints, size)
            if owner[row] == region:
                stale[count, 0] = region
                stale[count, 1] = row
                count += 1
        if count:
            return STALE, size, 0.0, count, -1
    return EMPTY, size, 0.0, -1, -1


@_compiled
def compact(keys: Array, ints: Array, size: int, owner: Array) -> int:
    """Drop dead entries and restore the heap order; returns the new size."""
    kept = 0
    for i in range(size):
        if owner[ints[i, 2]] == ints[i, 0]:
            keys[kept] = keys[i]
            for c in range(3):
                ints[kept, c] = ints[i, c]
            kept += 1
    for i in range(kept // 2 - 1, -1, -1):
        _sift_down(keys, ints, kept, i)
    return kept


class RegionQueue:
    """Max-queue of regions by expected gain, with stamps for lazy re-scoring.

    Memory: 32 bytes an entry, in arrays that double when full.
    """

    def __init__(self) -> None:
        self._keys = np.empty(256)
        self._ints = np.empty((256, 3), dtype=np.int64)  # region, stamp, row
        self._stale = np.empty((STALE_BATCH, 2), dtype=np.int64)
        self.size = 0

    def __len__(self) -> int:
        return self.size

    def clear(self) -> None:
        self.size = 0

    def push(self, gains: Array, regions: Array, rows: Array, stamp: int, prune: float) -> None:
        """Queue each region whose gain exceeds ``prune`` (gains, regions, rows (m,))."""
        keys, ints = self.reserve(len(gains))
        self.size = push(keys, ints, self.size, gains, regions, rows, stamp, prune)

    def reserve(self, count: int) -> tuple[Array, Array]:
        """The entry arrays (keys, ints), with room for ``count`` more entries: for a
        compiled caller that pushes with :func:`push` and sets :attr:`size` itself."""
        need = self.size + count
        if need > len(self._keys):
            capacity = max(need, 2 * len(self._keys))
            keys, ints = np.empty(capacity), np.empty((capacity, 3), dtype=np.int64)
            keys[: self.size], ints[: self.size] = self._keys[: self.size], self._ints[: self.size]
            self._keys, self._ints = keys, ints
        return self._keys, self._ints

    def head(self, owner: Array, stamp: int, take: bool) -> tuple[int, float, int, int]:
        """(status, gain, region, row) as :func:`head`; STALE: ``region`` counts the
        rows of :attr:`stale` to re-score."""
        status, self.size, gain, region, row = head(
            self._keys, self._ints, self.size, owner, stamp, take, self._stale
        )
        return status, gain, region, row

    def pop(self) -> None:
        """Remove the top entry: the one a :meth:`head` (``take`` False) has just found
        exact and alive, nothing pushed or popped since."""
        self.size = _pop(self._keys, self._ints, self.size)

    @property
    def stale(self) -> Array:
        """(STALE_BATCH, 2) int64: the (region, row) pairs of the last STALE head."""
        return self._stale

    def compact(self, owner: Array) -> None:
        """Drop the entries of dead regions."""
        self.size = compact(self._keys, self._ints, self.size, owner)

    def entries(self) -> tuple[Array, Array, Array]:
        """(gains, regions, stamps) of every entry, in storage order (copies)."""
        n = self.size
        return -self._keys[:n], self._ints[:n, 0].copy(), self._ints[:n, 1].copy()
