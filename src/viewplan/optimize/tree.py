"""Probabilistic recursive search over a 2^d-tree of boxes (paper section 5.1).

Regions are axis-aligned boxes with a sample at each of their 2^d corners. Corners sit
on a dyadic grid of the unit cube and are keyed by exact integer coordinates
(multiples of ``2**-GRID_BITS``), so a corner shared by neighbouring boxes is evaluated
once. A chosen box is *bisected across its longest side* rather than split into 2^d
children: that needs only the 2^(d-1) corners of the mid-plane (32 in 6D) instead of
3^d - 2^d (665 in 6D) new samples per refinement, keeps every box's aspect ratio <= 2,
and d successive bisections give the same 2^d children.
"""

from __future__ import annotations

from collections import deque
from itertools import product
from typing import Any

import numpy as np

from viewplan.optimize import region_kernels, tree_kernels
from viewplan.optimize.probabilistic import RegionSearch

GRID_BITS = 40  # corners are integer multiples of 2**-GRID_BITS in the unit cube
# what region_kernels.box_gains takes after its boxes: box_lo, box_hi, box_corners,
# vertex model values, grid steps, F, L, nu, reference, f_min, density code
GainArguments = tuple[
    np.ndarray, np.ndarray, np.ndarray, np.ndarray, float, float, float, float, float, float, int
]


def _grid_key(point: list[float], low: list[float], width: list[float]) -> tuple[int, ...]:
    """Grid key of a box point: ``rint(clip(to_unit(point), 0, 1) * 2^GRID_BITS)``, the
    same arithmetic on Python floats (``round``: half to even, as ``np.rint``); -1 for
    a NaN coordinate (no corner has it)."""
    scale = 2.0**GRID_BITS
    units = [min(max((x - a) / w, 0.0), 1.0) for x, a, w in zip(point, low, width, strict=True)]
    return tuple(round(u * scale) if u == u else -1 for u in units)


