"""Incremental Delaunay triangulation: validity invariants, scipy agreement, degeneracies."""

from __future__ import annotations

import math
from fractions import Fraction
from itertools import product

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial import Delaunay

from viewplan.errors import ViewplanValueError
from viewplan.optimize import delaunay_kernels
from viewplan.optimize.delaunay import DelaunayTriangulation
from viewplan.optimize.predicates import (
    barycentric_exact,
    circumspheres,
    insphere_exact,
    insphere_filter,
    solve_exact,
)


# --------------------------------------------------------------------------- checks
def exact_circumcentre(vertices: np.ndarray) -> list[Fraction]:
    rows = [[Fraction(x) for x in row] for row in vertices.tolist()]
    v0 = rows[0]
    system = [[2 * (a - b) for a, b in zip(row, v0, strict=True)] for row in rows[1:]]
    rhs = [sum(a * a - b * b for a, b in zip(row, v0, strict=True)) for row in rows[1:]]
    return solve_exact(system, rhs)


def exact_det(matrix: np.ndarray) -> Fraction:
    rows = [[Fraction(x) for x in row] for row in matrix.tolist()]
    det = Fraction(1)
    for col in range(len(rows)):
        pivot = next((r for r in range(col, len(rows)) if rows[r][col] != 0), None)
        if pivot is None:
            return Fraction(0)
        if pivot != col:
            rows[col], rows[pivot] = rows[pivot], rows[col]
            det = -det
        det *= rows[col][col]
        for r in range(col + 1, len(rows)):
            factor = rows[r][col] / rows[col][col]
            rows[r] = [a - factor * b for a, b in zip(rows[r], rows[col], strict=True)]
    return det


