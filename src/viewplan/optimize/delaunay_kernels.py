"""Compiled (numba) kernels of the incremental Delaunay triangulation.

:class:`~viewplan.optimize.delaunay.DelaunayTriangulation` keeps its storage in numpy
arrays; these functions walk, grow the conflict region and retriangulate it in place, one
insertion at a time, so an insertion costs one call (:func:`insert_point`) instead of
~100 numpy calls on arrays of 3-30 rows. They follow the numpy code they replaced step
by step (the same breadth-first order, rows recycled in the same order), so the
triangulation, its simplex ids and rows are the same.

Exactness stays in Python: where the float in-sphere filter cannot decide
(:func:`~viewplan.optimize.predicates.insphere_filter`'s bound), :func:`grow_cavity`
returns the undecided rows; the caller decides them exactly, records the verdicts and
calls again. Likewise :func:`walk` hands back the rare steps that need exact barycentric
coordinates or leave the box. Status codes are the module constants below.

Array arguments (k = d + 1): ``points`` (n, d) float; ``vertices``, ``neighbors`` (rows,
k) int32; ``spheres`` (rows, d + 2) float (centre, squared radius, centre error bound);
``to_bary`` (rows, d, d) float (or (rows, 0, 0) when not cached); ``mark``,
``verdict_stamp``, ``id_of`` (rows,) int64; ``verdict`` (rows,) int8.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numpy as np
from numba import njit

from viewplan.optimize.lu_kernels import lu_factor, lu_solve

Array = np.ndarray[Any, Any]
_F = TypeVar("_F", bound=Callable[..., Any])


def _compiled(function: _F) -> _F:
    """``numba.njit(cache=True)``, typed for mypy (numba ships no type hints)."""
    return cast(_F, njit(cache=True)(function))


EPS = float(np.finfo(float).eps)

FOUND = 0  # walk: the row contains the point (within the slack)
NEEDS_EXACT = 1  # walk: non-finite float coordinates; grow_cavity: rows to decide exactly
LEAVES_BOX = 2  # walk: the step would leave the box (rounding)
OUT_OF_STEPS = 3  # walk: the step limit was reached
NO_SEED = 4  # grow_cavity: the start and its ring are not in conflict
DONE = 5  # grow_cavity: the cavity is complete; insert_point: the point is inserted
OUTSIDE = 6  # insert_point: the point is outside the box or not finite
DUPLICATE = 7  # insert_point: the point duplicates a vertex
NEEDS_ROOM = 8  # insert_point: an array must grow (or be compacted) first


@_compiled
def _edge_coordinates(
    points: Array, vertices: Array, to_bary: Array, cached: bool, row: int, p: Array,
    lam: Array, work: Array, rhs: Array, perm: Array,
) -> bool:  # fmt: skip
    """Barycentric coordinates 1..d of p in ``row`` into ``lam``; False if not finite.
    ``work`` (d, d), ``rhs`` (d,), ``perm`` (d,) int: scratch."""
    d = p.shape[0]
    v0 = vertices[row, 0]
    if cached:
        for i in range(d):
            acc = 0.0
            for j in range(d):
                acc += to_bary[row, i, j] * (p[j] - points[v0, j])
            lam[i] = acc
    else:  # solve sum_i lam_i (v_i - v0) = p - v0, partial pivoting
        for r in range(d):
            for c in range(d):
                work[r, c] = points[vertices[row, c + 1], r] - points[v0, r]
            rhs[r] = p[r] - points[v0, r]
        if not lu_factor(work, perm):
            return False
        lu_solve(work, perm, rhs, lam)
    return bool(np.all(np.isfinite(lam)))


@_compiled
def walk(
    points: Array, vertices: Array, neighbors: Array, to_bary: Array, cached: bool, row: int,
    p: Array, steps: int, tol: float,
) -> tuple[int, int, int]:  # fmt: skip
    """Walk from ``row`` towards ``p``, leaving through the most negative coordinate.

    Returns (row, status, steps left): FOUND, NEEDS_EXACT (``row``'s float coordinates
    are not finite), LEAVES_BOX (the exit facet of ``row`` is on the box surface) or
    OUT_OF_STEPS.
    """
    d = p.shape[0]
    lam = np.empty(d)
    work = np.empty((d, d))
    rhs = np.empty(d)
    perm = np.empty(d, dtype=np.int64)
    while steps > 0:
        steps -= 1
        if not _edge_coordinates(points, vertices, to_bary, cached, row, p, lam, work, rhs, perm):
            return row, NEEDS_EXACT, steps
        pos = 0
        total = 0.0
        for i in range(d):
            total += lam[i]
            if lam[i] < lam[pos]:
                pos = i
        lowest = lam[pos]
        lam0 = 1.0 - total
        if lam0 < lowest:
            lowest, pos = lam0, 0
        else:
            pos += 1
        if lowest >= -tol:
            return row, FOUND, steps
        ahead = neighbors[row, pos]
        if ahead < 0:
            return row, LEAVES_BOX, steps
        row = ahead
    return row, OUT_OF_STEPS, steps


@_compiled
def _unvisited(
    neighbors: Array, mark: Array, slot: Array, rows: Array, n_rows: int, queued: int, out: Array
) -> tuple[Array, int]:  # fmt: skip
    """Distinct neighbours of ``rows[:n_rows]`` not marked this search, the last copy of
    each kept, in order, written to ``out`` (grown if needed); marks them. Returns
    (out, count)."""
    k = neighbors.shape[1]
    need = n_rows * k
    if out.shape[0] < need:
        out = np.empty(max(need, 2 * out.shape[0]), dtype=np.int64)
    ring = np.empty(need, dtype=np.int64)
    n = 0
    for a in range(n_rows):
        for j in range(k):
            nb = neighbors[rows[a], j]
            if nb >= 0 and mark[nb] < queued:
                ring[n] = nb
                n += 1
    for i in range(n):
        slot[ring[i]] = i  # the last write wins
    count = 0
    for i in range(n):
        if slot[ring[i]] == i:
            out[count] = ring[i]
            count += 1
    for i in range(count):
        mark[out[i]] = queued
    return out, count


@_compiled
def grow_cavity(
    points: Array, vertices: Array, neighbors: Array, spheres: Array, mark: Array,
    slot: Array, verdict_stamp: Array, verdict: Array, exact_stamp: int, p: Array,
    start: int, queued: int, look_ahead: bool, seeded: bool, cavity: Array, pending: Array,
) -> tuple[int, int]:  # fmt: skip
    """Rows of all simplices in conflict with ``p`` (breadth-first from ``start``).

    Each round tests the unvisited neighbours of the last round's conflicts (and, with
    ``look_ahead``, their unvisited neighbours in the same batch). ``queued`` and
    ``queued + 1`` are this search's marks (tested / in conflict). With ``seeded``,
    ``start`` is a known conflict. Rows the float filter cannot decide use the verdict
    recorded with ``exact_stamp``, else they are returned for an exact decision.

    Returns (status, count): DONE with the cavity in ``cavity[:count]``; NEEDS_EXACT
    with the undecided rows in ``pending[:count]``; NO_SEED with the tested rows in
    ``pending[:count]``.
    """
    d = p.shape[0]
    member = queued + 1
    n_cav = 0
    inner = np.empty(16, dtype=np.int64)
    outer = np.empty(16, dtype=np.int64)
    hits = np.empty(16, dtype=np.int64)
    first = np.empty(1, dtype=np.int64)
    first[0] = start
    if seeded:
        mark[start] = member
        cavity[0] = start
        n_cav = 1
        inner, n_inner = _unvisited(neighbors, mark, slot, first, 1, queued, inner)
    else:
        mark[start] = queued
        ring, n_ring = _unvisited(neighbors, mark, slot, first, 1, queued, outer)
        if inner.shape[0] < n_ring + 1:
            inner = np.empty(n_ring + 1, dtype=np.int64)
        inner[0] = start
        inner[1 : n_ring + 1] = ring[:n_ring]
        n_inner = n_ring + 1
    bound_scale = 4 * (d + 2) * EPS
    while n_inner > 0:
        n_outer = 0
        if look_ahead:
            outer, n_outer = _unvisited(neighbors, mark, slot, inner, n_inner, queued, outer)
        total = n_inner + n_outer
        if hits.shape[0] < total:
            hits = np.empty(2 * total, dtype=np.int64)
        n_pending = 0
        n_hits = 0
        for i in range(total):
            row = inner[i] if i < n_inner else outer[i - n_inner]
            dist2 = 0.0
            for t in range(d):
                diff = spheres[row, t] - p[t]
                dist2 += diff * diff
            radii2 = spheres[row, d]
            power = radii2 - dist2
            bound = (
                bound_scale * (radii2 + dist2)
                + 2.01 * (math.sqrt(radii2) + math.sqrt(dist2)) * spheres[row, d + 1]
            )
            if power > bound:
                inside = True
            elif abs(power) > bound:
                inside = False
            elif verdict_stamp[row] == exact_stamp:
                inside = verdict[row] > 0
            else:
                pending[n_pending] = row
                n_pending += 1
                continue
            if inside:
                hits[n_hits] = i
                n_hits += 1
        if n_pending:
            return NEEDS_EXACT, n_pending
        if n_cav == 0 and n_hits == 0:  # the walk ended just beside the cavity
            pending[:n_inner] = inner[:n_inner]
            return NO_SEED, n_inner
        grow_from = n_cav
        for h in range(n_hits):
            i = hits[h]
            row = inner[i] if i < n_inner else outer[i - n_inner]
            mark[row] = member
            cavity[n_cav] = row
            n_cav += 1
            if look_ahead and i < n_inner:
                grow_from += 1
        # the next round: neighbours of this round's outer-ring hits (with look-ahead the
        # inner ring's neighbours are all tested already) or of all its hits
        inner, n_inner = _unvisited(
            neighbors, mark, slot, cavity[grow_from:n_cav], n_cav - grow_from, queued, inner
        )
    return DONE, n_cav


@_compiled
def nearest_vertex(
    points: Array, vertices: Array, rows: Array, n_rows: int, p: Array
) -> tuple[int, float]:  # fmt: skip
    """(vertex id, squared distance) of the vertex of ``rows[:n_rows]`` nearest to p."""
    best, best_d2 = -1, np.inf
    for a in range(n_rows):
        for j in range(vertices.shape[1]):
            v = vertices[rows[a], j]
            d2 = 0.0
            for t in range(p.shape[0]):
                diff = points[v, t] - p[t]
                d2 += diff * diff
            if d2 < best_d2:
                best, best_d2 = v, d2
    return best, best_d2


@_compiled
def _invert(edges: Array, inverse: Array, work: Array) -> None:
    """Float inverse of the (d, d) ``edges`` into ``inverse`` (Gauss-Jordan, partial
    pivoting); the pseudo-inverse of a float-singular sliver (the a-posteriori error
    bound measures either). ``work`` (d, 2 d): scratch. Step c reads the left half's
    columns c.. only, so its updates skip the columns before c (reduced already; the
    right half, the inverse, is the same bit for bit)."""
    d = edges.shape[0]
    for r in range(d):
        for c in range(d):
            work[r, c] = edges[r, c]
            work[r, d + c] = 1.0 if r == c else 0.0
    for c in range(d):
        best = c
        for r in range(c + 1, d):
            if abs(work[r, c]) > abs(work[best, c]):
                best = r
        if work[best, c] == 0.0:
            inverse[:, :] = np.linalg.pinv(edges)
            return
        if best != c:
            for t in range(c, 2 * d):
                work[c, t], work[best, t] = work[best, t], work[c, t]
        pivot = work[c, c]
        for t in range(c + 1, 2 * d):
            work[c, t] /= pivot
        for r in range(d):
            if r != c and work[r, c] != 0.0:
                factor = work[r, c]
                for t in range(c + 1, 2 * d):
                    work[r, t] -= factor * work[c, t]
    for r in range(d):
        for c in range(d):
            inverse[r, c] = work[r, d + c]


UNPIVOTED_DEFECT = 1e-10  # _write_sphere: above this |I - X E|, invert with pivoting


@_compiled
def _invert_unpivoted(edges: Array, inverse: Array, work: Array) -> bool:
    """Float inverse of the (d, d) ``edges`` into ``inverse`` by Gauss-Jordan without
    pivoting (each row scaled by its pivot's reciprocal); False at a zero pivot. Its
    fixed pattern of operations compiles to much faster code than pivoting's; the
    caller measures the result's defect and inverts with pivoting if it is poor.
    ``work`` (d, 2 d): scratch (its left half)."""
    d = edges.shape[0]
    for r in range(d):
        for c in range(d):
            work[r, c] = edges[r, c]
            inverse[r, c] = 1.0 if r == c else 0.0
    for c in range(d):
        pivot = work[c, c]
        if pivot == 0.0:
            return False
        scale = 1.0 / pivot
        for t in range(d):
            work[c, t] *= scale
            inverse[c, t] *= scale
        for r in range(d):
            if r != c:
                factor = work[r, c]
                for t in range(d):
                    work[r, t] -= factor * work[c, t]
                    inverse[r, t] -= factor * inverse[c, t]
    return True


@_compiled
def _defect(edges: Array, inverse: Array, edges_norm: float) -> tuple[float, float]:
    """(``|X|``, a bound on ``|I - X E|``) for the float inverse ``X`` (``inverse``) of
    the float ``E`` (``edges``, Frobenius norm ``edges_norm``), Frobenius norms, the
    product's rounding included."""
    d = edges.shape[0]
    inverse_norm2 = 0.0
    defect2 = 0.0
    for r in range(d):
        for c in range(d):
            inverse_norm2 += inverse[r, c] * inverse[r, c]
            acc = 0.0
            for t in range(d):
                acc += inverse[r, t] * edges[t, c]
            if r == c:
                acc -= 1.0
            defect2 += acc * acc
    inverse_norm = math.sqrt(inverse_norm2)
    return inverse_norm, math.sqrt(defect2) + (2.02 * (d + 2) * EPS) * (inverse_norm * edges_norm)


@_compiled
def write_sphere(
    points: Array, vertices: Array, spheres: Array, to_bary: Array, cached: bool, row: int
) -> None:  # fmt: skip
    """Cache the circumsphere of ``row`` with a bound on its centre's error (the
    computation of :func:`viewplan.optimize.predicates.circumspheres`, one simplex); a
    non-finite sphere gets a finite stand-in with an infinite bound (always exact).
    Without ``cached`` walking transforms (d > 4) the inverse comes from
    :func:`_invert_unpivoted` unless its defect passes :data:`UNPIVOTED_DEFECT` (the
    bound holds for any approximate inverse; its tightness follows the defect)."""
    d = points.shape[1]
    _write_sphere(points, vertices, spheres, to_bary, cached, row, np.empty((4 * d + 3, d)))


@_compiled
def _write_sphere(
    points: Array, vertices: Array, spheres: Array, to_bary: Array, cached: bool, row: int,
    scratch: Array,
) -> None:  # fmt: skip
    """:func:`write_sphere` with its scratch arrays in ``scratch`` (4 d + 3, d)."""
    d = points.shape[1]
    v0 = vertices[row, 0]
    edges = scratch[:d]
    inverse = scratch[d : 2 * d]
    work = scratch[2 * d : 4 * d].reshape((d, 2 * d))
    rhs = scratch[4 * d]
    centre = scratch[4 * d + 1]
    offset = scratch[4 * d + 2]  # the float centre minus v0, as the bound needs it
    for i in range(d):
        acc = 0.0
        for t in range(d):
            e = points[vertices[row, i + 1], t] - points[v0, t]
            edges[i, t] = e
            acc += e * e
        rhs[i] = acc
    edges_norm2 = 0.0
    for i in range(d):
        edges_norm2 += rhs[i]
    edges_norm = math.sqrt(edges_norm2)
    if cached or not _invert_unpivoted(edges, inverse, work):  # the walk's transform:
        _invert(edges, inverse, work)  # always pivoted (the same floats as ever)
    inverse_norm, defect_norm = _defect(edges, inverse, edges_norm)
    if not (cached or defect_norm <= UNPIVOTED_DEFECT):  # a poor unpivoted inverse
        _invert(edges, inverse, work)
        inverse_norm, defect_norm = _defect(edges, inverse, edges_norm)
    radii2 = 0.0
    for t in range(d):
        acc = 0.0
        for i in range(d):
            acc += inverse[t, i] * rhs[i]
        centre[t] = points[v0, t] + 0.5 * acc
        offset[t] = centre[t] - points[v0, t]
        radii2 += offset[t] * offset[t]
    residual2 = 0.0
    for i in range(d):
        acc = 0.0
        for t in range(d):
            acc += edges[i, t] * offset[t]
        r = 2.0 * acc - rhs[i]
        residual2 += r * r
    residual_norm = math.sqrt(residual2) + (4 * (d + 3) * EPS) * (
        2.02 * math.sqrt(radii2) * edges_norm + edges_norm2
    )
    err = np.inf
    if defect_norm < 0.5:
        err = 0.505 * inverse_norm * residual_norm / (1.0 - defect_norm)
        if not math.isfinite(err):
            err = np.inf
    finite = math.isfinite(radii2)
    for t in range(d):
        spheres[row, t] = centre[t]
        finite = finite and math.isfinite(spheres[row, t])
    spheres[row, d] = radii2
    spheres[row, d + 1] = err
    if not finite:  # a finite stand-in; the infinite error bound forces exact tests
        for t in range(d):
            spheres[row, t] = points[v0, t]
        spheres[row, d] = 1.0
        spheres[row, d + 1] = np.inf
    if cached:
        for r in range(d):
            for c in range(d):
                to_bary[row, r, c] = inverse[c, r]


@_compiled
def _link_star(
    vertices: Array, neighbors: Array, mark: Array, member: int, position: Array,
    cavity: Array, n_cav: int, source: Array, pos: Array, k: int, local: Array,
) -> None:  # fmt: skip
    """Neighbours among the ``k`` new simplices (the cones over the kept boundary facets
    ``(source[i], pos[i])`` of the cavity, rows marked ``member``): ``local[i, j]`` the
    index of the simplex across facet j of new simplex i, -1 if none (-1 also across
    facet ``pos[i]``, which faces the old triangulation).

    Facet j of new simplex i holds the new vertex and the ridge R of its base facet
    without column j. The partner's base is the next boundary facet holding R, found by
    turning about R through the cavity from ``source[i]`` (leaving by the facet opposite
    column j, then each time by the other facet holding R); a skipped (coplanar box)
    facet there means facet j lies on the box surface. ``position`` (rows,): scratch.
    """
    width = vertices.shape[1]
    star = np.full((n_cav, width), -1, dtype=np.int64)  # base facet -> new simplex
    for a in range(n_cav):
        position[cavity[a]] = a
    for i in range(k):
        star[position[source[i]], pos[i]] = i
        for j in range(width):
            local[i, j] = -1
    for i in range(k):
        for j in range(width):
            if j == pos[i] or local[i, j] >= 0:
                continue
            cell, leave, other = source[i], j, vertices[source[i], pos[i]]
            for _ in range(n_cav + 1):
                ahead = neighbors[cell, leave]
                if ahead < 0 or mark[ahead] != member:  # a boundary facet holding R
                    break
                # in ``ahead``: leave next by the facet opposite ``other``; the vertex
                # across the facet just crossed becomes the other one off R
                entered = -1
                for c in range(width):
                    if neighbors[ahead, c] == cell:
                        entered = c
                    if vertices[ahead, c] == other:
                        leave = c
                cell, other = ahead, vertices[ahead, entered]
            else:
                raise RuntimeError("turning about a ridge did not leave the cavity")
            partner = star[position[cell], leave]
            local[i, j] = partner
            if partner >= 0:
                for c in range(width):
                    if vertices[cell, c] == other:
                        local[partner, c] = i


EDGE_SHIFT = 32  # an edge (a, b), a < b, as the key a << EDGE_SHIFT | b


PAIR_TABLE_BYTES = 1 << 22  # _edge_changes' table of vertex pairs, at most


@_compiled
def _edge_changes(
    vertices: Array, cavity: Array, n_cav: int, position: Array, source: Array, pos: Array,
    k: int, vid: int, vertex_slot: Array, vertex_tag: Array, added: Array, n_added: int,
    removed: Array, n_removed: int, tag: int,
) -> tuple[int, int, int]:  # fmt: skip
    """Log the edges an insertion adds and removes (keys, :data:`EDGE_SHIFT`), before the
    cavity's rows are overwritten.

    The new simplices are the cones from ``vid`` over the boundary facets kept
    (facet ``pos[i]`` of row ``source[i]``, ``i < k``): their new edges join ``vid`` to
    the facets' vertices. An edge of the cavity survives iff a kept boundary facet holds
    it: the simplices around an edge are connected through the facets holding it, so an
    outer simplex holding it is reached through such a facet, and a new simplex holds it
    only in its facet. The cavity's m vertices are numbered 0..m-1 and their pairs
    marked in an (m, m) table (in blocks of rows when that would pass
    :data:`PAIR_TABLE_BYTES`). ``position[row]``: a cavity row's index in ``cavity``;
    ``vertex_slot``, ``vertex_tag`` (per vertex, int64): scratch, tags below ``tag``
    are stale. Returns (n_added, n_removed, next tag).
    """
    width = vertices.shape[1]
    local = np.empty(n_cav * width, dtype=np.int64)  # local number -> vertex id
    numbered = np.empty((n_cav, width), dtype=np.int64)  # the cavity's local numbers
    m = 0
    for a in range(n_cav):
        for c in range(width):
            v = vertices[cavity[a], c]
            if vertex_tag[v] != tag:
                vertex_tag[v] = tag
                vertex_slot[v] = m
                local[m] = v
                m += 1
            numbered[a, c] = vertex_slot[v]
    joined = np.zeros(m, dtype=np.bool_)  # on a kept facet: joined to vid
    for i in range(k):
        for c in range(width):
            if c != pos[i]:
                joined[vertex_slot[vertices[source[i], c]]] = True
    for u in range(m):
        if joined[u]:
            added[n_added] = (local[u] << EDGE_SHIFT) | vid
            n_added += 1
    block = max(1, min(m, PAIR_TABLE_BYTES // max(m, 1)))
    pairs = np.empty((block, m), dtype=np.uint8)  # 1: a cavity edge, 2: also kept
    for first in range(0, m, block):
        end = min(first + block, m)
        pairs[:, :] = 0
        for a in range(n_cav):
            for x in range(width):
                for y in range(x + 1, width):
                    u, w = numbered[a, x], numbered[a, y]
                    if u > w:
                        u, w = w, u
                    if first <= u < end:
                        pairs[u - first, w] = 1
        for i in range(k):
            a = position[source[i]]
            for x in range(width):
                for y in range(x + 1, width):
                    if x != pos[i] and y != pos[i]:
                        u, w = numbered[a, x], numbered[a, y]
                        if u > w:
                            u, w = w, u
                        if first <= u < end:
                            pairs[u - first, w] = 2
        for u in range(first, end):
            for w in range(u + 1, m):
                if pairs[u - first, w] == 1:
                    va, vb = local[u], local[w]
                    removed[n_removed] = (min(va, vb) << EDGE_SHIFT) | max(va, vb)
                    n_removed += 1
    return n_added, n_removed, tag + 1


@_compiled
def edge_pairs(keys: Array) -> Array:
    """(k, 2) int64, the vertex pairs ``(a, b)`` of the edge keys ``keys`` (k,)
    (:data:`EDGE_SHIFT`), in their order."""
    out = np.empty((keys.shape[0], 2), dtype=np.int64)
    low = (1 << EDGE_SHIFT) - 1
    for i in range(keys.shape[0]):
        out[i, 0] = keys[i] >> EDGE_SHIFT
        out[i, 1] = keys[i] & low
    return out


@_compiled
def merge_edges(
    base: Array, added: Array, n_added: int, removed: Array, n_removed: int
) -> Array:  # fmt: skip
    """The sorted edge keys ``base`` with ``added[:n_added]`` (none in ``base``) joined
    and ``removed[:n_removed]`` (each in one of them, once) taken out, sorted."""
    joined = np.sort(added[:n_added])
    gone = np.sort(removed[:n_removed])
    out = np.empty(base.shape[0] + n_added, dtype=np.int64)
    i = j = r = n = 0
    while i < base.shape[0] or j < n_added:
        if j == n_added or (i < base.shape[0] and base[i] < joined[j]):
            key = base[i]
            i += 1
        else:
            key = joined[j]
            j += 1
        if r < n_removed and gone[r] == key:
            r += 1
            continue
        out[n] = key
        n += 1
    merged: Array = out[:n].copy()
    return merged


@_compiled
def retriangulate(
    points: Array, vertices: Array, neighbors: Array, spheres: Array, to_bary: Array,
    cached: bool, mark: Array, id_of: Array, vertex_simplex: Array, free: Array,
    table_ids: Array, table_rows: Array, counters: Array, cavity: Array, n_cav: int,
    member: int, p: Array, vid: int, removed: Array, created: Array, position: Array,
    vertex_slot: Array, vertex_tag: Array, edges_added: Array, edges_removed: Array,
) -> int:  # fmt: skip
    """Replace the cavity ``cavity[:n_cav]`` (rows marked ``member``) by the star of
    vertex ``vid`` at ``p`` over its boundary, in place.

    ``counters`` (int64): n_free, n_rows, n_ids, table_len, n_alive, then the edge log's
    n_added, n_removed and next tag (:func:`_edge_changes`), updated. The cavity's
    rows join the free stack and its ids go to ``removed[:n_cav]``; the new simplices take
    rows from the top of the free stack, then fresh rows, and the next ids; their rows go
    to ``created``. The caller guarantees room: ``n_rows + n_cav * (d + 1)`` rows and
    table entries, and ``n_cav * (d + 1) * max(d, 2) / 2`` entries in each edge log.
    Box-surface facets lying in a box face through ``p`` are skipped. ``position``
    (rows,) int64: scratch. Returns the number of new simplices.
    """
    d = p.shape[0]
    width = d + 1
    most = n_cav * width
    source = np.empty(most, dtype=np.int64)
    pos = np.empty(most, dtype=np.int64)
    outer = np.empty(most, dtype=np.int64)
    k = 0
    for a in range(n_cav):
        row = cavity[a]
        for j in range(width):
            nb = neighbors[row, j]
            if nb >= 0 and mark[nb] == member:
                continue
            if nb < 0:  # a box-surface facet: skip it if it lies in a face through p
                coplanar = False
                for t in range(d):
                    same = True
                    for c in range(width):
                        if c != j and points[vertices[row, c], t] != p[t]:
                            same = False
                            break
                    if same:
                        coplanar = True
                        break
                if coplanar:
                    continue
            source[k], pos[k], outer[k] = row, j, nb
            k += 1
    new_vertices = np.empty((k, width), dtype=np.int32)
    slots = np.empty(k, dtype=np.int64)
    for i in range(k):
        for c in range(width):
            new_vertices[i, c] = vertices[source[i], c]
        new_vertices[i, pos[i]] = vid
        slots[i] = -1
        if outer[i] >= 0:  # which slot of the outer simplex points at the cavity
            for s in range(width):
                if neighbors[outer[i], s] == source[i]:
                    slots[i] = s
                    break
    local = np.empty((k, width), dtype=np.int64)
    _link_star(vertices, neighbors, mark, member, position, cavity, n_cav, source, pos, k, local)
    counters[5], counters[6], counters[7] = _edge_changes(
        vertices, cavity, n_cav, position, source, pos, k, vid, vertex_slot, vertex_tag,
        edges_added, counters[5], edges_removed, counters[6], counters[7],
    )  # fmt: skip

    n_free, n_rows, n_ids, table_len, n_alive = (
        counters[0], counters[1], counters[2], counters[3], counters[4],
    )  # fmt: skip
    scratch = np.empty((4 * d + 3, d))
    for a in range(n_cav):
        removed[a] = id_of[cavity[a]]
        id_of[cavity[a]] = -1
        free[n_free] = cavity[a]
        n_free += 1
    n_alive -= n_cav
    reused = min(k, n_free)
    for i in range(reused):
        created[i] = free[n_free - reused + i]
    n_free -= reused
    for i in range(reused, k):
        created[i] = n_rows
        n_rows += 1
    for i in range(k):
        row = created[i]
        id_of[row] = n_ids
        table_ids[table_len] = n_ids
        table_rows[table_len] = row
        n_ids += 1
        table_len += 1
    for i in range(k):
        row = created[i]
        for c in range(width):
            vertices[row, c] = new_vertices[i, c]
            partner = local[i, c]
            neighbors[row, c] = created[partner] if partner >= 0 else -1
        neighbors[row, pos[i]] = outer[i]
        _write_sphere(points, vertices, spheres, to_bary, cached, row, scratch)
        mark[row] = 0
        for c in range(width):
            vertex_simplex[new_vertices[i, c]] = row
    n_alive += k
    for i in range(k):
        if outer[i] >= 0:
            neighbors[outer[i], slots[i]] = created[i]
    counters[0], counters[1], counters[2], counters[3], counters[4] = (
        n_free, n_rows, n_ids, table_len, n_alive,
    )  # fmt: skip
    return k


@_compiled
def _squared_distance(points: Array, v: int, p: Array) -> float:
    """|points[v] - p|^2, summed in numpy's order for a row of d terms (one after the
    other below 8, eight interleaved partial sums above; d <= 128), so that it equals
    ``((points[v] - p) ** 2).sum()`` bit for bit."""
    d = p.shape[0]
    total = 0.0
    if d < 8:
        for t in range(d):
            diff = points[v, t] - p[t]
            total += diff * diff
        return total
    partial = np.empty(8)
    for t in range(8):
        diff = points[v, t] - p[t]
        partial[t] = diff * diff
    tail = d - d % 8
    for start in range(8, tail, 8):
        for t in range(8):
            diff = points[v, start + t] - p[start + t]
            partial[t] += diff * diff
    total = float(
        ((partial[0] + partial[1]) + (partial[2] + partial[3]))
        + ((partial[4] + partial[5]) + (partial[6] + partial[7]))
    )
    for t in range(tail, d):
        diff = points[v, t] - p[t]
        total += diff * diff
    return total


@_compiled
def jump(
    points: Array, n_points: int, vertices: Array, vertex_simplex: Array, id_of: Array,
    last: int, p: Array,
) -> int:  # fmt: skip
    """The row to start a walk to ``p`` from: a simplex of the vertex nearest to ``p``
    among every ~sqrt(n)-th vertex (from the newest back) and the first vertex of the
    last created simplex ``last`` (the first of equally near ones), or ``last`` if that
    vertex's recorded simplex has been removed."""
    step = max(1, int(math.sqrt(n_points)))
    best, best_d2 = -1, np.inf
    for v in range(n_points - 1, -1, -step):
        d2 = _squared_distance(points, v, p)
        if d2 < best_d2:
            best, best_d2 = v, d2
    v = vertices[last, 0]
    if _squared_distance(points, v, p) < best_d2:
        best = v
    row = vertex_simplex[best]
    return row if id_of[row] >= 0 else last


@_compiled
def insert_point(
    points: Array, n_points: int, vertices: Array, neighbors: Array, spheres: Array,
    to_bary: Array, cached: bool, mark: Array, slot: Array, verdict_stamp: Array,
    verdict: Array, exact_stamp: int, p: Array, lower: Array, upper: Array, row: int,
    last: int, steps: int, tol: float, queued: int, look_ahead: bool, cavity: Array,
    pending: Array, duplicate2: float, id_of: Array, vertex_simplex: Array, free: Array,
    table_ids: Array, table_rows: Array, counters: Array, n_edge_keys: int,
    vertex_slot: Array, vertex_tag: Array, edges_added: Array, edges_removed: Array,
) -> tuple[int, int, int, Array, Array]:  # fmt: skip
    """The common case of an insertion in one call: check that ``p`` lies in the box
    ``[lower, upper]``, :func:`walk` from ``row`` (from :func:`jump`'s row if -1), then
    :func:`grow_cavity` from where it ends (not seeded), refuse a duplicate (the
    cavity's vertex nearest to ``p`` within ``sqrt(duplicate2)``), and, if every array
    has room, store ``p`` as vertex ``n_points`` and :func:`retriangulate`.

    ``counters`` as for :func:`retriangulate`. Room: ``n_points < len(points)``, the
    rows, id table and edge logs :func:`retriangulate` needs, the id table not due for
    compaction (more stale entries than max(a quarter of the simplices left after
    removing the cavity, 4096)) and the edge logs not due to be merged (more entries
    than max(``n_edge_keys``, 4096)).

    Returns (status, count, vertex, removed ids, created rows): DONE (inserted);
    DUPLICATE (``vertex`` is the duplicate); NEEDS_ROOM (the cavity is in
    ``cavity[:count]``, nothing changed); OUTSIDE (outside the box or not finite); any
    other status of the walk or the cavity when the caller must take the step-by-step
    path (nothing changed but marks older than ``queued + 2``).
    """
    none = np.empty(0, dtype=np.int64)
    for t in range(p.shape[0]):
        if not (lower[t] <= p[t] <= upper[t]):  # NaN too
            return OUTSIDE, 0, -1, none, none
    if row < 0:
        row = jump(points, n_points, vertices, vertex_simplex, id_of, last, p)
    row, status, steps = walk(points, vertices, neighbors, to_bary, cached, row, p, steps, tol)
    if status != FOUND:
        return status, 0, -1, none, none
    status, count = grow_cavity(
        points, vertices, neighbors, spheres, mark, slot, verdict_stamp, verdict,
        exact_stamp, p, row, queued, look_ahead, False, cavity, pending,
    )  # fmt: skip
    if status != DONE:
        return status, 0, -1, none, none
    vertex, gap2 = nearest_vertex(points, vertices, cavity, count, p)
    if gap2 <= duplicate2:
        return DUPLICATE, count, vertex, none, none
    most = count * vertices.shape[1]
    left = counters[4] - count  # simplices left after removing the cavity
    log_room = most * max(p.shape[0], 2) // 2
    if (
        n_points == points.shape[0]
        or counters[3] - left > max(left // 4, 4096)
        or counters[1] + most > id_of.shape[0]
        or counters[3] + most > table_ids.shape[0]
        or counters[5] + counters[6] > max(n_edge_keys, 4096)
        or counters[5] + log_room > edges_added.shape[0]
        or counters[6] + log_room > edges_removed.shape[0]
    ):
        return NEEDS_ROOM, count, vertex, none, none
    points[n_points] = p
    removed = np.empty(count, dtype=np.int64)
    created = np.empty(most, dtype=np.int64)
    k = retriangulate(
        points, vertices, neighbors, spheres, to_bary, cached, mark, id_of,
        vertex_simplex, free, table_ids, table_rows, counters, cavity, count, queued + 1,
        p, n_points, removed, created, slot, vertex_slot, vertex_tag, edges_added,
        edges_removed,
    )  # fmt: skip
    return DONE, count, n_points, removed, created[:k]


@_compiled
def rows_of(
    table_ids: Array, table_rows: Array, table_len: int, id_of: Array, sids: Array,
    out: Array,
) -> int:  # fmt: skip
    """Storage rows of simplex ids ``sids`` (m,) into ``out`` by binary search of the
    sorted id table; returns the index of the first id that is not alive, or -1."""
    for i in range(sids.shape[0]):
        sid = sids[i]
        low, high = 0, table_len
        while low < high:
            middle = (low + high) // 2
            if table_ids[middle] < sid:
                low = middle + 1
            else:
                high = middle
        if low == table_len or table_ids[low] != sid or id_of[table_rows[low]] != sid:
            return i
        out[i] = table_rows[low]
    return -1


@_compiled
def edges(vertices: Array, rows: Array, n_points: int) -> Array:
    """(k, 2) int64, every edge ``(a, b)``, ``a < b``, of the simplices ``rows`` once,
    sorted by ``a`` then ``b``: bucketed by ``a``, de-duplicated with a stamp per
    vertex, each bucket sorted (O(entries + edges log degree), no global sort)."""
    width = vertices.shape[1]
    count = np.zeros(n_points + 1, dtype=np.int64)
    for row in rows:
        for i in range(width):
            for j in range(i + 1, width):
                count[min(vertices[row, i], vertices[row, j]) + 1] += 1
    for a in range(n_points):
        count[a + 1] += count[a]
    ends = np.empty(count[n_points], dtype=np.int64)
    fill = count[:n_points].copy()
    for row in rows:
        for i in range(width):
            for j in range(i + 1, width):
                a, b = vertices[row, i], vertices[row, j]
                low = min(a, b)
                ends[fill[low]] = max(a, b)
                fill[low] += 1
    seen = np.full(n_points, -1, dtype=np.int64)
    out = np.empty((count[n_points], 2), dtype=np.int64)
    k = 0
    for a in range(n_points):
        start = k
        for e in range(count[a], count[a + 1]):
            b = ends[e]
            if seen[b] != a:
                seen[b] = a
                out[k, 1] = b
                k += 1
        out[start:k, 1] = np.sort(out[start:k, 1])
        out[start:k, 0] = a
    edge_list: Array = out[:k].copy()
    return edge_list
