"""Incremental Delaunay triangulation of points in a d-dimensional box (Bowyer–Watson).

Data layout
-----------
Everything lives in preallocated numpy arrays that double when full; nothing is a Python
object per simplex.  Vertices: ``_points[v]``, the box corners first (corner ``v`` has
coordinate ``j`` at the upper bound iff bit ``j`` of ``v`` is set).  A simplex occupies a
storage *row*: ``_vertices`` (d+1 vertex ids, ordered so the simplex is positively
oriented), ``_neighbors`` (the row across the facet opposite each vertex, -1 on the box
surface), ``_spheres`` (the cached circumcentre, squared radius and a bound on the
centre's error, see :mod:`viewplan.optimize.predicates`) and, for d <= 4,
``_to_barycentric`` (for walking; in higher dimensions it would dominate memory and the
walk solves a small system instead).  Callers see simplex *ids*: ids are never reused,
so an id a caller holds stays meaningful (``is_alive`` turns False), while the rows of
removed simplices are recycled (``_id_of[row]``, -1 while the row is free).  Nothing is
indexed by id: in 6D each insertion issues thousands of ids, and the memory must follow
the live simplices, not the ids ever issued.  The id -> row map is a sorted table of
(id, row) pairs, appended as ids are issued (so its tail, the ids issued since the last
compaction, is contiguous: O(1) lookups there, binary search before it); an entry is
valid while ``_id_of[row]`` still equals its id, and the table drops invalid entries
once they exceed a quarter of the live ones (12 bytes an entry).  Removed rows wait on a
stack (``_free``) for reuse, the most recent first.

Speed
-----
The jump, the walk, the conflict-region search and the retriangulation run as compiled
kernels (:mod:`viewplan.optimize.delaunay_kernels`, numba) on these arrays, in one call
an insertion (:func:`~viewplan.optimize.delaunay_kernels.insert_point`) unless an array
must grow, the id table be compacted or the edge log merged first; the exact
predicates stay here, in Python, for the rare cases the float filter cannot decide.
Memory: per storage row (the peak number of alive simplices)
(d+1) * 8 bytes of vertices and neighbours, (d+2) * 8 of sphere, d*d*8 of walking
transform (d <= 4) and 8 * 7 of flags and scratch; per vertex (d + 3) * 8; per edge
8 bytes of sorted key, and as much again at most in the logs of changes since the last
:meth:`DelaunayTriangulation.edges`.

Robustness rule
---------------
A simplex is in conflict with a new point ``p`` iff ``p`` lies *strictly* inside its
circumsphere, decided exactly (float filter with a proven bound, rational fallback).  Any
simplex whose closed hull contains ``p`` is then in conflict (unless ``p`` is one of its
vertices, which is refused as a duplicate), and for every facet between a conflicting
simplex and a non-conflicting one, ``p`` lies strictly on the conflicting side (the two
circumballs meet in the facet's hyperplane, and the outer simplex is Delaunay).  So the
cavity is star-shaped from ``p`` without any orientation test: replacing, in a cavity
simplex, the vertex opposite a boundary facet by ``p`` keeps the orientation positive.
The only degenerate cones are over box-surface facets coplanar with ``p`` (``p`` on a box
face); these are recognised exactly (equal coordinates) and skipped.  Points on
circumspheres (the co-spherical box corners, grids) simply stay outside the cavity.
"""

from __future__ import annotations

import functools
import itertools
import math
import types
from fractions import Fraction
from typing import Any, NamedTuple, cast

import numpy as np

from viewplan.errors import ViewplanValueError
from viewplan.optimize.predicates import (
    barycentric_exact,
    circumspheres,
    insphere_exact,
    insphere_filter,
)

_DUPLICATE_RTOL = 1e-12  # relative to the box diagonal
_WALK_TOL = 1e-10  # barycentric slack accepted by the walk
_CACHE_BARYCENTRIC_DIM = 4  # highest dimension caching the barycentric transforms
_LOOKAHEAD_DIM = 3  # highest dimension whose cavity search tests two rings at once
# positions among the insertion arguments (insertion_arguments, insert_point's order)
INSERTION_ID_OF, INSERTION_COUNTERS = 24, 29


@functools.cache
def _kernels() -> types.ModuleType:
    """The compiled kernels, imported on first use (numba loads in ~0.3 s; the first
    call of each kernel compiles it or loads it from numba's on-disk cache)."""
    from viewplan.optimize import delaunay_kernels

    return delaunay_kernels


class Insertion(NamedTuple):
    """What one insertion changed: the new vertex id, removed and created simplex ids,
    and the created simplices' storage rows (int64, in the order of ``created``). (A
    named tuple: made on every insertion, in a third of a frozen dataclass's time.)"""

    vertex: int
    removed: list[int]
    created: list[int]
    created_rows: np.ndarray


