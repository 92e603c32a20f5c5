"""Compiled (numba) steps of the 2^d-tree search (:mod:`viewplan.optimize.tree`).

A sample of the tree is one compiled ask (:func:`ask_corners`: the queue head, a
bisection (:func:`bisect`: :func:`split_box`, the mid-plane corners looked up or made in
an open-addressing table of grid keys, :func:`set_mid_corners`, the halves' waits), the
pushes of the boxes completed) and one or two compiled tells (:func:`tell_corners`, then
:func:`queue_and_peek` when a box completed or none waits) instead of a few dozen
numpy and Python calls on rows of 2-64 numbers. Boxes are integer boxes ``[lo, hi]`` on
the grid of ``2**GRID_BITS`` steps a side, their corners numbered as the rows of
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


# -- the corners and the boxes waiting for them ---------------------------------------
# A corner's state (``vertex_state``, int8): queued to be asked, asked and awaiting its
# value, or known.
TO_ASK, AWAITING, KNOWN = 0, 1, 2
# ``counts`` (int64), the tree's counters the kernels keep: boxes made, corners made,
# corners asked, boxes waiting for corner values, alive complete boxes, ready groups,
# wait entries ever used, the first free wait entry (-1: none), and the box popped for
# a bisection that found no room (-1: none; see ask_corners)
BOXES, VERTICES, ASKED, WAITING, REGIONS, READY, ENTRIES, FREE, PENDING = range(9)
ROOM = -1  # bisect, ask_corners: an array is full: grow it and call again
DONE = 0  # ask_corners: the batch is full, or nothing is left to bisect
RANKS, CAPPED = region_kernels.RANKS, region_kernels.CAPPED  # model values: ranks, or capped
# the model's numbers the compiled ask and tell take, cached while the model and the
# best value stay: ``params`` (float64) and ``codes`` (int64)
PRUNE, CAP, STEPS, F_SCALE, L_SCALE, NU, REFERENCE, F_MIN = range(8)
STAMP, COMPACT_MIN, TRANSFORM, DENSITY = range(4)
NO_PEEK, PEEK_FOUND, PEEK_EMPTY = 0, 1, 2  # a peek at the queue head: none, its top, empty
_HASH = np.uint64(0x9E3779B97F4A7C15)  # Fibonacci hashing's odd multiplier


@_compiled
def _probe(key: Array, vertex_keys: Array, slots: Array) -> int:
    """The slot of grid ``key`` (d,) in the open-addressing table ``slots`` (a power of
    two long, vertex ids, -1 empty) over the corners' keys ``vertex_keys``: the slot
    holding its vertex, or the empty slot where it goes (linear probing)."""
    h = np.uint64(0)
    for t in range(key.shape[0]):
        h = (h ^ np.uint64(key[t])) * _HASH
    mask = slots.shape[0] - 1
    slot = int(np.int64(h >> np.uint64(32)) & mask)
    while True:
        vertex = slots[slot]
        if vertex < 0:
            return slot
        same = True
        for t in range(key.shape[0]):
            if vertex_keys[vertex, t] != key[t]:
                same = False
                break
        if same:
            return slot
        slot = (slot + 1) & mask


@_compiled
def find_vertex(key: Array, vertex_keys: Array, slots: Array) -> int:
    """The vertex id of grid corner ``key`` (d,), -1 if no corner has it."""
    return int(slots[_probe(key, vertex_keys, slots)])


@_compiled
def rehash(vertex_keys: Array, count: int, slots: Array) -> None:
    """Fill ``slots`` (emptied here) with the first ``count`` vertices of ``vertex_keys``."""
    slots[:] = -1
    for vertex in range(count):
        slots[_probe(vertex_keys[vertex], vertex_keys, slots)] = vertex


@_compiled
def _corner(
    key: Array, vertex_keys: Array, vertex_state: Array, wait_head: Array, slots: Array,
    counts: Array,
) -> int:  # fmt: skip
    """The vertex id of grid corner ``key`` (d,), a new one queued to be asked (the
    caller guarantees room: the table stays at most half full)."""
    slot = _probe(key, vertex_keys, slots)
    vertex = slots[slot]
    if vertex < 0:
        vertex = counts[VERTICES]
        counts[VERTICES] = vertex + 1
        vertex_keys[vertex] = key
        vertex_state[vertex] = TO_ASK
        wait_head[vertex] = -1
        slots[slot] = vertex
    return int(vertex)


@_compiled
def _wait(
    group: int, vertices: Array, vertex_state: Array, wait_head: Array, waits: Array,
    box_missing: Array, ready: Array, counts: Array,
) -> None:  # fmt: skip
    """Make the boxes of ``group`` wait for those of ``vertices`` (their only corners
    that can be unknown) not yet known: one wait entry each (``waits`` rows: group,
    next entry of the vertex's list), their count in ``box_missing[group]``; a group
    without one is ready. A group is named by its first box: box 0 alone, or the halves
    ``group`` and ``group + 1`` of a bisection."""
    missing = 0
    for vertex in vertices:
        if vertex_state[vertex] != KNOWN:
            entry = counts[FREE]
            if entry >= 0:
                counts[FREE] = waits[entry, 1]
            else:
                entry = counts[ENTRIES]
                counts[ENTRIES] = entry + 1
            waits[entry, 0] = group
            waits[entry, 1] = wait_head[vertex]
            wait_head[vertex] = entry
            missing += 1
    box_missing[group] = missing
    counts[WAITING] += 1 if group == 0 else 2
    if not missing:
        ready[counts[READY]] = group
        counts[READY] += 1


@_compiled
def _collect(box_complete: Array, ready: Array, counts: Array, complete: Array) -> int:
    """Mark the boxes of the ready groups complete (alive: a box is bisected once
    complete); write them into ``complete`` in the order they were made and return
    their count."""
    count = 0
    for group in np.sort(ready[: counts[READY]]):
        for box in range(group, group + (1 if group == 0 else 2)):
            box_complete[box] = True
            complete[count] = box
            count += 1
    counts[READY] = 0
    counts[WAITING] -= count
    counts[REGIONS] += count
    return count


@_compiled
def start(
    keys: Array, box_hi: Array, box_corners: Array, box_owner: Array, vertex_keys: Array,
    vertex_state: Array, wait_head: Array, waits: Array, slots: Array, box_missing: Array,
    ready: Array, counts: Array,
) -> None:  # fmt: skip
    """The root box, the whole grid: its corners ``keys`` (2^d, d) in corner order made
    vertices 0..2^d - 1, queued to be asked, and waited for (room for them given)."""
    for c in range(keys.shape[0]):
        box_corners[0, c] = _corner(keys[c], vertex_keys, vertex_state, wait_head, slots, counts)
    box_hi[0] = keys[keys.shape[0] - 1]
    box_owner[0] = 0
    counts[BOXES] = 1
    _wait(0, box_corners[0], vertex_state, wait_head, waits, box_missing, ready, counts)


@_compiled
def bisect(
    box: int, mid_columns: Array, box_lo: Array, box_hi: Array, box_corners: Array,
    box_owner: Array, box_complete: Array, box_missing: Array, mid_keys: Array,
    vertex_keys: Array, vertex_state: Array, wait_head: Array, waits: Array, slots: Array,
    ready: Array, complete: Array, counts: Array,
) -> int:  # fmt: skip
    """Replace alive complete ``box`` by its two halves across its longest side
    (:func:`split_box`; none when it has no room), their mid-plane corners looked up, or
    made and queued in corner order (the halves share the parent's other corners, all
    known), and waited for; ``mid_columns`` (d, 2^d) holds each axis's
    :func:`set_mid_corners` columns.

    Returns the number of boxes completed, written into ``complete``, as
    :func:`tell_corners`; ROOM (nothing changed) when the boxes (and ``box_missing``,
    ``ready``, ``complete``, sized as they), the vertices, ``slots`` (twice the
    vertices) or ``waits`` have no room for two halves and 2^(d-1) new corners.
    """
    first, h = counts[BOXES], mid_keys.shape[0]
    if (first + 2 > box_owner.shape[0] or counts[VERTICES] + h > vertex_keys.shape[0]
            or counts[ENTRIES] + h > waits.shape[0]):  # fmt: skip
        return ROOM
    counts[REGIONS] -= 1
    axis = split_box(box, first, box_lo, box_hi, box_corners, box_owner, mid_keys)
    if axis < 0:
        return 0
    middle = np.empty(h, dtype=np.int64)
    for j in range(h):
        middle[j] = _corner(mid_keys[j], vertex_keys, vertex_state, wait_head, slots, counts)
    set_mid_corners(box_corners, first, mid_columns[axis], middle)
    counts[BOXES] = first + 2
    _wait(first, middle, vertex_state, wait_head, waits, box_missing, ready, counts)
    return _collect(box_complete, ready, counts, complete)


@_compiled
def tell_corners(
    vertices: Array, values: Array, vertex_f: Array, vertex_state: Array,
    wait_head: Array, waits: Array, box_missing: Array, box_complete: Array, ready: Array,
    complete: Array, counts: Array,
) -> tuple[int, int]:  # fmt: skip
    """Record the ``values`` (k,) of the awaited corners among ``vertices`` (k,; others,
    and -1, are skipped): each known, its waiting groups one corner nearer ready (its
    wait entries freed); mark the boxes of the groups now ready complete.

    Returns (the number of boxes completed, written into ``complete`` in the order they
    were made; the lowest vertex told, ``VERTICES`` count if none).
    """
    lowest = counts[VERTICES]
    for i in range(vertices.shape[0]):
        vertex = vertices[i]
        if vertex < 0 or vertex_state[vertex] != AWAITING:
            continue
        vertex_state[vertex] = KNOWN
        vertex_f[vertex] = values[i]
        lowest = min(lowest, vertex)
        entry = wait_head[vertex]
        wait_head[vertex] = -1
        while entry >= 0:
            group, following = waits[entry, 0], waits[entry, 1]
            box_missing[group] -= 1
            if not box_missing[group]:
                ready[counts[READY]] = group
                counts[READY] += 1
            waits[entry, 1] = counts[FREE]
            counts[FREE] = entry
            entry = following
    return _collect(box_complete, ready, counts, complete), lowest


@_compiled
def corner_points(
    vertices: Array, vertex_keys: Array, low: Array, width: Array, steps: float, out: Array
) -> None:
    """The box points (k, d) of corners ``vertices`` (k,) into ``out[:k]``: ``low +
    (key / steps) * width``, as :func:`~viewplan.optimize.api.to_box` maps the unit grid
    point."""
    for i in range(vertices.shape[0]):
        for t in range(vertex_keys.shape[1]):
            out[i, t] = low[t] + (vertex_keys[vertices[i], t] / steps) * width[t]


@_compiled
def take_corners(
    n: int, vertices: Array, points: Array, taken: int, low: Array, width: Array,
    steps: float, vertex_keys: Array, vertex_state: Array, counts: Array,
) -> int:  # fmt: skip
    """Take up to ``n - taken`` of the corners made but not yet asked, in the order they
    were made, marked awaited: their vertex ids into ``vertices[taken:]``, their box
    points (:func:`corner_points`) into the same rows of ``points``; returns the new
    ``taken``."""
    asked = counts[ASKED]
    stop = min(counts[VERTICES], asked + n - taken)
    for vertex in range(asked, stop):
        vertex_state[vertex] = AWAITING
        vertices[taken + vertex - asked] = vertex
    counts[ASKED] = stop
    end = taken + stop - asked
    corner_points(vertices[taken:end], vertex_keys, low, width, steps, points[taken:end])
    return int(end)


@_compiled
def best_box(
    keys: Array, ints: Array, size: int, owner: Array, stamp: int, take: bool,
    stale: Array, prune: float, box_lo: Array, box_hi: Array, box_corners: Array,
    vertex_values: Array, steps: float, F: float, L: float, nu: float, f_best: float,
    f_min: float, density: int,
) -> tuple[int, int, float, int, int]:  # fmt: skip
    """The queue's exact alive head, as :func:`~viewplan.optimize.region_queue.head`
    (status FOUND or EMPTY, new size, gain, region, row), the stale boxes it meets
    re-scored by :func:`~viewplan.optimize.region_kernels.box_gains` and pushed back
    (those above ``prune``) batch by batch, as the caller of ``head`` would."""
    gains = np.empty(stale.shape[0])
    while True:
        status, size, gain, region, row = region_queue.head(
            keys, ints, size, owner, stamp, take, stale
        )
        if status != region_queue.STALE:
            return status, size, gain, region, row
        boxes = stale[:region, 0].copy()
        region_kernels.box_gains(
            boxes, box_lo, box_hi, box_corners, vertex_values, steps, F, L, nu, f_best,
            f_min, density, gains,
        )  # fmt: skip
        size = region_queue.push(keys, ints, size, gains[:region], boxes, boxes, stamp, prune)


# -- a sample's ask and tell in one call each -------------------------------------
@_compiled
def model_values(
    vertex_f: Array, vertex_m: Array, start: int, stop: int, transform: int,
    distinct: Array, padded: Array, cap: float,
) -> int:  # fmt: skip
    """:func:`region_kernels.model_values` of vertices ``start..stop - 1`` into
    ``vertex_m``; returns the count valid from 0, ``max(start, stop)`` (nothing done
    when ``start >= stop``)."""
    if start >= stop:
        return start
    region_kernels.model_values(vertex_f, vertex_m, start, stop, transform, distinct, padded, cap)
    return stop


@_compiled
def _queue_complete(
    count: int, complete: Array, box_lo: Array, box_hi: Array, box_corners: Array,
    box_owner: Array, vertex_m: Array, steps: float, F: float, L: float, nu: float,
    f_best: float, f_min: float, density: int, keys: Array, ints: Array, size: int,
    stamp: int, prune: float, compact_at: int, compact_min: int,
) -> tuple[int, int]:  # fmt: skip
    """Score and push the ``count`` boxes ``complete[:count]`` (:func:`push_box_gains`),
    then drop the queue's dead entries once it is longer than ``compact_at`` (the next
    threshold twice the live entries, at least ``compact_min``), as
    ``RegionSearch._enqueue`` does. Returns (size, compact_at)."""
    size = push_box_gains(
        complete[:count], box_lo, box_hi, box_corners, vertex_m, steps, F, L, nu, f_best,
        f_min, density, keys, ints, size, stamp, prune,
    )  # fmt: skip
    if size > compact_at:
        size = region_queue.compact(keys, ints, size, box_owner)
        compact_at = max(compact_min, 2 * size)
    return size, compact_at


@_compiled
def ask_corners(
    n: int, vertices: Array, points: Array, low: Array, width: Array, taken: int,
    peek: int, peek_gain: float, peek_box: int,
    mid_columns: Array, box_lo: Array, box_hi: Array, box_corners: Array,
    box_owner: Array, box_complete: Array, box_missing: Array, mid_keys: Array,
    vertex_keys: Array, vertex_state: Array, wait_head: Array, waits: Array, slots: Array,
    ready: Array, complete: Array, counts: Array,
    keys: Array, ints: Array, size: int, stale: Array, compact_at: int,
    vertex_f: Array, vertex_m: Array, m_count: int, distinct: Array, padded: Array,
    params: Array, codes: Array,
) -> tuple[int, int, int, int, int, bool, float, int]:  # fmt: skip
    """``TreeSearch._ask_regions`` in one call: fill ``vertices[taken:n]`` with corners to
    ask and ``points`` (n, d) with their box points (:func:`take_corners`), bisecting
    the box of largest
    exact gain (:func:`best_box`; the last tell's ``peek`` at the head, if any, popped
    without reading the queue again) while none is left, and queueing the halves a
    bisection completes (:func:`_queue_complete`).

    Returns (DONE or ROOM, taken, queue size, compact_at, m_count, whether a box was
    popped, its gain (the last one's), peek). ROOM: a bisection (of box
    ``counts[PENDING]``, popped) or its pushes had no room; the caller grows the
    arrays and calls again with ``taken``. The queue arrays must have room for 2 more.
    """
    prune, cap, steps, F = params[PRUNE], params[CAP], params[STEPS], params[F_SCALE]
    L, nu, f_best, f_min = params[L_SCALE], params[NU], params[REFERENCE], params[F_MIN]
    stamp, compact_min = codes[STAMP], codes[COMPACT_MIN]
    transform, density = codes[TRANSFORM], codes[DENSITY]
    popped, popped_gain = False, 0.0
    while taken < n:
        if counts[ASKED] < counts[VERTICES]:
            taken = take_corners(
                n, vertices, points, taken, low, width, steps, vertex_keys, vertex_state,
                counts,
            )  # fmt: skip
            continue
        box = counts[PENDING]
        if box < 0:
            if peek == PEEK_EMPTY:
                break
            if peek == PEEK_FOUND:
                size = region_queue._pop(keys, ints, size)
                gain, box, peek = peek_gain, peek_box, NO_PEEK
            else:
                m_count = model_values(
                    vertex_f, vertex_m, m_count, counts[VERTICES], transform, distinct,
                    padded, cap,
                )  # fmt: skip
                status, size, gain, box, _ = best_box(
                    keys, ints, size, box_owner, stamp, True, stale, prune, box_lo, box_hi,
                    box_corners, vertex_m, steps, F, L, nu, f_best, f_min, density,
                )  # fmt: skip
                if status == region_queue.EMPTY:
                    break
            popped, popped_gain = True, gain
            counts[PENDING] = box
        if size + 2 > keys.shape[0]:
            return ROOM, taken, size, compact_at, m_count, popped, popped_gain, peek
        count = bisect(
            box, mid_columns, box_lo, box_hi, box_corners, box_owner, box_complete,
            box_missing, mid_keys, vertex_keys, vertex_state, wait_head, waits, slots, ready,
            complete, counts,
        )  # fmt: skip
        if count == ROOM:
            return ROOM, taken, size, compact_at, m_count, popped, popped_gain, peek
        counts[PENDING] = -1
        if count:
            m_count = model_values(
                vertex_f, vertex_m, m_count, counts[VERTICES], transform, distinct, padded,
                cap,
            )  # fmt: skip
            size, compact_at = _queue_complete(
                count, complete, box_lo, box_hi, box_corners, box_owner, vertex_m, steps,
                F, L, nu, f_best, f_min, density, keys, ints, size, stamp, prune,
                compact_at, compact_min,
            )  # fmt: skip
    return DONE, taken, size, compact_at, m_count, popped, popped_gain, peek


@_compiled
def queue_and_peek(
    count: int, complete: Array, box_lo: Array, box_hi: Array, box_corners: Array,
    box_owner: Array, counts: Array,
    keys: Array, ints: Array, size: int, stale: Array, compact_at: int,
    vertex_f: Array, vertex_m: Array, m_count: int, distinct: Array, padded: Array,
    params: Array, codes: Array,
) -> tuple[int, int, int, int, float, int]:  # fmt: skip
    """The rest of ``TreeSearch._tell_regions`` after :func:`tell_corners` in one call
    when no model refresh is due: the ``count`` boxes it completed (``complete``) queued
    (:func:`_queue_complete`; the queue arrays must have room for them) and, once no box
    waits, a peek at the exact head (:func:`best_box`, ``take`` False) for the
    convergence test.

    Returns (queue size, compact_at, m_count, peek, the head's gain, its box).
    """
    prune, cap, steps, F = params[PRUNE], params[CAP], params[STEPS], params[F_SCALE]
    L, nu, f_best, f_min = params[L_SCALE], params[NU], params[REFERENCE], params[F_MIN]
    stamp, compact_min = codes[STAMP], codes[COMPACT_MIN]
    transform, density = codes[TRANSFORM], codes[DENSITY]
    m_count = model_values(
        vertex_f, vertex_m, m_count, counts[VERTICES], transform, distinct, padded, cap
    )
    if count:
        size, compact_at = _queue_complete(
            count, complete, box_lo, box_hi, box_corners, box_owner, vertex_m, steps, F, L,
            nu, f_best, f_min, density, keys, ints, size, stamp, prune, compact_at,
            compact_min,
        )  # fmt: skip
    if counts[WAITING]:
        return size, compact_at, m_count, NO_PEEK, 0.0, -1
    status, size, gain, box, _ = best_box(
        keys, ints, size, box_owner, stamp, False, stale, prune, box_lo, box_hi,
        box_corners, vertex_m, steps, F, L, nu, f_best, f_min, density,
    )  # fmt: skip
    peek = PEEK_FOUND if status == region_queue.FOUND else PEEK_EMPTY
    return size, compact_at, m_count, peek, gain, box