def facet_on_box_surface(corners: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> bool:
    """All facet vertices share a coordinate equal to a box bound."""
    return bool(
        np.any(np.all(corners == lower, axis=0)) or np.any(np.all(corners == upper, axis=0))
    )


def assert_valid(dt: DelaunayTriangulation, sphere_rtol: float = 1e-9) -> None:
    """Every invariant of a Delaunay triangulation of the box, checked independently."""
    d = dt.dim
    points = dt.points
    sids = dt.alive_simplices()
    simplices = dt.simplices()
    corners = points[simplices]  # (m, d+1, d)

    # positively oriented, non-degenerate (exactly, where floats underflow); volumes tile
    edges = corners[:, 1:] - corners[:, :1]
    dets = np.linalg.det(edges)
    for row in np.flatnonzero(~(dets > 1e-200)):
        assert exact_det(edges[row]) > 0, "a simplex is degenerate or negatively oriented"
    box_volume = float(np.prod(dt.upper - dt.lower))
    assert math.isclose(dets.sum() / math.factorial(d), box_volume, rel_tol=1e-9)
    assert math.isclose(dt.volumes(sids).sum(), box_volume, rel_tol=1e-9)
    # every vertex is used
    assert set(np.unique(simplices)) == set(range(dt.n_points))

    # adjacency: symmetric and consistent with shared facets; -1 only on the box surface
    alive = set(sids.tolist())
    for row, sid in enumerate(sids):
        own = simplices[row]
        for i, other in enumerate(dt.neighbors(sid)):
            facet = set(own.tolist()) - {own[i]}
            if other < 0:
                assert facet_on_box_surface(points[sorted(facet)], dt.lower, dt.upper)
                continue
            assert other in alive
            back = dt.neighbors(other).tolist()
            assert back.count(sid) == 1
            theirs = dt.simplex_vertices(other)
            assert set(theirs.tolist()) - {theirs[back.index(sid)]} == facet

    # empty circumspheres, against circumspheres recomputed here (exactly for slivers)
    for row in range(len(simplices)):
        if np.linalg.cond(edges[row]) > 1e8:
            others = np.setdiff1d(np.arange(dt.n_points), simplices[row])
            assert all(insphere_exact(corners[row], points[v]) <= 0 for v in others)
            continue
        centre = np.linalg.solve(2 * edges[row], (edges[row] ** 2).sum(axis=1)) + corners[row, 0]
        radius2 = ((corners[row, 0] - centre) ** 2).sum()
        cached_centre, cached_radius2 = dt.circumsphere(sids[row])
        np.testing.assert_allclose(cached_centre, centre, rtol=1e-7, atol=1e-9)
        dist2 = ((points - centre) ** 2).sum(axis=1)
        assert np.all(dist2 >= radius2 * (1 - sphere_rtol)), "a vertex is inside a circumsphere"
        assert math.isclose(cached_radius2, radius2, rel_tol=1e-7, abs_tol=1e-12)


def sorted_simplices(simplices: np.ndarray) -> set[tuple[int, ...]]:
    return set(map(tuple, np.sort(simplices, axis=1).tolist()))


def cospherical_count(points: np.ndarray, simplex: tuple[int, ...], rtol: float = 1e-9) -> int:
    corners = points[list(simplex)]
    edges = corners[1:] - corners[0]
    centre = np.linalg.solve(2 * edges, (edges**2).sum(axis=1)) + corners[0]
    radius2 = ((corners[0] - centre) ** 2).sum()
    dist2 = ((points - centre) ** 2).sum(axis=1)
    return int(np.sum(np.abs(dist2 - radius2) <= rtol * radius2))


def search_like_points(dt: DelaunayTriangulation, count: int) -> None:
    """Insert like the paper's search: the biggest simplex's circumcentre if it lies in
    the box, else the midpoint of that simplex's longest edge."""
    for _ in range(count):
        sids = dt.alive_simplices()
        sid = int(sids[np.argmax(dt.volumes(sids))])
        centre, _ = dt.circumsphere(sid)
        if np.all(centre >= dt.lower) and np.all(centre <= dt.upper):
            candidate = centre
        else:
            corners = dt.points[dt.simplex_vertices(sid)]
            pairs = [(a, b) for a in range(len(corners)) for b in range(a)]
            a, b = max(pairs, key=lambda ab: np.sum((corners[ab[0]] - corners[ab[1]]) ** 2))
            candidate = 0.5 * (corners[a] + corners[b])
        try:
            dt.insert(candidate, hint=sid)
        except ViewplanValueError:  # the circumcentre coincides with a vertex
            candidate = dt.points[dt.simplex_vertices(sid)].mean(axis=0)
            dt.insert(candidate, hint=sid)


# --------------------------------------------------------------------------- predicates
def test_insphere_exact_on_unit_square():
    triangle = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    assert insphere_exact(triangle, np.array([1.0, 1.0])) == 0  # the fourth corner
    assert insphere_exact(triangle, np.array([0.5, 0.5])) == 1
    assert insphere_exact(triangle, np.array([1.0, 1.0 + 2**-50])) == -1
    assert insphere_exact(triangle, np.array([1.0, 1.0 - 2**-50])) == 1


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), d=st.integers(1, 5), flip=st.booleans())
def test_insphere_exact_matches_rational_circumcentre(seed, d, flip):
    rng = np.random.default_rng(seed)
    vertices = rng.integers(0, 8, size=(d + 1, d)) / 8.0  # small dyadics: often co-spherical
    if flip:
        vertices = vertices[::-1].copy()  # either orientation
    if exact_det(vertices[1:] - vertices[0]) == 0:
        return
    centre = exact_circumcentre(vertices)
    radius2 = sum((Fraction(a) - c) ** 2 for a, c in zip(vertices[0].tolist(), centre, strict=True))
    for point in rng.integers(0, 8, size=(6, d)) / 8.0:
        gap = radius2 - sum(
            (Fraction(a) - c) ** 2 for a, c in zip(point.tolist(), centre, strict=True)
        )
        assert insphere_exact(vertices, point) == (gap > 0) - (gap < 0)


@settings(max_examples=60, deadline=None)
def kernel_circumspheres(vertices: np.ndarray):
    """The compiled kernel's cached spheres of simplices (k, d+1, d), as circumspheres()."""
    k, width, d = vertices.shape
    points = vertices.reshape(k * width, d).copy()
    rows = np.arange(k * width, dtype=np.int32).reshape(k, width)
    spheres = np.empty((k, d + 2))
    to_bary = np.empty((k, d, d))
    for row in range(k):
        delaunay_kernels.write_sphere(points, rows, spheres, to_bary, True, row)
    return spheres[:, :d], spheres[:, d], spheres[:, d + 1], to_bary