class DelaunayTriangulation:
    """Incremental Delaunay triangulation of points in a d-dimensional box, d >= 1.

    Starts with the 2^d box corners triangulated by the Kuhn (Freudenthal) triangulation,
    d! simplices.  Points inserted later must lie in the closed box.  Methods taking a
    simplex id need an alive one (ViewplanValueError otherwise); check :meth:`is_alive`.

    Parameters
    ----------
    lower, upper : (d,) float, the box; ``lower < upper`` componentwise.
    """

    _ROW_ARRAYS = ("_vertices", "_neighbors", "_spheres", "_to_barycentric")
    _ROW_FLAGS = ("_mark", "_slot", "_verdict_stamp", "_verdict", "_free", "_cavity", "_scratch")

    def __init__(self, lower: Any, upper: Any) -> None:
        lower = np.asarray(lower, dtype=float).ravel()
        upper = np.asarray(upper, dtype=float).ravel()
        if lower.shape != upper.shape or lower.size == 0:
            raise ViewplanValueError("lower and upper must be non-empty and of equal length")
        if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
            raise ViewplanValueError("box bounds must be finite")
        if np.any(upper <= lower):
            raise ViewplanValueError("every box bound needs lower < upper")
        d = lower.size
        self.dim = d
        self.lower = lower
        self.upper = upper
        self._duplicate_dist = _DUPLICATE_RTOL * float(np.linalg.norm(upper - lower))
        self._duplicate_dist2 = self._duplicate_dist**2
        # facet j of a simplex = its vertex columns other than j
        self._facet_cols = np.array([[c for c in range(d + 1) if c != j] for j in range(d + 1)])

        bits = (np.arange(2**d)[:, None] >> np.arange(d)) & 1
        self._points = np.empty((max(2 ** (d + 1), 64), d))
        self._points[: 2**d] = np.where(bits == 1, upper, lower)
        self._vertex_simplex = np.zeros(len(self._points), dtype=np.int64)
        self._vertex_slot = np.zeros(len(self._points), dtype=np.int64)  # edge log scratch
        self._vertex_tag = np.full(len(self._points), -1, dtype=np.int64)
        self.n_points = 2**d
        self._views: dict[str, np.ndarray] = {}  # see _read_only

        kuhn = _kuhn_simplices(d)
        capacity = max(256, 4 * len(kuhn))
        self._vertices = np.empty((capacity, d + 1), dtype=np.int32)
        self._neighbors = np.empty((capacity, d + 1), dtype=np.int32)
        self._spheres = np.empty((capacity, d + 2))  # centre, radius^2, centre error bound
        # cached walking transforms only where they are cheap to keep (d*d floats a row)
        self._cache_barycentric = d <= _CACHE_BARYCENTRIC_DIM
        side = d if self._cache_barycentric else 0
        self._to_barycentric = np.empty((capacity, side, side))
        self._id_of = np.full(capacity, -1, dtype=np.int64)  # -1: a free row
        self._mark = np.zeros(capacity, dtype=np.int64)
        self._slot = np.zeros(capacity, dtype=np.int64)  # scratch for de-duplication
        self._verdict_stamp = np.zeros(capacity, dtype=np.int64)  # exact in-sphere verdicts
        self._verdict = np.zeros(capacity, dtype=np.int8)  # ... valid for _exact_stamp
        self._exact_stamp = 0
        self._free = np.zeros(capacity, dtype=np.int64)  # stack of removed simplices' rows
        self._n_free = 0
        self._cavity = np.zeros(capacity, dtype=np.int64)  # scratch: a cavity's rows
        self._scratch = np.zeros(capacity, dtype=np.int64)  # scratch: rows handed back
        self._n_rows = 0  # rows ever used
        self._table_ids = np.empty(capacity, dtype=np.int64)  # issued ids, increasing
        self._table_rows = np.empty(capacity, dtype=np.int32)  # the row each id was given
        self._table_len = 0
        self._dense_from = 0  # table[dense_pos:] holds ids dense_from, dense_from + 1, ...
        self._dense_pos = 0
        self._n_ids = 0
        self._stamp = 0
        self._n_alive = 0
        rows = self._allocate(len(kuhn))
        local = self._match_facets(kuhn)
        self._write(rows, kuhn, np.where(local >= 0, rows[local], -1))
        self._last = int(rows[-1])
        # the edge set: sorted keys, and the edges added / removed since (logs)
        kernels = _kernels()
        pairs = kernels.edges(self._vertices, rows, self.n_points)
        self._edge_keys = (pairs[:, 0] << kernels.EDGE_SHIFT) | pairs[:, 1]
        self._edges_added = np.empty(1024, dtype=np.int64)
        self._edges_removed = np.empty(1024, dtype=np.int64)
        self._n_added = self._n_removed = 0
        self._next_tag = 0

    # ----------------------------------------------------------------- accessors
    def _read_only(self, name: str) -> np.ndarray:
        """A read-only view of the whole array ``self.<name>``, made once per array (an
        array is replaced when it grows): slices of it are read-only views too, without
        the ~1 us of setting a view's flags on every access."""
        array = getattr(self, name)
        view = self._views.get(name)
        if view is None or view.base is not array:
            view = array.view()
            view.flags.writeable = False
            self._views[name] = view
        return view

    @property
    def points(self) -> np.ndarray:
        """(n_points, d) float, all vertices in insertion order (a read-only view)."""
        return self._read_only("_points")[: self.n_points]

    @property
    def n_simplices(self) -> int:
        """Number of alive simplices."""
        return self._n_alive

    def simplex_vertices(self, sid: int) -> np.ndarray:
        """(d+1,) int, vertex ids of simplex ``sid`` (positively oriented order)."""
        return cast(np.ndarray, self._vertices[self._rows([sid])[0]].astype(np.int64))

    def vertices_of(self, sids: Any) -> np.ndarray:
        """(k, d+1) int, vertex ids of alive simplices ``sids`` (vectorised
        :meth:`simplex_vertices`)."""
        return cast(np.ndarray, self._vertices[self._rows(sids)].astype(np.int64))

    def is_alive(self, sid: int) -> bool:
        """Whether simplex ``sid`` is still part of the triangulation."""
        return self._alive_row(sid) >= 0

    def alive(self, sids: Any) -> np.ndarray:
        """(k,) bool, :meth:`is_alive` of each of ``sids`` (vectorised)."""
        sids = np.asarray(sids, dtype=np.int64).ravel()
        n = self._table_len
        if n == 0:
            return np.zeros(sids.size, dtype=bool)
        pos = np.minimum(np.searchsorted(self._table_ids[:n], sids), n - 1)
        return cast(
            np.ndarray,
            (self._table_ids[pos] == sids) & (self._id_of[self._table_rows[pos]] == sids),
        )

    def alive_simplices(self) -> np.ndarray:
        """(m,) int, ids of all alive simplices, increasing."""
        self._compact_table()
        return cast(np.ndarray, self._table_ids[: self._table_len].copy())

    def simplices(self) -> np.ndarray:
        """(m, d+1) int, vertex ids of the alive simplices (rows match ``alive_simplices``)."""
        self._compact_table()
        return self._vertices[self._table_rows[: self._table_len]].astype(np.int64)

    def edges(self) -> np.ndarray:
        """(k, 2) int64, the vertex ids ``(a, b)``, ``a < b``, of every edge of the alive
        simplices once, sorted by ``a`` then ``b``.

        Kept up to date by insertion (each logs the edges it adds and removes), so this
        costs O(edges + changes since the last call), not a pass over the simplices."""
        self._merge_edge_log()
        return cast(np.ndarray, _kernels().edge_pairs(self._edge_keys))

    def _merge_edge_log(self) -> None:
        """Fold the logged edge changes into the sorted edge keys."""
        if self._n_added or self._n_removed:
            self._edge_keys = _kernels().merge_edges(
                self._edge_keys, self._edges_added, self._n_added,
                self._edges_removed, self._n_removed,
            )  # fmt: skip
            self._n_added = self._n_removed = 0

    @property
    def n_rows(self) -> int:
        """Storage rows ever used: every :meth:`rows_of` value is below it.  It follows the
        peak number of alive simplices, not the number of ids issued."""
        return self._n_rows

    @property
    def row_vertices(self) -> np.ndarray:
        """(n_rows, d+1) int32, the vertex ids of every storage row (those of removed
        simplices are stale): a read-only view, valid until the next insertion."""
        return self._read_only("_vertices")[: self._n_rows]

    @property
    def row_ids(self) -> np.ndarray:
        """(capacity,) int64, the id of the simplex at each storage row, -1 for a free
        row: a read-only view, valid until the next insertion."""
        return self._read_only("_id_of")

    def rows_of(self, sids: Any) -> np.ndarray:
        """(k,) int, the storage rows of alive simplices ``sids``, in ``[0, n_rows)``.

        A row stays with its simplex while it is alive and is then recycled for a newer
        one, so per-simplex data kept by a caller in arrays indexed by row take memory in
        proportion to the alive simplices (ids grow with every simplex ever created).
        """
        return self._rows(sids)

    def circumsphere(self, sid: int) -> tuple[np.ndarray, float]:
        """Circumcentre (d,) and squared circumradius of alive simplex ``sid``."""
        row = self._rows([sid])[0]
        return self._spheres[row, : self.dim].copy(), float(self._spheres[row, self.dim])

    def circumspheres(self, sids: Any) -> tuple[np.ndarray, np.ndarray]:
        """Circumcentres (k, d) and squared circumradii (k,) of alive simplices ``sids``."""
        spheres = self._spheres[self._rows(sids)]
        return spheres[:, : self.dim], spheres[:, self.dim]

    def neighbors(self, sid: int) -> np.ndarray:
        """(d+1,) int, the simplex across the facet opposite vertex i; -1 on the box surface."""
        rows = self._neighbors[self._rows([sid])[0]]
        return np.where(rows >= 0, self._id_of[rows], -1)

    def volume(self, sid: int) -> float:
        """Volume of alive simplex ``sid`` (units of the box coordinates to the power d)."""
        return float(self.volumes([sid])[0])

    def volumes(self, sids: Any) -> np.ndarray:
        """(k,) float, volumes of alive simplices ``sids``."""
        corners = self._points[self._vertices[self._rows(sids)]]
        edges = corners[:, 1:] - corners[:, :1]
        return cast(np.ndarray, np.abs(np.linalg.det(edges)) / math.factorial(self.dim))

    def contains(self, sid: int, point: Any, tol: float = 0.0) -> bool:
        """Whether ``point`` (d,) lies in the closed simplex ``sid``.

        With ``tol == 0`` the answer is exact; ``tol > 0`` accepts barycentric coordinates
        down to ``-tol``.
        """
        row = self._rows([sid])[0]
        point = np.asarray(point, dtype=float)
        lowest = float(self._barycentric(row, point).min())
        if math.isfinite(lowest) and (tol > 0 or abs(lowest) > 1e-6):
            return lowest >= -tol
        return min(self._barycentric_exact(row, point)) >= 0

    # ----------------------------------------------------------------- location
    def locate(self, point: Any, start: int | None = None) -> int:
        """Id of an alive simplex containing ``point`` (up to ~1e-10 barycentric slack).

        Walks from ``start`` towards the point, always leaving through the facet with the
        most negative barycentric coordinate.  Without ``start`` the walk begins at the
        last simplex created or, if nearer, at a simplex of the nearest of ~sqrt(n)
        evenly spaced vertices (jump-and-walk).
        """
        point = np.asarray(point, dtype=float)
        return int(self._id_of[self._locate_row(point, start)])

    def _locate_row(self, point: np.ndarray, start: int | None) -> int:
        row = -1 if start is None else self._alive_row(start)
        if row < 0:
            row = self._jump(point)
        steps = self._walk_steps()
        kernels = _kernels()
        while steps > 0:
            row, status, steps = kernels.walk(
                self._points, self._vertices, self._neighbors, self._to_barycentric,
                self._cache_barycentric, row, point, steps, _WALK_TOL,
            )  # fmt: skip
            if status == kernels.FOUND:
                return cast(int, row)
            if status == kernels.OUT_OF_STEPS:
                break
            if status == kernels.NEEDS_EXACT:  # an overflowing sliver: exact coordinates
                exact = self._barycentric_exact(row, point)
                pos = min(range(len(exact)), key=exact.__getitem__)
                if exact[pos] >= 0:
                    return cast(int, row)
                ahead = int(self._neighbors[row, pos])
                if ahead >= 0:
                    row = ahead
                    continue
            # leaving the box: rounding; try the other negative coordinates
            full = self._barycentric(row, point)
            ahead = next(
                (
                    int(self._neighbors[row, j])
                    for j in np.argsort(full)
                    if full[j] < -_WALK_TOL and self._neighbors[row, j] >= 0
                ),
                -1,
            )
            if ahead < 0:
                return cast(int, row)
            row = ahead
        return self._locate_by_scan(point)

    def _walk_steps(self) -> int:
        """Step limit of a walk, ~20 times the simplices along a side of the box."""
        return 100 + 20 * int(round(self._n_alive ** (1.0 / self.dim)))

    def _jump(self, point: np.ndarray) -> int:
        """Row to start a walk from (:func:`~viewplan.optimize.delaunay_kernels.jump`)."""
        return cast(int, _kernels().jump(
            self._points, self.n_points, self._vertices, self._vertex_simplex, self._id_of,
            self._last, point,
        ))  # fmt: skip

    def _locate_by_scan(self, point: np.ndarray) -> int:
        # Fallback when a float walk fails to settle: test every alive simplex at once.
        self._compact_table()
        rows = self._table_rows[: self._table_len]
        origins = self._points[self._vertices[rows, 0]]
        if self._cache_barycentric:
            coords = (self._to_barycentric[rows] @ (point - origins)[:, :, None])[:, :, 0]
        else:
            corners = self._points[self._vertices[rows]]
            edges = np.swapaxes(corners[:, 1:] - corners[:, :1], 1, 2)
            coords = (np.linalg.pinv(edges) @ (point - origins)[:, :, None])[:, :, 0]
        lowest = np.minimum(1.0 - coords.sum(axis=1), coords.min(axis=1))
        return int(rows[np.nanargmax(np.where(np.isfinite(lowest), lowest, -np.inf))])

    def _barycentric_exact(self, row: int, point: np.ndarray) -> list[Fraction]:
        return barycentric_exact(self._points[self._vertices[row]], point)

    def _barycentric(self, row: int, point: np.ndarray) -> np.ndarray:
        """(d+1,) float barycentric coordinates of ``point`` in simplex ``row``."""
        coords = self._edge_coordinates(row, point)
        return np.concatenate(([1.0 - coords.sum()], coords))

    def _edge_coordinates(self, row: int, point: np.ndarray) -> np.ndarray:
        """(d,) float barycentric coordinates 1..d (non-finite for a float-singular sliver)."""
        corners = self._points[self._vertices[row]]
        if self._cache_barycentric:
            return cast(np.ndarray, self._to_barycentric[row] @ (point - corners[0]))
        try:
            return np.linalg.solve((corners[1:] - corners[0]).T, point - corners[0])
        except np.linalg.LinAlgError:
            return np.full(self.dim, np.nan)

    # ----------------------------------------------------------------- insertion
    def insert(self, point: Any, hint: int | None = None, hint_row: int | None = None) -> Insertion:
        """Insert ``point`` (d,), retriangulating its conflict region.

        Parameters
        ----------
        point : (d,) float in the closed box.
        hint : a simplex id near the point (e.g. the one whose circumcentre is inserted);
            the walk starts there instead of at the last created simplex.
        hint_row : the storage row of ``hint`` (:meth:`rows_of`) when the caller knows
            it, which saves looking it up (a row of another simplex means ``hint`` has
            been removed).

        Raises
        ------
        ViewplanValueError (a ValueError) if the point is outside the box, not finite, or
        within 1e-12 box diagonals of an existing vertex.
        """
        p = np.asarray(point, dtype=float).ravel()
        if p.shape != (self.dim,):
            raise ViewplanValueError(f"point must be {self.dim} finite numbers, got {point!r}")
        arguments = self.insertion_arguments(p, hint, hint_row)
        return self.finish_insertion(p, hint, arguments, *_kernels().insert_point(*arguments))

    def insertion_arguments(
        self, p: np.ndarray, hint: int | None = None, hint_row: int | None = None
    ) -> tuple[Any, ...]:
        """The arguments of :func:`~viewplan.optimize.delaunay_kernels.insert_point` that
        insert ``p`` ((d,) float), the walk starting as :meth:`insert` starts it: for a
        compiled caller that inserts within its own kernel and hands the kernel's
        (status, count, vertex, removed, created) to :meth:`finish_insertion`. Each call
        is the start of one insertion (the marks' stamps move on)."""
        if hint is None:
            row = -1
        elif hint_row is None:
            row = self._alive_row(hint)
        else:
            row = hint_row if self._id_of[hint_row] == hint else -1
        self._exact_stamp += 1
        queued = self._stamp + 1
        self._stamp += 2
        counters = np.array([
            self._n_free, self._n_rows, self._n_ids, self._table_len, self._n_alive,
            self._n_added, self._n_removed, self._next_tag,
        ])  # fmt: skip
        return (
            self._points, self.n_points, self._vertices, self._neighbors, self._spheres,
            self._to_barycentric, self._cache_barycentric, self._mark, self._slot,
            self._verdict_stamp, self._verdict, self._exact_stamp, p, self.lower, self.upper,
            row, self._last, self._walk_steps(), _WALK_TOL, queued, self.dim <= _LOOKAHEAD_DIM,
            self._cavity, self._scratch, self._duplicate_dist2, self._id_of,
            self._vertex_simplex, self._free, self._table_ids, self._table_rows, counters,
            len(self._edge_keys), self._vertex_slot, self._vertex_tag, self._edges_added,
            self._edges_removed,
        )  # fmt: skip

    def finish_insertion(
        self, p: np.ndarray, hint: int | None, arguments: tuple[Any, ...], status: int,
        count: int, vertex: int, removed: np.ndarray, created: np.ndarray,
    ) -> Insertion:  # fmt: skip
        """The insertion of ``p`` begun by :meth:`insertion_arguments` (``arguments``,
        ``hint``) after ``insert_point`` returned (status, count, vertex, removed,
        created): its record if inserted, else the rest of the insertion, step by step
        (or the ValueError of :meth:`insert`)."""
        kernels = _kernels()
        if status == kernels.DONE:  # the common case, in one call
            self.n_points += 1
            return self._inserted(vertex, removed, created, arguments[INSERTION_COUNTERS])
        if status == kernels.OUTSIDE:
            if not np.all(np.isfinite(p)):
                numbers = f"{self.dim} finite numbers"
                raise ViewplanValueError(f"point must be {numbers}, got {p.tolist()}")
            raise ViewplanValueError(f"point {p.tolist()} lies outside the box")
        if status == kernels.DUPLICATE:  # (its gap is within the tolerance)
            self._refuse_duplicate(p, vertex, 0.0)  # raises
        elif status == kernels.NEEDS_ROOM:
            cavity = self._cavity[:count].copy()
        else:  # the exact or rounding cases, step by step (the same cavity)
            cavity = self._grow_cavity(p, self._locate_row(p, hint))
            self._refuse_duplicate(p, *kernels.nearest_vertex(
                self._points, self._vertices, cavity, len(cavity), p
            ))  # fmt: skip
        return self._retriangulate(p, cavity)

    def _retriangulate(self, p: np.ndarray, cavity: np.ndarray) -> Insertion:
        """Make room, then replace the rows ``cavity`` (marked with the current stamp)
        by the star of the new vertex ``p``."""
        kernels = _kernels()
        n_cav = len(cavity)
        most = n_cav * (self.dim + 1)  # new simplices: at most one per cavity facet
        if self._table_len - (self._n_alive - n_cav) > max((self._n_alive - n_cav) // 4, 4096):
            self._compact_table()  # before issuing: the new ids start the dense tail
        if self._n_rows + most > len(self._id_of):
            self._grow_rows(max(self._n_rows + most, 2 * len(self._id_of)))
        self._reserve_table(self._table_len + most)
        self._reserve_edge_log(most * max(self.dim, 2) // 2)
        vid = self._add_point(p)
        counters = np.array([
            self._n_free, self._n_rows, self._n_ids, self._table_len, self._n_alive,
            self._n_added, self._n_removed, self._next_tag,
        ])  # fmt: skip
        removed = np.empty(n_cav, dtype=np.int64)
        created = np.empty(most, dtype=np.int64)
        k = kernels.retriangulate(
            self._points, self._vertices, self._neighbors, self._spheres,
            self._to_barycentric, self._cache_barycentric, self._mark, self._id_of,
            self._vertex_simplex, self._free, self._table_ids, self._table_rows, counters,
            cavity, n_cav, self._stamp, p, vid, removed, created, self._slot,
            self._vertex_slot, self._vertex_tag, self._edges_added, self._edges_removed,
        )  # fmt: skip
        return self._inserted(vid, removed, created[:k], counters)

    def _inserted(
        self, vid: int, removed: np.ndarray, created: np.ndarray, counters: np.ndarray
    ) -> Insertion:
        """Take the storage counters back from a kernel; the insertion's record."""
        self._take_counters(counters, created)
        ids = range(self._n_ids - len(created), self._n_ids)  # issued in order of creation
        return Insertion(vid, removed.tolist(), list(ids), created)

    def _take_counters(self, counters: np.ndarray, created: np.ndarray) -> None:
        """The storage counters back from a kernel that created the rows ``created``."""
        (
            self._n_free, self._n_rows, self._n_ids, self._table_len, self._n_alive,
            self._n_added, self._n_removed, self._next_tag,
        ) = counters.tolist()  # fmt: skip
        self._last = int(created[-1])

    def finish_inserted(self, arguments: tuple[Any, ...], created: np.ndarray) -> None:
        """:meth:`finish_insertion` of an insertion that ``insert_point`` completed
        (status DONE, ``created`` its created rows), without making its record."""
        self.n_points += 1
        self._take_counters(arguments[INSERTION_COUNTERS], created)

    def _refuse_duplicate(self, p: np.ndarray, vertex: int, gap2: float) -> None:
        """Raise if the vertex nearest to ``p`` (at squared distance ``gap2``) is ``p``."""
        if gap2 <= self._duplicate_dist2:
            raise ViewplanValueError(
                f"point {p.tolist()} duplicates vertex {vertex} {self._points[vertex].tolist()}"
            )

    def _in_conflict(self, p: np.ndarray, rows: np.ndarray) -> np.ndarray:
        """(k,) bool: ``p`` strictly inside the exact circumsphere of each simplex."""
        spheres = self._spheres[rows]
        d = self.dim
        inside, unsure = insphere_filter(p, spheres[:, :d], spheres[:, d], spheres[:, d + 1])
        for k in np.flatnonzero(unsure):
            inside[k] = self._exact_conflict(p, int(rows[k]))
        return inside

    def _exact_conflict(self, p: np.ndarray, row: int) -> bool:
        return insphere_exact(self._points[self._vertices[row]], p, positive=True) > 0

    def _conflict_seed(self, p: np.ndarray, tested: np.ndarray) -> int:
        # The walk ends in (or within rounding of) a simplex containing p; such a simplex
        # is in conflict.  Look a few rings beyond the ``tested`` ones if rounding left
        # us just beside it.
        seen = tested
        frontier = tested
        for _ in range(4):
            hits = frontier[self._in_conflict(p, frontier)]
            if hits.size:
                return int(hits[0])
            ring = self._neighbors[frontier].ravel()
            frontier = np.setdiff1d(ring[ring >= 0], seen)
            seen = np.union1d(seen, frontier)
        self._compact_table()
        rows = self._table_rows[: self._table_len]
        hits = rows[self._in_conflict(p, rows)]
        if hits.size:
            return int(hits[0])
        # A simplex holding p in its closed hull is in conflict unless p is its vertex.
        gaps = ((self._points[: self.n_points] - p) ** 2).sum(axis=1)
        nearest = int(np.argmin(gaps))
        self._refuse_duplicate(p, nearest, float(gaps[nearest]))
        raise RuntimeError(f"no simplex in conflict with {p.tolist()}: triangulation corrupt")

    def _grow_cavity(self, p: np.ndarray, start: int) -> np.ndarray:
        """Rows of all simplices in conflict with ``p``, found from ``start`` outwards.

        The conflict region is connected, so a breadth-first search through conflicting
        simplices finds all of it (:func:`~viewplan.optimize.delaunay_kernels.grow_cavity`).
        A round tests the unvisited neighbours of the last round's conflicts; up to
        ``_LOOKAHEAD_DIM`` dimensions their unvisited neighbours join the same batch.
        Testing is exact, so a conflict found a ring early is still a cavity member, and
        the search then goes on from the outer ring's conflicts only.  (The look-ahead
        dates from the numpy version, where fewer rounds meant fewer calls; it is kept
        because it fixes the order of the cavity and so the simplex ids.)  Rows the float
        filter cannot decide are decided exactly here and the search is run again with
        the verdicts recorded.
        """
        kernels = _kernels()
        self._exact_stamp += 1
        seed, seeded = start, False
        while True:
            queued = self._stamp + 1  # tested (or about to be), not in conflict
            self._stamp += 2  # queued + 1: tested and in conflict
            status, count = kernels.grow_cavity(
                self._points, self._vertices, self._neighbors, self._spheres, self._mark,
                self._slot, self._verdict_stamp, self._verdict, self._exact_stamp, p, seed,
                queued, self.dim <= _LOOKAHEAD_DIM, seeded, self._cavity, self._scratch,
            )  # fmt: skip
            if status == kernels.DONE:
                return cast(np.ndarray, self._cavity[:count].copy())
            rows = self._scratch[:count].copy()
            if status == kernels.NEEDS_EXACT:
                for row in rows.tolist():
                    self._verdict[row] = self._exact_conflict(p, row)
                self._verdict_stamp[rows] = self._exact_stamp
                continue  # from scratch with new marks: same order as without the stop
            # NO_SEED: the walk ended just beside the cavity (or, within its slack, beside
            # the vertex p duplicates: the tested rows hold the simplices around it)
            self._refuse_duplicate(p, *kernels.nearest_vertex(
                self._points, self._vertices, rows, len(rows), p
            ))  # fmt: skip
            seed, seeded = self._conflict_seed(p, rows), True
            self._stamp -= 2  # keep the marks of the tested rows

    # ----------------------------------------------------------------- storage
    def _add_point(self, p: np.ndarray) -> int:
        if self.n_points == len(self._points):
            self._points = np.concatenate([self._points, np.empty_like(self._points)])
            self._vertex_simplex = np.concatenate(
                [self._vertex_simplex, np.zeros_like(self._vertex_simplex)]
            )
            self._vertex_slot = np.concatenate([self._vertex_slot, self._vertex_slot])
            unset = np.full_like(self._vertex_tag, -1)
            self._vertex_tag = np.concatenate([self._vertex_tag, unset])
        self._points[self.n_points] = p
        self.n_points += 1
        return cast(int, self.n_points - 1)

    def _allocate(self, k: int) -> np.ndarray:
        """Fresh rows and ids for the k simplices of the initial triangulation."""
        if self._n_rows + k > len(self._id_of):
            self._grow_rows(max(self._n_rows + k, 2 * len(self._id_of)))
        rows = np.arange(self._n_rows, self._n_rows + k)
        ids = np.arange(self._n_ids, self._n_ids + k)
        self._n_rows += k
        self._n_ids += k
        self._id_of[rows] = ids
        end = self._table_len + k
        self._reserve_table(end)
        self._table_ids[self._table_len : end] = ids
        self._table_rows[self._table_len : end] = rows
        self._table_len = end
        return rows

    def _reserve_edge_log(self, room: int) -> None:
        """Room for ``room`` more entries in each edge log; the logs are folded into the
        edge keys once they outgrow them (so they stay within the edge set's size)."""
        if self._n_added + self._n_removed > max(len(self._edge_keys), 4096):
            self._merge_edge_log()
        for name, used in (("_edges_added", self._n_added), ("_edges_removed", self._n_removed)):
            old = getattr(self, name)
            if used + room > len(old):
                grown = np.empty(max(used + room, 2 * len(old)), dtype=np.int64)
                grown[:used] = old[:used]
                setattr(self, name, grown)

    def _reserve_table(self, size: int) -> None:
        """Room for ``size`` entries in the id table."""
        if size > len(self._table_ids):
            capacity = max(size, 2 * len(self._table_ids))
            for name in ("_table_ids", "_table_rows"):
                old = getattr(self, name)
                grown = np.empty(capacity, dtype=old.dtype)
                grown[: self._table_len] = old[: self._table_len]
                setattr(self, name, grown)

    def _compact_table(self) -> None:
        """Drop the id table's entries of removed simplices (order kept)."""
        n = self._table_len
        ids, rows = self._table_ids[:n], self._table_rows[:n]
        keep = self._id_of[rows] == ids
        kept = int(np.count_nonzero(keep))
        if kept < n:
            ids[:kept], rows[:kept] = ids[keep], rows[keep]
        self._table_len = self._dense_pos = kept
        self._dense_from = self._n_ids

    def _alive_row(self, sid: int) -> int:
        """Storage row of simplex ``sid``, -1 unless it is alive."""
        sid = int(sid)
        if sid >= self._dense_from:
            pos = self._dense_pos + sid - self._dense_from
            if sid >= self._n_ids:
                return -1
        else:
            pos = int(np.searchsorted(self._table_ids[: self._dense_pos], sid))
            if pos == self._dense_pos:
                return -1
        row = int(self._table_rows[pos])
        return row if self._table_ids[pos] == sid and self._id_of[row] == sid else -1

    def _grow_rows(self, capacity: int) -> None:
        used = len(self._id_of)
        for name in self._ROW_ARRAYS:
            old = getattr(self, name)
            grown = np.empty((capacity, *old.shape[1:]), dtype=old.dtype)
            grown[:used] = old
            setattr(self, name, grown)
        for name in self._ROW_FLAGS:
            old = getattr(self, name)
            grown = np.zeros(capacity, dtype=old.dtype)
            grown[:used] = old
            setattr(self, name, grown)
        grown = np.full(capacity, -1, dtype=np.int64)
        grown[:used] = self._id_of
        self._id_of = grown

    def _write(self, rows: np.ndarray, vertex_rows: np.ndarray, neighbor_rows: np.ndarray) -> None:
        """Fill allocated rows with simplices, caching their circumspheres."""
        d = self.dim
        self._vertices[rows] = vertex_rows
        self._neighbors[rows] = neighbor_rows
        corners = self._points[vertex_rows]
        with np.errstate(over="ignore", invalid="ignore", divide="ignore"):  # slivers
            centres, radii2, err, to_barycentric = circumspheres(corners)
        overflow = ~(np.isfinite(centres).all(axis=1) & np.isfinite(radii2))
        if overflow.any():  # a finite stand-in; the infinite error bound forces exact tests
            centres[overflow] = corners[overflow, 0]
            radii2[overflow] = 1.0
            err[overflow] = np.inf
        self._spheres[rows, :d] = centres
        self._spheres[rows, d] = radii2
        self._spheres[rows, d + 1] = err
        if self._cache_barycentric:
            self._to_barycentric[rows] = to_barycentric
        self._mark[rows] = 0
        self._vertex_simplex[vertex_rows.ravel()] = np.repeat(rows, d + 1)
        self._n_alive += len(rows)

    def _match_facets(self, vertex_rows: np.ndarray) -> np.ndarray:
        """Neighbours among a batch of simplices (k, d+1) by pairing equal facets: (k, d+1)
        int64, the partner's index within the batch, -1 where a facet has none."""
        k, width = vertex_rows.shape
        facets = np.sort(vertex_rows[:, self._facet_cols], axis=2).reshape(k * width, -1)
        order = np.lexsort(facets.T[::-1])
        ranked = facets[order]
        pair = np.flatnonzero((ranked[1:] == ranked[:-1]).all(axis=1))
        first, second = order[pair], order[pair + 1]
        neighbors = np.full(k * width, -1, dtype=np.int64)
        neighbors[first] = second // width
        neighbors[second] = first // width
        return neighbors.reshape(k, width)

    def _rows(self, sids: Any) -> np.ndarray:
        """Storage rows of alive simplex ids; ViewplanValueError for unknown or removed."""
        sids = np.asarray(sids, dtype=np.int64).ravel()
        rows = np.empty(sids.size, dtype=np.int64)
        bad = _kernels().rows_of(
            self._table_ids, self._table_rows, self._table_len, self._id_of, sids, rows
        )
        if bad >= 0:
            raise ViewplanValueError(f"no alive simplex with id {int(sids[bad])}")
        return rows


def _kuhn_simplices(d: int) -> np.ndarray:
    """(d!, d+1) corner ids of the Kuhn triangulation of the cube, positively oriented.

    Simplex of permutation ``pi``: walk from corner 0 setting bits ``pi[0], pi[1], ...``.
    """
    rows = []
    for perm in itertools.permutations(range(d)):
        corner, row = 0, [0]
        for axis in perm:
            corner |= 1 << axis
            row.append(corner)
        rows.append(row)
    simplices = np.array(rows)
    unit = ((simplices[:, :, None] >> np.arange(d)) & 1).astype(float)
    negative = np.linalg.det(unit[:, 1:] - unit[:, :1]) < 0
    simplices[negative, -2:] = simplices[negative, -1:-3:-1]
    return simplices
