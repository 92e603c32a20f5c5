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

from itertools import product
from typing import Any, cast

import numpy as np

from viewplan.optimize import region_kernels, tree_kernels
from viewplan.optimize.probabilistic import HEAP_COMPACT_MIN, RegionSearch
from viewplan.optimize.region_queue import EMPTY
from viewplan.optimize.tree_kernels import AWAITING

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

    The corners, boxes and the boxes' waits for corner values live in numpy arrays that
    the compiled steps of :mod:`~viewplan.optimize.tree_kernels` update (corners found
    by their grid keys in an open-addressing table); each asked point is tagged with its
    corner's vertex id. Memory: per box 16 d + 8 * 2^d + 33 bytes, per corner 8 d + 41
    (arrays that double when full), per wait of a box on a corner not yet known 16.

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
        capacity = 2 * len(self._offsets)  # room for the root and its first bisection
        self._counts = np.zeros(tree_kernels.PENDING + 1, dtype=np.int64)  # BOXES ... PENDING
        self._counts[[tree_kernels.FREE, tree_kernels.PENDING]] = -1
        # boxes: integer bounds, corner vertex ids, the box's index while alive, complete
        self._box_lo = np.zeros((capacity, d), dtype=np.int64)
        self._box_hi = np.zeros((capacity, d), dtype=np.int64)
        self._box_corners = np.zeros((capacity, 2**d), dtype=np.int64)
        self._box_owner = np.full(capacity, -1, dtype=np.int64)
        self._box_complete = np.zeros(capacity, dtype=bool)
        # per group of boxes waiting for corner values (named by its first box), the
        # count of its unknown corners; the ready groups; the boxes a step completes
        self._box_missing = np.zeros(capacity, dtype=np.int64)
        self._ready = np.zeros(capacity, dtype=np.int64)
        self._complete = np.zeros(capacity, dtype=np.int64)
        # corners, by vertex id (the order they were made, which is the order they are
        # asked): grid keys, values, state, first wait entry; the key -> id table
        self._vertex_keys = np.zeros((capacity, d), dtype=np.int64)
        self._vertex_f = np.full(capacity, np.nan)
        self._vertex_m = np.zeros(capacity)
        self._vertex_state = np.zeros(capacity, dtype=np.int8)
        self._wait_head = np.full(capacity, -1, dtype=np.int64)
        self._slots = np.full(2 * capacity, -1, dtype=np.int64)
        self._waits = np.zeros((capacity, 2), dtype=np.int64)  # group, next entry
        # a peek at the queue head (tree_kernels.PEEK_FOUND / PEEK_EMPTY) and its top,
        # valid until the queue changes (see _pop_top)
        self._peek = tree_kernels.NO_PEEK
        self._peeked: tuple[float, int, int] | None = None
        self._model_key: tuple[int, float] | None = None  # see _model_arguments
        self._model_part: tuple[Any, ...] | None = None
        self._unit_low = self._low.tolist()  # box coordinates as Python floats
        self._unit_width = (self._high - self._low).tolist()
        self._width = self._high - self._low
        # a bisection across axis t: the mid-plane keys, and where their vertex ids go
        # in the halves' corner rows (lower half: the corners with axis t high; upper
        # half: the same corners with it low), see tree_kernels.split_box
        self._mid_keys = np.zeros((2 ** (d - 1), d), dtype=np.int64)
        columns = []
        for t in range(d):
            high = np.flatnonzero(self._offsets[:, t])
            columns.append(np.concatenate([high, high ^ (1 << (d - 1 - t))]))
        self._mid_columns = np.array(columns, dtype=np.int64)  # (d, 2^d)
        self._structure()
        tree_kernels.start(
            self._offsets * 2**GRID_BITS, self._box_hi, self._box_corners, self._box_owner,
            self._vertex_keys, self._vertex_state, self._wait_head, self._waits, self._slots,
            self._box_missing, self._ready, self._counts,
        )  # fmt: skip

    def _structure(self) -> None:
        """Gather the arrays the compiled steps take (after any of them is replaced)."""
        self._bisect_arguments = (
            self._mid_columns, self._box_lo, self._box_hi, self._box_corners,
            self._box_owner, self._box_complete, self._box_missing, self._mid_keys,
            self._vertex_keys, self._vertex_state, self._wait_head, self._waits, self._slots,
            self._ready, self._complete, self._counts,
        )  # fmt: skip
        self._tell_arguments = (
            self._vertex_f, self._vertex_state, self._wait_head, self._waits,
            self._box_missing, self._box_complete, self._ready, self._complete, self._counts,
        )  # fmt: skip

    def _grow(self) -> None:
        """Double the arrays a bisection has no room in (see tree_kernels.bisect)."""
        counts, h = self._counts, len(self._mid_keys)
        if counts[tree_kernels.BOXES] + 2 > len(self._box_owner):
            for name in ("_box_lo", "_box_hi", "_box_corners", "_box_complete", "_box_missing"):
                old = getattr(self, name)
                setattr(self, name, np.concatenate([old, np.zeros_like(old)]))
            self._box_owner = np.concatenate([self._box_owner, np.full_like(self._box_owner, -1)])
            self._ready = np.zeros_like(self._box_owner)
            self._complete = np.zeros_like(self._box_owner)
        if counts[tree_kernels.VERTICES] + h > len(self._vertex_keys):
            self._vertex_keys = np.concatenate(
                [self._vertex_keys, np.zeros_like(self._vertex_keys)]
            )
            self._vertex_f = np.concatenate([self._vertex_f, np.full_like(self._vertex_f, np.nan)])
            self._vertex_m = np.concatenate([self._vertex_m, np.zeros_like(self._vertex_m)])
            self._vertex_state = np.concatenate(
                [self._vertex_state, np.zeros_like(self._vertex_state)]
            )
            self._wait_head = np.concatenate([self._wait_head, np.full_like(self._wait_head, -1)])
            self._slots = np.empty(2 * len(self._vertex_keys), dtype=np.int64)
            tree_kernels.rehash(self._vertex_keys, counts[tree_kernels.VERTICES], self._slots)
        if counts[tree_kernels.ENTRIES] + h > len(self._waits):
            self._waits = np.concatenate([self._waits, np.zeros_like(self._waits)])
        self._structure()

    # -- region structure -------------------------------------------------------
    @property
    def _n_boxes(self) -> int:
        return int(self._counts[tree_kernels.BOXES])

    def _alive_regions(self) -> np.ndarray:
        n = self._n_boxes
        return np.flatnonzero((self._box_owner[:n] >= 0) & self._box_complete[:n])

    def _region_count(self) -> int:
        return int(self._counts[tree_kernels.REGIONS])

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
            self._vertex_values(int(self._counts[tree_kernels.VERTICES])), 2.0**GRID_BITS,
            model.F, model.L, model.nu, reference, f_min, code,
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

    def _bisect(self, box: int) -> None:
        """Replace ``box`` (alive, complete) by its two halves across its longest side
        (if it has room), queue their new corners and the halves already complete."""
        complete = tree_kernels.bisect(box, *self._bisect_arguments)
        while complete == tree_kernels.ROOM:
            self._grow()
            complete = tree_kernels.bisect(box, *self._bisect_arguments)
        if complete:
            self._enqueue(self._complete[:complete])

    def _model_arguments(self, room: int = 2) -> tuple[Any, ...] | None:
        """What the compiled ask and tell (:func:`tree_kernels.ask_corners`,
        :func:`tree_kernels.queue_and_peek`) take after the tree: the queue (arrays with
        room for ``room`` more entries, size, stale rows, compaction threshold), the
        vertex values, model values and the count valid, the rank levels and the
        model's ``params`` and ``codes``; None where the numpy path scores. The
        model's part is kept while neither the stamp (bumped whenever the model moves)
        nor the best value moves."""
        key = (self._stamp, self._region_best)
        if key != self._model_key:
            self._model_key, self._model_part = key, self._model_constants()
        if self._model_part is None:
            return None
        queue = self._queue
        keys, ints = queue.reserve(room)
        return (
            keys, ints, queue.size, queue.stale, self._compact_at, self._vertex_f,
            self._vertex_m, self._m_count, *self._model_part,
        )  # fmt: skip

    def _model_constants(self) -> tuple[np.ndarray, ...] | None:
        """The model's part of :meth:`_model_arguments`: the rank levels (distinct,
        padded mean ranks), ``params`` and ``codes`` (see tree_kernels.PRUNE, STAMP);
        None where the numpy path scores (as :meth:`_gain_arguments`)."""
        code = self._compiled_density()
        if code is None or len(self._offsets) > region_kernels.PAIRWISE_BLOCK:
            return None
        model = self.model
        reference, f_min = self._gain_reference()
        table = model.rank_table
        transform = tree_kernels.RANKS if model.transform == "rank" else tree_kernels.CAPPED
        params = np.array(  # in the order of tree_kernels.PRUNE ... F_MIN
            [self._prune_level(), model.cap, 2.0**GRID_BITS, model.F, model.L, model.nu,
             reference, f_min]
        )  # fmt: skip
        codes = np.array([self._stamp, HEAP_COMPACT_MIN, transform, code])  # STAMP ... DENSITY
        return table.distinct, table.padded, params, codes

    # -- ask / tell -------------------------------------------------------------
    def _ask_regions(self, n: int) -> np.ndarray | tuple[np.ndarray, list[Any]]:
        vertices, points = np.empty(n, dtype=np.int64), np.empty((n, self.dim))
        counts = self._counts
        if counts[tree_kernels.VERTICES] - counts[tree_kernels.ASKED] >= n:
            taken: int | None = self._take_made(n, vertices, points, 0)  # no bisection due
        else:
            taken = self._ask_compiled(n, vertices, points)
        if taken is None:  # the numpy path
            taken = self._ask_vertices(n, vertices, points)
        if not taken:
            return self.to_box(self.rng.random((1, self.dim)))
        # each point's tag is its vertex id, so tell need not look its corner up
        return points[:taken], vertices[:taken].tolist()

    def _take_made(self, n: int, vertices: np.ndarray, points: np.ndarray, taken: int) -> int:
        """:func:`tree_kernels.take_corners`: up to ``n - taken`` of the corners made but
        not yet asked into ``vertices`` (n,) and their box points into ``points``
        (n, d); returns the new ``taken``."""
        return tree_kernels.take_corners(
            n, vertices, points, taken, self._low, self._width, 2.0**GRID_BITS,
            self._vertex_keys, self._vertex_state, self._counts,
        )  # fmt: skip

    def _ask_compiled(self, n: int, vertices: np.ndarray, points: np.ndarray) -> int | None:
        """:meth:`_ask_vertices` in compiled calls (:func:`tree_kernels.ask_corners`);
        None where the numpy path scores."""
        arguments = self._model_arguments()
        if arguments is None:
            return None
        peek, top = self._peek, self._peeked
        gain, box = (top[0], top[1]) if peek == tree_kernels.PEEK_FOUND and top else (0.0, -1)
        taken = 0
        while True:
            batch = (n, vertices, points, self._low, self._width, taken, peek, gain, box)
            status, taken, size, compact_at, m_count, popped, top_gain, peek = (
                tree_kernels.ask_corners(*batch, *self._bisect_arguments, *arguments)
            )
            self._queue.size, self._compact_at, self._m_count = size, compact_at, m_count
            if popped:
                self.max_gain = top_gain
            if status == tree_kernels.DONE:
                break
            self._grow()
            arguments = cast(tuple[Any, ...], self._model_arguments())
        self._peek = peek
        return int(taken)

    def _ask_vertices(self, n: int, vertices: np.ndarray, points: np.ndarray) -> int:
        """Up to ``n`` corners to ask into ``vertices`` (n,), marked awaited, and their
        box points into ``points`` (n, d): those made but not yet asked
        (:meth:`_take_made`), then those of further bisections of the box of largest
        exact gain while none is left. Returns how many."""
        counts, taken = self._counts, 0
        while taken < n:
            if counts[tree_kernels.ASKED] < counts[tree_kernels.VERTICES]:
                taken = self._take_made(n, vertices, points, taken)
                continue
            top = self._pop_top()  # _best_regions(1), without its batch bookkeeping
            if top is None:
                break
            self.max_gain = top[0]
            self._bisect(top[1])
        return taken

    def _point_of(self, key: list[int]) -> list[float]:
        """The box point of grid corner ``key``: to_box's arithmetic on Python floats,
        ``low + (key / 2^GRID_BITS) * (high - low)``."""
        scale, low, width = 2.0**GRID_BITS, self._unit_low, self._unit_width
        return [a + (k / scale) * w for k, a, w in zip(key, low, width, strict=True)]

    def _pop_top(self, take: bool = True) -> tuple[float, int, int] | None:
        """:meth:`RegionSearch._pop_top`, in one compiled call
        (:func:`tree_kernels.best_box`) where the gains are compiled; after a peek
        (``take`` False) and no change since, the same top, popped without reading the
        queue again."""
        peek, self._peek = self._peek, tree_kernels.NO_PEEK
        if peek != tree_kernels.NO_PEEK:
            if not take:
                self._peek = peek
            elif self._peeked is not None:
                self._queue.pop()
            return self._peeked
        arguments = self._gain_arguments()
        if arguments is None:
            top = super()._pop_top(take)
        else:
            queue = self._queue
            keys, ints = queue.reserve(0)
            status, queue.size, gain, region, row = tree_kernels.best_box(
                keys, ints, queue.size, self._box_owner, self._stamp, take, queue.stale,
                self._prune_level(), *arguments,
            )  # fmt: skip
            top = None if status == EMPTY else (gain, region, row)
        if not take:
            self._peek = tree_kernels.PEEK_EMPTY if top is None else tree_kernels.PEEK_FOUND
            self._peeked = top
        return top

    def _told_vertices(self, xs: np.ndarray, tags: list[Any]) -> np.ndarray:
        """The vertex ids (k,) of told points ``xs`` (k, d): a point's tag, or for one
        told without it (None) the awaited corner at its point (:meth:`_told_vertex`),
        -1 if none; each point in turn (two corners can round to the same point)."""
        vertices: list[int] = []
        for point, tag in zip(xs.tolist(), tags, strict=True):
            vertices.append(self._told_vertex(point, vertices) if tag is None else tag)
        return np.array(vertices, dtype=np.int64)

    def _told_vertex(self, point: list[float], taken: list[int]) -> int:
        """The vertex id of an awaited corner (not among ``taken``) for a point told
        without its tag: the one at its rounded grid coordinates (:func:`_grid_key`);
        when there is none (far from the origin the asked point has lost grid steps to
        rounding), the awaited corner of lowest key asked at exactly this point; -1 if
        none."""
        key = np.array(_grid_key(point, self._unit_low, self._unit_width), dtype=np.int64)
        vertex = tree_kernels.find_vertex(key, self._vertex_keys, self._slots)
        state = self._vertex_state
        if vertex >= 0 and state[vertex] == tree_kernels.AWAITING and vertex not in taken:
            return vertex
        awaiting = np.flatnonzero(state[: self._counts[tree_kernels.VERTICES]] == AWAITING)
        bounds = self.bounds.tolist()
        candidates = [
            (self._vertex_keys[v].tolist(), v) for v in awaiting.tolist() if v not in taken
        ]
        for key_row, vertex in sorted(candidates):
            asked = self._point_of(key_row)  # ask's point, as Optimizer.ask clips it
            if [min(max(x, a), b) for x, (a, b) in zip(asked, bounds, strict=True)] == point:
                return int(vertex)
        return -1

    def _tell_regions(self, xs: np.ndarray, fs: np.ndarray, tags: list[Any]) -> None:
        self._peek = tree_kernels.NO_PEEK  # the queue changes
        vertices = self._told_vertices(xs, tags) if None in tags else np.array(tags, dtype=np.int64)
        # points the tree did not ask for are only recorded (skipped by the kernel)
        complete, lowest = tree_kernels.tell_corners(vertices, fs, *self._tell_arguments)
        if lowest < self._m_count:  # model values from the lowest told vertex on are stale
            self._m_count = lowest
        waiting = self._counts[tree_kernels.WAITING]
        due = self._note_values(fs)  # _observe's first half
        queue = (complete or not waiting) and not due
        arguments = self._model_arguments(complete) if queue else None
        if arguments is not None:  # the queue's work in one compiled call
            self._queue.size, self._compact_at, self._m_count, peek, gain, box = (
                tree_kernels.queue_and_peek(
                    complete,
                    self._complete,
                    self._box_lo,
                    self._box_hi,
                    self._box_corners,
                    self._box_owner,
                    self._counts,
                    *arguments,
                )
            )
            if peek != tree_kernels.NO_PEEK:  # what _check_converged's peek reads
                self._peek, self._peeked = peek, (gain, box, box) if box >= 0 else None
        elif not (due and self._refresh_model()) and complete:
            self._enqueue(self._complete[:complete])
        if not waiting:
            self._check_converged()