def kernel_circumspheres_uncached(vertices: np.ndarray):
    """The same without the walking transform (d > 4): the unpivoted inverse first."""
    k, width, d = vertices.shape
    points = vertices.reshape(k * width, d).copy()
    rows = np.arange(k * width, dtype=np.int32).reshape(k, width)
    spheres = np.empty((k, d + 2))
    for row in range(k):
        delaunay_kernels.write_sphere(points, rows, spheres, np.empty((k, 0, 0)), False, row)
    return spheres[:, :d], spheres[:, d], spheres[:, d + 1], None


@pytest.mark.parametrize(
    "spheres_of", [circumspheres, kernel_circumspheres, kernel_circumspheres_uncached]
)
@settings(deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    d=st.integers(2, 6),
    squash=st.sampled_from([1.0, 1e-4, 1e-8]),
)
def test_circumcentre_error_bound_holds(spheres_of, seed, d, squash):
    rng = np.random.default_rng(seed)
    vertices = rng.random((3, d + 1, d))
    vertices[:, -1] = vertices[:, :-1].mean(axis=1) + squash * vertices[:, -1]  # slivers
    centres, radii2, err, _ = spheres_of(vertices)
    for k in range(3):
        exact = exact_circumcentre(vertices[k])
        gap = math.sqrt(
            sum((Fraction(c) - e) ** 2 for c, e in zip(centres[k].tolist(), exact, strict=True))
        )
        assert gap <= err[k]


@pytest.mark.parametrize("d", [2, 5, 6])
@pytest.mark.parametrize("lead", [0.0, 1e-14, 1e-300])
def test_uncached_sphere_pivots_where_its_unpivoted_inverse_is_poor(d, lead):
    # the first edge vector's first coordinate is (almost) zero: the unpivoted inverse
    # fails or loses all accuracy; the bound must still hold and stay tight (a
    # well-conditioned simplex of unit size: ~1e-14-1e-13 with pivoting)
    rng = np.random.default_rng(d)
    vertices = np.vstack([np.zeros(d), np.eye(d)[::-1] + 0.25 * rng.random((d, d))])
    vertices[1, 0] = lead
    centres, radii2, err, _ = kernel_circumspheres_uncached(vertices[None])
    exact = exact_circumcentre(vertices)
    pairs = zip(centres[0].tolist(), exact, strict=True)
    gap = math.sqrt(sum((Fraction(c) - e) ** 2 for c, e in pairs))
    assert gap <= err[0] < 1e-12
    assert math.isclose(radii2[0], float(sum(e * e for e in exact)), rel_tol=1e-12)


@pytest.mark.parametrize(
    "spheres_of", [circumspheres, kernel_circumspheres, kernel_circumspheres_uncached]
)
@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), d=st.integers(2, 6), shift=st.integers(-60, 60))
def test_insphere_filter_never_contradicts_exact(spheres_of, seed, d, shift):
    # points on, and a few ulps off, the circumsphere of a random simplex
    rng = np.random.default_rng(seed)
    vertices = rng.random((1, d + 1, d))
    centres, radii2, err, _ = spheres_of(vertices)
    direction = rng.normal(size=d)
    direction /= np.linalg.norm(direction)
    point = centres[0] + direction * math.sqrt(radii2[0]) * (1 + shift * 2**-52)
    inside, unsure = insphere_filter(point, centres, radii2, err)
    sign = insphere_exact(vertices[0], point)
    if not unsure[0]:
        assert inside[0] == (sign > 0)


def test_barycentric_exact_sums_to_one_and_reconstructs():
    vertices = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]])
    lam = barycentric_exact(vertices, np.array([0.25, 0.5, 0.125]))
    assert lam == [Fraction(1, 8), Fraction(1, 4), Fraction(1, 2), Fraction(1, 8)]