class TreeSearch(RegionSearch):
    """Probabilistic recursive search on a 2^d-tree (longest-side bisection).

    A box's expected gain uses the multilinear interpolant at its centre (the mean of its
    corner values, as the model sees them: ranks by default, so one huge corner does not
    dominate) as ``f_lin`` and its half diagonal as ``dx``. The mean measured better than
    the median or the minimum of the corners (evaluations to 0.01 %, 5 seeds: camel
    38 / 38 / 69, Hartmann 3 95 / 95 / 129). The search starts from
    the 2^d corners of the box, then repeatedly bisects the box of largest expected gain
    and evaluates its new corners. ``ask(n)`` hands out up to ``n`` new corners, bisecting
    further boxes while the batch has room. Boxes narrower than one grid step along
    their longest side are no longer split. After convergence ``ask`` proposes uniform
    ``rng`` points.

    Options
    -------
    nu, density, f_min, gain_tol, F, L, transform, margin, polish, polish_patience,
    polish_evals, polish_method : see
        :class:`~viewplan.optimize.probabilistic.RegionSearch`.
    """

    def _configure_structure(self, **options: Any) -> None:
        super()._configure_structure(**options)
        d = self.dim
        self._offsets = np.array(list(product((0, 1), repeat=d)), dtype=np.int64)  # (2^d, d)
        self._vertex_of: dict[tuple[int, ...], int] = {}  # grid key -> vertex id
        self._vertex_f = np.full(64, np.nan)
        self._to_ask: deque[tuple[int, ...]] = deque()
        self._awaiting: set[tuple[int, ...]] = set()
        self._box_lo = np.zeros((64, d), dtype=np.int64)
        self._box_hi = np.zeros((64, d), dtype=np.int64)
        self._box_corners = np.zeros((64, 2**d), dtype=np.int64)  # vertex ids
        self._box_owner = np.full(64, -1, dtype=np.int64)  # the box's index while alive
        self._box_complete = np.zeros(64, dtype=bool)
        self._n_boxes = 0
        self._n_regions = 0  # alive complete boxes: what _alive_regions lists
        # boxes whose corners are not all evaluated: a count of the unknown corners per
        # box and, per unknown vertex, the boxes waiting on it (no scan of the boxes)
        self._box_missing: list[int] = []  # by box
        self._waiting_on: dict[int, list[int]] = {}
        self._n_waiting = 0
        self._ready: list[int] = []  # boxes whose last corner has just become known
        self._peeked: tuple[float, int, int] | None = None  # see _pop_top
        self._unit_low = self._low.tolist()  # box coordinates as Python floats
        self._unit_width = (self._high - self._low).tolist()
        # a bisection across axis t: the mid-plane keys, and where their vertex ids go
        # in the halves' corner rows (lower half: the corners with axis t high; upper
        # half: the same corners with it low), see tree_kernels.split_box
        self._mid_keys = np.zeros((2 ** (d - 1), d), dtype=np.int64)
        self._mid_columns = []
        for t in range(d):
            high = np.flatnonzero(self._offsets[:, t])
            self._mid_columns.append(np.concatenate([high, high ^ (1 << (d - 1 - t))]))
        top = 2**GRID_BITS
        corners = [self._vertex(tuple(top * o for o in row)) for row in self._offsets.tolist()]
        self._box_hi[0], self._box_corners[0], self._box_owner[0] = top, corners, 0
        self._n_boxes = 1
        self._wait([0], corners)

    # -- region structure -------------------------------------------------------
    def _alive_regions(self) -> np.ndarray:
        n = self._n_boxes
        return np.flatnonzero((self._box_owner[:n] >= 0) & self._box_complete[:n])

    def _region_count(self) -> int:
        return self._n_regions

    def _rows_of(self, ids: np.ndarray) -> np.ndarray:
        return ids

    def _owner(self) -> np.ndarray:
        return self._box_owner

    def _region_inputs(self, ids: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        values = self.model.model_values(self._vertex_f[self._box_corners[ids]])
        sides = (self._box_hi[ids] - self._box_lo[ids]) / 2.0**GRID_BITS
        return values.mean(axis=1), 0.5 * np.sqrt(np.sum(sides**2, axis=1))

    def _gain_arguments(self) -> GainArguments | None:
        """What :func:`region_kernels.box_gains` takes after its boxes, or None where
        the numpy path scores (a density not compiled, or more corners than its sum
        takes)."""
        code = self._compiled_density()
        if code is None or len(self._offsets) > region_kernels.PAIRWISE_BLOCK:
            return None
        reference, f_min = self._gain_reference()
        model = self.model
        return (
            self._box_lo, self._box_hi, self._box_corners,
            self._vertex_values(len(self._vertex_of)), 2.0**GRID_BITS, model.F, model.L,
            model.nu, reference, f_min, code,
        )  # fmt: skip

    def _gains(self, ids: np.ndarray) -> np.ndarray:
        arguments = self._gain_arguments()
        if arguments is None:
            return super()._gains(ids)
        out = np.empty(len(ids))
        region_kernels.box_gains(ids, *arguments, out)
        return out

    def _enqueue(self, ids: Any, rows: np.ndarray | None = None) -> None:
        """:meth:`RegionSearch._enqueue`, scored and pushed in one compiled call."""
        arguments = self._gain_arguments() if len(ids) else None
        if arguments is None:
            super()._enqueue(ids, rows)
            return
        queue = self._queue
        keys, ints = queue.reserve(len(ids))
        queue.size = tree_kernels.push_box_gains(
            np.asarray(ids, dtype=np.int64), *arguments, keys, ints, queue.size,
            self._stamp, self._prune_level(),
        )  # fmt: skip
        self._compact_if_due()

    def _vertex(self, key: tuple[int, ...]) -> int:
        """Vertex id of grid corner ``key``, queueing it for evaluation when new."""
        vertex = self._vertex_of.get(key)
        if vertex is None:
            vertex = self._vertex_of[key] = len(self._vertex_of)
            self._waiting_on[vertex] = []
            if vertex >= len(self._vertex_f):
                self._vertex_f = np.concatenate([self._vertex_f, np.full(vertex + 1, np.nan)])
            self._to_ask.append(key)
        return vertex

    def _wait(self, boxes: list[int], vertices: list[int]) -> None:
        """Count, for new ``boxes``, their corners among ``vertices`` still unknown (the
        same for every box: their other corners are known), and list the boxes with
        each such vertex; boxes without one are ready."""
        missing = 0
        for vertex in vertices:
            waiting = self._waiting_on.get(vertex)
            if waiting is not None:
                waiting.extend(boxes)
                missing += 1
        self._box_missing.extend([missing] * len(boxes))
        self._n_waiting += len(boxes)
        if not missing:
            self._ready.extend(boxes)

    def _bisect(self, box: int) -> None:
        """Replace ``box`` (alive, complete) by its two halves across its longest side
        (if it has room).

        The halves share the parent's corners but for the 2^(d-1) corners of the
        mid-plane, looked up (and queued when new) in corner order."""
        self._n_regions -= 1
        first = self._n_boxes
        while first + 2 > len(self._box_owner):
            for name in ("_box_lo", "_box_hi", "_box_corners", "_box_complete"):
                old = getattr(self, name)
                setattr(self, name, np.concatenate([old, np.zeros_like(old)]))
            self._box_owner = np.concatenate([self._box_owner, np.full_like(self._box_owner, -1)])
        axis = tree_kernels.split_box(
            box, first, self._box_lo, self._box_hi, self._box_corners, self._box_owner,
            self._mid_keys,
        )  # fmt: skip
        if axis < 0:
            return
        middle = [self._vertex(key) for key in map(tuple, self._mid_keys.tolist())]
        tree_kernels.set_mid_corners(
            self._box_corners, first, self._mid_columns[axis], np.array(middle)
        )
        self._n_boxes = first + 2
        self._wait([first, first + 1], middle)

    # -- ask / tell -------------------------------------------------------------
    def _ask_regions(self, n: int) -> np.ndarray | tuple[np.ndarray, list[Any]]:
        keys: list[tuple[int, ...]] = []
        while len(keys) < n:
            if self._to_ask:
                key = self._to_ask.popleft()
                self._awaiting.add(key)
                keys.append(key)
                continue
            top = self._pop_top()  # _best_regions(1), without its batch bookkeeping
            if top is None:
                break
            self.max_gain = top[0]
            self._bisect(top[1])
            complete = self._collect_complete()
            if complete:
                self._enqueue(complete)
        if not keys:
            return self.to_box(self.rng.random((1, self.dim)))
        # each point's tag is its grid key, so tell need not work it out again
        return np.array([self._point_of(key) for key in keys]), keys

    def _point_of(self, key: tuple[int, ...]) -> list[float]:
        """The box point of grid corner ``key``: to_box's arithmetic on Python floats,
        ``low + (key / 2^GRID_BITS) * (high - low)``."""
        scale, low, width = 2.0**GRID_BITS, self._unit_low, self._unit_width
        return [a + (k / scale) * w for k, a, w in zip(key, low, width, strict=True)]

    def _pop_top(self, take: bool = True) -> tuple[float, int, int] | None:
        """:meth:`RegionSearch._pop_top`; the top that the peek (``take`` False) at the
        end of the last tell found is popped without reading the queue again."""
        peeked, self._peeked = self._peeked, None
        if take and peeked is not None:
            self._queue.pop()
            return peeked
        top = super()._pop_top(take)
        if not take:
            self._peeked = top
        return top

    def _told_key(self, point: list[float]) -> tuple[int, ...]:
        """The grid key of a point told without its tag: its rounded grid coordinates
        (:func:`_grid_key`); when no awaited corner has them (far from the origin the
        asked point has lost grid steps to rounding), the lowest awaited corner asked at
        exactly this point."""
        key = _grid_key(point, self._unit_low, self._unit_width)
        if key in self._awaiting:
            return key
        bounds = self.bounds.tolist()
        for awaited in sorted(self._awaiting):  # ask's point, as Optimizer.ask clips it
            asked = self._point_of(awaited)
            if [min(max(x, a), b) for x, (a, b) in zip(asked, bounds, strict=True)] == point:
                return awaited
        return key

    def _collect_complete(self) -> list[int]:
        """Mark the boxes whose corners have all become known complete; return them, in
        the order they were made."""
        known = sorted(self._ready)
        if known:
            self._ready = []
            self._n_waiting -= len(known)
            self._n_regions += len(known)  # alive: a box is bisected once complete
            for box in known:  # a few boxes: scalar writes beat fancy indexing
                self._box_complete[box] = True
        return known

    def _tell_regions(self, xs: np.ndarray, fs: np.ndarray, tags: list[Any]) -> None:
        self._peeked = None  # the queue changes
        points = xs.tolist() if None in tags else tags  # points only for untagged ones
        missing = self._box_missing
        for tag, point, value in zip(tags, points, fs.tolist(), strict=True):
            key = self._told_key(point) if tag is None else tag
            if key in self._awaiting:  # points the tree did not ask for are only recorded
                self._awaiting.discard(key)
                vertex = self._vertex_of[key]
                self._vertex_f[vertex] = value
                if vertex < self._m_count:  # its model value is stale
                    self._m_count = vertex
                for box in self._waiting_on.pop(vertex):
                    missing[box] -= 1
                    if not missing[box]:
                        self._ready.append(box)
        complete = self._collect_complete()
        if not self._observe(fs) and complete:
            self._enqueue(complete)
        if not self._n_waiting:
            self._check_converged()