# --------------------------------------------------------------------------- construction
@pytest.mark.parametrize("d", [1, 2, 3, 4])
def test_initial_kuhn_triangulation(d):
    dt = DelaunayTriangulation(-np.ones(d), 2 * np.ones(d))
    assert dt.n_points == 2**d
    assert len(dt.alive_simplices()) == math.factorial(d)
    corner3 = dt.points[3 % 2**d]
    assert corner3[0] == 2.0 and (d == 1 or corner3[1] == 2.0)
    assert_valid(dt)
    for sid in dt.alive_simplices():  # all corners co-spherical: one common circumsphere
        centre, radius2 = dt.circumsphere(sid)
        np.testing.assert_allclose(centre, 0.5 * np.ones(d))
        assert math.isclose(radius2, d * 1.5**2)


@pytest.mark.parametrize(
    ("lower", "upper"), [([0.0], [0.0]), ([0.0, 1.0], [1.0]), ([], []), ([0.0], [np.inf])]
)
def test_bad_box_is_refused(lower, upper):
    with pytest.raises(ViewplanValueError):
        DelaunayTriangulation(lower, upper)


# --------------------------------------------------------------------------- insertion
@pytest.mark.parametrize("d", [1, 2, 3, 4])
def test_random_insertions_stay_valid_after_every_step(d):
    rng = np.random.default_rng(d)
    dt = DelaunayTriangulation(np.zeros(d), np.ones(d))
    for point in rng.random((25 if d < 4 else 12, d)):
        assert_valid_insertion(dt, point)
        assert_valid(dt)


def assert_valid_insertion(dt: DelaunayTriangulation, point: np.ndarray) -> None:
    alive = dt.alive_simplices()
    volume_before = dict(zip(alive.tolist(), dt.volumes(alive).tolist(), strict=True))
    before = set(volume_before)
    next_sid = max(before) + 1
    insertion = dt.insert(point)
    assert insertion.vertex == dt.n_points - 1
    np.testing.assert_array_equal(dt.points[insertion.vertex], point)
    assert set(insertion.removed) <= before
    assert not any(dt.is_alive(s) for s in insertion.removed)
    assert all(dt.is_alive(s) and s >= next_sid for s in insertion.created)
    assert set(dt.alive_simplices().tolist()) == (before - set(insertion.removed)) | set(
        insertion.created
    )
    assert all(insertion.vertex in dt.simplex_vertices(s) for s in insertion.created)
    np.testing.assert_array_equal(
        dt.vertices_of(insertion.created),
        np.array([dt.simplex_vertices(s) for s in insertion.created]),
    )
    removed_volume = sum(volume_before[s] for s in insertion.removed)
    assert math.isclose(removed_volume, dt.volumes(insertion.created).sum(), rel_tol=1e-9)
    with pytest.raises(ViewplanValueError, match="no alive simplex"):
        dt.circumsphere(insertion.removed[0])


@pytest.mark.parametrize(("dim", "seed", "per_side"), [(2, 7, 5), (3, 8, 6)])
def test_matches_scipy_exactly_with_points_on_the_box_surface(dim, seed, per_side):
    # Interior points plus random points on every box side (edges in 2D, faces in 3D):
    # no side is left with d + 2 empty co-spherical corners, so the Delaunay
    # triangulation is unique and the simplex sets must be equal.
    rng = np.random.default_rng(seed)
    points = [rng.random((150, dim))]
    for axis, side in product(range(dim), (0.0, 1.0)):
        surface = rng.random((per_side, dim))
        surface[:, axis] = side
        points.append(surface)
    dt = DelaunayTriangulation(np.zeros(dim), np.ones(dim))
    for point in rng.permutation(np.concatenate(points)):
        dt.insert(point)
    reference = Delaunay(dt.points)
    assert sorted_simplices(dt.simplices()) == sorted_simplices(reference.simplices)


@pytest.mark.parametrize("d", [3, 4])
def test_agrees_with_scipy_up_to_cospherical_cells(d):
    # With only interior points the box's lower-dimensional faces keep co-spherical
    # corner sets, so two valid Delaunay triangulations may differ there -- but only in
    # simplices whose circumsphere carries more than d+1 points.
    rng = np.random.default_rng(d)
    dt = DelaunayTriangulation(np.zeros(d), np.ones(d))
    for point in rng.random((120, d)):
        dt.insert(point)
    ours = sorted_simplices(dt.simplices())
    theirs = sorted_simplices(Delaunay(dt.points).simplices)
    assert len(ours & theirs) > 0.9 * len(ours)
    for simplex in ours ^ theirs:
        assert cospherical_count(dt.points, simplex) >= d + 2
    assert_valid(dt)


@pytest.mark.parametrize("d", [2, 3, 4])
def test_search_pattern_circumcentres_and_midpoints(d):
    dt = DelaunayTriangulation(np.zeros(d), np.array([1.0, 2.0, 0.5, 1.5][:d]))
    search_like_points(dt, 40)
    assert_valid(dt)


def test_search_pattern_short_6d_run():
    dt = DelaunayTriangulation(np.zeros(6), np.ones(6))
    search_like_points(dt, 6)
    rng = np.random.default_rng(6)
    for point in rng.random((2, 6)):
        dt.insert(point)
    assert_valid(dt)


@pytest.mark.parametrize(("d", "steps"), [(2, 5), (3, 4), (4, 3)])
def test_regular_grid_in_random_order(d, steps):
    rng = np.random.default_rng(d)
    axis = np.linspace(0.0, 1.0, steps)
    grid = np.array(list(product(axis, repeat=d)))
    interior_or_face = grid[~np.all(np.isin(grid, (0.0, 1.0)), axis=1)]  # corners exist
    dt = DelaunayTriangulation(np.zeros(d), np.ones(d))
    for point in rng.permutation(interior_or_face):
        dt.insert(point)
    assert dt.n_points == len(grid)
    assert_valid(dt)


@pytest.mark.parametrize("d", [2, 3, 4])
def test_box_centre_then_face_and_edge_midpoints(d):
    # the centre is the common circumcentre of all Kuhn simplices: the cavity is the box
    dt = DelaunayTriangulation(np.zeros(d), np.ones(d))
    insertion = dt.insert(0.5 * np.ones(d))
    assert len(insertion.removed) == math.factorial(d)
    assert_valid(dt)
    for axis, side in product(range(d), (0.0, 1.0)):
        face_centre = 0.5 * np.ones(d)
        face_centre[axis] = side
        dt.insert(face_centre)
    if d >= 3:  # in 2D the face centres were the edge midpoints
        for a, b in [(0, 1), (1, 3), (0, 2 ** (d - 1))]:  # edge midpoints between corners
            dt.insert(0.5 * (dt.points[a] + dt.points[b]))
    assert_valid(dt)


grid_values = st.sampled_from([0.0, 0.25, 0.5, 0.75, 1.0, 1 / 3, 2 / 3])
coordinates = st.one_of(grid_values, st.floats(0.0, 1.0))


@settings(max_examples=40, deadline=None)
@given(
    data=st.data(),
    d=st.integers(2, 3),
)
def test_degenerate_point_sets_stay_valid(data, d):
    points = data.draw(
        st.lists(st.lists(coordinates, min_size=d, max_size=d), min_size=1, max_size=25)
    )
    dt = DelaunayTriangulation(np.zeros(d), np.ones(d))
    for point in points:
        gap = np.linalg.norm(dt.points - point, axis=1).min()
        if gap <= 1e-12 * math.sqrt(d):  # the documented duplicate tolerance
            with pytest.raises(ValueError, match="duplicates"):
                dt.insert(point)
        else:
            dt.insert(point)
    assert_valid(dt)


# --------------------------------------------------------------------------- refusals
def test_duplicate_is_refused_without_changing_the_triangulation():
    dt = DelaunayTriangulation(np.zeros(3), np.ones(3))
    dt.insert([0.3, 0.4, 0.5])
    before = sorted_simplices(dt.simplices())
    for duplicate in ([0.3, 0.4, 0.5], [0.3, 0.4, 0.5 + 1e-14], [1.0, 1.0, 0.0]):
        with pytest.raises(ValueError, match="duplicates"):
            dt.insert(duplicate)
    assert sorted_simplices(dt.simplices()) == before
    assert dt.n_points == 9
    assert_valid(dt)


@pytest.mark.parametrize("point", [[1.5, 0.5], [0.5, -1e-9], [np.nan, 0.5], [0.5]])
def test_point_outside_the_box_is_refused(point):
    dt = DelaunayTriangulation(np.zeros(2), np.ones(2))
    with pytest.raises(ViewplanValueError):
        dt.insert(point)


# --------------------------------------------------------------------------- queries
@pytest.mark.parametrize("d", [2, 3, 5])
def test_locate_finds_a_containing_simplex(d):
    rng = np.random.default_rng(d)
    dt = DelaunayTriangulation(np.zeros(d), np.ones(d))
    for point in rng.random((60, d)):
        dt.insert(point)
    sids = dt.alive_simplices()
    for query in rng.random((40, d)):
        for start in (None, int(sids[0])):
            sid = dt.locate(query, start=start)
            corners = dt.points[dt.simplex_vertices(sid)]
            lam = np.linalg.solve(np.vstack([corners.T, np.ones(d + 1)]), np.append(query, 1))
            assert lam.min() >= -1e-9


def test_contains_agrees_with_barycentric_coordinates():
    rng = np.random.default_rng(3)
    dt = DelaunayTriangulation(np.zeros(3), np.ones(3))
    for point in rng.random((30, 3)):
        dt.insert(point)
    sids = dt.alive_simplices()
    for sid in sids[:20]:
        corners = dt.points[dt.simplex_vertices(sid)]
        for query in rng.random((20, 3)):
            lam = np.linalg.solve(np.vstack([corners.T, np.ones(4)]), np.append(query, 1))
            assert dt.contains(sid, query) == (lam.min() >= 0)
        assert dt.contains(sid, corners[0])
        assert not dt.contains(sid, corners[0] + 2.0 * (corners[0] - corners.mean(axis=0)))


def test_contains_is_exact_on_shared_facets():
    # dyadic vertices, so edge midpoints are exact floats lying on the shared facets
    rng = np.random.default_rng(4)
    grid = rng.integers(0, 17, size=(40, 3)) / 16.0
    dt = DelaunayTriangulation(np.zeros(3), np.ones(3))
    for point in np.unique(grid, axis=0):
        if not np.all(np.isin(point, (0.0, 1.0))):
            dt.insert(point)
    for sid in dt.alive_simplices()[:40]:
        corners = dt.points[dt.simplex_vertices(sid)]
        for i, other in enumerate(dt.neighbors(sid)):
            facet = np.delete(corners, i, axis=0)
            midpoint = 0.5 * (facet[0] + facet[1])
            assert dt.contains(sid, midpoint)
            if other >= 0:
                assert dt.contains(other, midpoint)
            outward = midpoint + 2**-40 * (midpoint - corners[i])
            assert not dt.contains(sid, outward)


def test_hint_gives_the_same_triangulation():
    rng = np.random.default_rng(11)
    points = rng.random((80, 3))
    plain = DelaunayTriangulation(np.zeros(3), np.ones(3))
    hinted = DelaunayTriangulation(np.zeros(3), np.ones(3))
    for point in points:
        plain.insert(point)
        hinted.insert(point, hint=int(hinted.alive_simplices()[0]))
    assert sorted_simplices(plain.simplices()) == sorted_simplices(hinted.simplices())


def test_rows_of_stay_within_the_live_storage():
    # rows are recycled: bounded by the alive simplices, while ids grow with every
    # simplex ever created; distinct alive simplices never share a row
    rng = np.random.default_rng(12)
    dt = DelaunayTriangulation(np.zeros(3), np.ones(3))
    largest_batch = 0
    for point in rng.random((300, 3)):
        largest_batch = max(largest_batch, len(dt.insert(point).created))
    sids = dt.alive_simplices()
    rows = dt.rows_of(sids)
    assert len(np.unique(rows)) == len(sids)
    assert rows.min() >= 0 and rows.max() < dt.n_rows
    assert dt.n_rows <= dt.n_simplices + largest_batch
    assert sids.max() > 2 * dt.n_rows  # far more ids issued than rows used
    assert np.array_equal(dt.vertices_of(sids), dt.simplices())
    with pytest.raises(ViewplanValueError, match="no alive simplex"):
        dt.rows_of([int(sids.max()) + 1])


def test_ids_stay_meaningful_across_many_insertions():
    # A removed simplex's circumsphere holds a vertex from then on, so its vertex set
    # never comes back: an early id is alive iff its vertex set is still a simplex.
    rng = np.random.default_rng(13)
    dt = DelaunayTriangulation(np.zeros(2), np.ones(2))
    early = {}
    for point in rng.random((60, 2)):
        for sid in dt.insert(point).created:
            early[sid] = frozenset(dt.simplex_vertices(sid).tolist())
    for point in 0.5 * rng.random((3000, 2)):  # the later points fill one quarter only
        dt.insert(point)
    current = {frozenset(s) for s in dt.simplices().tolist()}
    alive = [sid for sid, vertices in early.items() if vertices in current]
    assert 0 < len(alive) < len(early)
    assert all(dt.is_alive(sid) == (sid in alive) for sid in early)
    assert all(frozenset(dt.simplex_vertices(sid).tolist()) == early[sid] for sid in alive)
    assert set(alive) <= set(dt.alive_simplices().tolist())
    assert not dt.is_alive(-1) and not dt.is_alive(int(dt.alive_simplices().max()) + 1)


@pytest.mark.parametrize("d", [2, 3, 6])
def test_cavity_is_every_simplex_whose_circumsphere_holds_the_point(d):
    # brute force: the exact in-sphere test on every alive simplex; the search must find
    # the same set from the simplex containing the point and from a far-away start
    rng = np.random.default_rng(d)
    dt = DelaunayTriangulation(np.zeros(d), np.ones(d))
    for point in rng.random((40 if d < 6 else 6, d)):
        dt.insert(point)
    point = rng.random(d)
    sids = dt.alive_simplices()
    expected = {
        int(s) for s in sids if insphere_exact(dt.points[dt.simplex_vertices(s)], point) > 0
    }
    containing = dt.locate(point)
    far = max(sids, key=lambda s: np.linalg.norm(dt.circumsphere(s)[0] - point))
    for start in (containing, int(far)):
        rows = dt._grow_cavity(point, int(dt.rows_of([start])[0]))
        assert set(dt._id_of[rows].tolist()) == expected
        assert len(rows) == len(expected)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), d=st.integers(1, 6))
def test_insphere_exact_positive_shortcut_matches_the_full_test(seed, d):
    # on positively oriented simplices (orientation made positive by the exact det)
    rng = np.random.default_rng(seed)
    vertices = rng.integers(0, 8, size=(d + 1, d)) / 8.0  # small dyadics: often co-spherical
    orientation = exact_det(vertices[1:] - vertices[0])
    if orientation == 0:
        return
    if orientation < 0:
        vertices[[0, 1]] = vertices[[1, 0]]
    for point in rng.integers(0, 8, size=(6, d)) / 8.0:
        assert insphere_exact(vertices, point, positive=True) == insphere_exact(vertices, point)


@pytest.mark.parametrize("d", [1, 2, 3, 5])
def test_edges_are_every_vertex_pair_of_a_simplex_once_sorted(d):
    rng = np.random.default_rng(d)
    dt = DelaunayTriangulation(np.zeros(d), np.ones(d))
    for point in rng.random((40, d)):
        dt.insert(point)
    brute = sorted(
        {(min(a, b), max(a, b)) for s in dt.simplices().tolist() for a in s for b in s if a != b}
    )
    np.testing.assert_array_equal(dt.edges(), np.array(brute).reshape(-1, 2))


def _brute_edges(dt):
    pairs = {(min(a, b), max(a, b)) for s in dt.simplices().tolist() for a in s for b in s}
    return np.array(sorted((a, b) for a, b in pairs if a != b)).reshape(-1, 2)


@settings(max_examples=30, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), d=st.integers(1, 4), every=st.integers(1, 30))
def test_edges_follow_insertions_onto_box_faces_and_grids(seed, d, every):
    # edges() is kept up by insertion (a log of the edges each adds and removes): it
    # must equal the pairs of the alive simplices' vertices when read after any insertion,
    # also for points on box faces (skipped coplanar facets) and co-spherical grids
    rng = np.random.default_rng(seed)
    dt = DelaunayTriangulation(np.zeros(d), np.ones(d))
    for i in range(60):
        point = rng.random(d) if i % 3 else rng.integers(0, 5, d) / 4.0
        if i % 4 == 0:
            point[rng.integers(d)] = float(rng.integers(2))
        try:
            dt.insert(point)
        except ViewplanValueError:  # a duplicate grid point
            continue
        if i % every == 0:
            np.testing.assert_array_equal(dt.edges(), _brute_edges(dt))
    np.testing.assert_array_equal(dt.edges(), _brute_edges(dt))
    assert_valid(dt)  # and the star linked about its ridges is the right adjacency


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), d=st.integers(1, 40))
def test_kernel_squared_distance_sums_like_numpy(seed, d):
    # the jump compares these sums, so they must round as numpy's row sums do
    rng = np.random.default_rng(seed)
    points = rng.random((6, d)) * 10.0 ** rng.integers(-8, 9, (6, d))
    p = rng.random(d)
    for v in range(len(points)):
        assert delaunay_kernels._squared_distance(points, v, p) == ((points[v] - p) ** 2).sum()


@pytest.mark.parametrize("d", [1, 2, 3, 6])
def test_jump_starts_at_a_simplex_of_the_nearest_sampled_vertex(d):
    # reference: every ~sqrt(n)-th vertex from the newest and the last simplex's first
    # vertex, the first of the nearest (numpy's argmin), then its recorded simplex
    rng = np.random.default_rng(20 + d)
    dt = DelaunayTriangulation(np.zeros(d), np.ones(d))
    for point in rng.random((300 if d < 6 else 40, d)):
        dt.insert(point)
    n = dt.n_points
    sample = np.arange(n - 1, -1, -int(math.sqrt(n)))
    sample = np.append(sample, dt._vertices[dt._last, 0])
    for query in [*rng.random((50, d)), dt.points[sample[3]], dt.points[sample[-1]]]:
        nearest = sample[np.argmin(((dt.points[sample] - query) ** 2).sum(axis=1))]
        row = dt._jump(query)
        assert row == dt._vertex_simplex[nearest] or (
            dt._id_of[dt._vertex_simplex[nearest]] < 0 and row == dt._last
        )
        assert dt._id_of[row] >= 0


def test_vertex_beyond_the_walks_slack_is_refused_as_a_duplicate():
    # 0.0 lies within the walk's barycentric slack of the interval [7.5e-4, 7.9e7], so
    # the walk may end there; no simplex is in conflict with a vertex, and the search
    # must report the duplicate (it raised "triangulation corrupt")
    dt = DelaunayTriangulation([0.0], [1e8])
    for x in (78844271.39535505, 0.00075212, 91724926.79286486):
        last = dt.insert([x])
    with pytest.raises(ViewplanValueError, match="duplicates vertex 0"):
        dt.insert([0.0], hint=last.created[-1])
    assert_valid(dt)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), d=st.integers(1, 3), scale=st.sampled_from([1e-3, 1, 1e8]))
def test_every_vertex_is_refused_from_every_start(seed, d, scale):
    rng = np.random.default_rng(seed)
    dt = DelaunayTriangulation(np.zeros(d), np.full(d, scale))
    points = rng.random((12, d)) * rng.choice([1.0, 1e-6, 1e-11], (12, 1))
    for point in scale * points:
        if np.linalg.norm(dt.points - point, axis=1).min() > 1e-12 * scale * math.sqrt(d):
            dt.insert(point)
    sids = dt.alive_simplices()
    for v in range(dt.n_points):
        for hint in (None, int(sids[0]), int(sids[-1])):
            with pytest.raises(ViewplanValueError, match="duplicates"):
                dt.insert(dt.points[v].copy(), hint=hint)
    assert_valid(dt)
