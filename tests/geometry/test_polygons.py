"""The compiled convex-polygon kernels against shapely (GEOS) on generated polygons."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from shapely import affinity  # a submodule shapely 2.0 does not import itself
from shapely.geometry.polygon import orient  # shapely 2.0 has no orient_polygons (2.1)

from mitre_reference import mitred_half_planes
from viewplan.geometry.polygons import (
    MITRE_LIMIT,
    ConvexPolygons,
    PolygonUnion,
    convex_hull,
    mitre_offset,
    polygon_area,
)

# Coordinates on a 1/8 grid: exact in binary, so GEOS (the reference) decides every
# collinearity exactly; with near-degenerate floats (1e-17 off a shared edge) GEOS's
# overlay itself goes wrong (union of a triangle and its mirror image = one triangle).
coordinate = st.integers(-400, 400).map(lambda k: k / 8)
point_sets = st.lists(st.tuples(coordinate, coordinate), min_size=3, max_size=14)


def reference_polygon(points) -> shapely.Geometry:
    """shapely's convex hull of ``points``, counter-clockwise (a Polygon, or a lower-
    dimensional geometry for degenerate sets)."""
    hull = shapely.convex_hull(shapely.multipoints(np.asarray(points, dtype=float)))
    return orient(hull, 1.0) if isinstance(hull, shapely.Polygon) else hull


def outline(geometry: shapely.Geometry) -> np.ndarray:
    """(m, 2) counter-clockwise outline of a shapely polygon (empty if degenerate)."""
    if not isinstance(geometry, shapely.Polygon) or geometry.is_empty:
        return np.empty((0, 2))
    return np.asarray(geometry.exterior.coords)[:-1]


def close(value: float, expected: float, scale: float) -> bool:
    """Equal to 1e-9 relative, or 1e-9 of ``scale`` (the inputs' squared size) absolute."""
    return value == pytest.approx(expected, rel=1e-9, abs=1e-9 * max(scale, 1.0))


@settings(max_examples=300, deadline=None)
@given(point_sets)
def test_convex_hull_is_shapelys(points):
    ours = convex_hull(np.asarray(points, dtype=float))
    reference = reference_polygon(points)
    assert close(polygon_area(ours), reference.area, 1e4)
    if len(ours) >= 3:
        assert shapely.Polygon(ours).symmetric_difference(reference).area <= 1e-9 * 1e4


@settings(max_examples=300, deadline=None)
@given(point_sets, point_sets)
def test_intersection_area_is_shapelys(subject, clip):
    a, b = reference_polygon(subject), reference_polygon(clip)
    pieces = ConvexPolygons.of([outline(a)])
    if len(outline(b)) < 3:
        return
    ours = pieces.clipped(outline(b)).areas()[0]
    assert close(ours, shapely.intersection(a, b).area, 1e4)


def union_case(draw, sets):
    """Polygons from ``sets`` plus drawn copies, nested (halved) copies, grid shifts
    (touching or overlapping) and halves cut at a grid line (sharing a collinear edge),
    so that identical, nested, touching and collinear edges occur."""
    shapes = [reference_polygon(points) for points in sets]
    extra = []
    for shape in shapes:
        if not isinstance(shape, shapely.Polygon):
            continue
        kind = draw(st.sampled_from(["none", "copy", "nested", "shift", "halves"]))
        if kind == "copy":
            extra.append(shape)
        elif kind == "nested":
            extra.append(affinity.scale(shape, 0.5, 0.5, origin=shape.exterior.coords[0]))
        elif kind == "shift":
            low_x, _, high_x, _ = shape.bounds
            extra.append(affinity.translate(shape, high_x - low_x, 0.0))
        elif kind == "halves":
            low_x, low_y, high_x, high_y = shape.bounds
            cut = draw(coordinate)
            for box in (shapely.box(-1e3, -1e3, cut, 1e3), shapely.box(cut, -1e3, 1e3, 1e3)):
                half = shapely.intersection(shape, box)
                if isinstance(half, shapely.Polygon) and not half.is_empty:
                    extra.append(orient(half, 1.0))
    return shapes + extra


@settings(max_examples=200, deadline=None)
@given(st.data(), st.lists(point_sets, min_size=1, max_size=8))
def test_union_area_is_shapelys(data, sets):
    shapes = union_case(data.draw, sets)[:12]
    pieces = ConvexPolygons.of([outline(shape) for shape in shapes])
    chosen = np.array(
        data.draw(st.lists(st.booleans(), min_size=len(shapes), max_size=len(shapes)))
    )
    expected = shapely.union_all(np.array(shapes, dtype=object)[chosen]).area if chosen.any() else 0
    assert close(pieces.union_area(chosen), expected, 1e4)


def test_union_of_shared_edges_and_identical_and_touching_squares():
    def square(x, y, size=1.0):
        return np.array([[x, y], [x + size, y], [x + size, y + size], [x, y + size]])

    grid = [square(x, y) for x in range(3) for y in range(3)]  # a 3 x 3 tiling: area 9
    pieces = ConvexPolygons.of([*grid, square(0, 0), square(0.5, 0.5, 0.25), square(3, 0)])
    assert pieces.union_area(np.ones(len(pieces), bool)) == pytest.approx(10.0, rel=1e-12)
    triangles = ConvexPolygons.of(
        [np.array([[0, 0], [1, 0], [1, 1.0]]), np.array([[0, 0], [1, 1], [0, 1.0]])]
    )
    assert triangles.union_area(np.ones(2, bool)) == pytest.approx(1.0, rel=1e-12)


def test_degenerate_polygons_have_no_area():
    segment = np.array([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0]])
    assert polygon_area(convex_hull(segment)) == 0.0
    pieces = ConvexPolygons.of([convex_hull(segment), np.empty((0, 2)), np.array([[5.0, 5.0]])])
    assert pieces.union_area(np.ones(3, bool)) == 0.0
    assert pieces.areas().tolist() == [0.0, 0.0, 0.0]


def turning_angles(polygon: np.ndarray) -> np.ndarray:
    """(m,) exterior angle (radians) at each vertex of a counter-clockwise polygon."""
    edges = np.roll(polygon, -1, axis=0) - polygon
    heading = np.arctan2(edges[:, 1], edges[:, 0])
    return np.mod(heading - np.roll(heading, 1), 2 * np.pi)


@settings(max_examples=300, deadline=None)
@given(point_sets, st.floats(0.01, 20.0))
def test_mitre_offset_is_shapelys_mitred_buffer(points, distance):
    shape = reference_polygon(points)
    if not isinstance(shape, shapely.Polygon) or shape.area < 1e-6:
        return
    corners = outline(shape)
    # GEOS joins a corner turning by less than ~1e-3 rad (offset ends closer than
    # 1e-3 distances) by the first offset segment's end instead of the mitre point, so
    # there it is not the exact mitred offset; compare where both are exact.
    if turning_angles(corners).min() < 1e-2:
        return
    ours = mitre_offset(corners, distance, MITRE_LIMIT)
    reference = shapely.buffer(shape, distance, join_style="mitre", mitre_limit=MITRE_LIMIT)
    assert close(polygon_area(ours), reference.area, (100 + 2 * MITRE_LIMIT * distance) ** 2)
    # (no overlay here: GEOS's overlay of two near-identical polygons can fail)
    assert shapely.hausdorff_distance(shapely.Polygon(ours), reference) <= 1e-9 * (100 + distance)


@settings(max_examples=300, deadline=None)
@given(point_sets, st.floats(0.01, 20.0))
def test_mitre_offset_is_the_intersection_of_the_offset_and_corner_half_planes(points, distance):
    shape = reference_polygon(points)
    if not isinstance(shape, shapely.Polygon) or shape.area < 1e-6:
        return
    corners = outline(shape)
    expected = mitred_half_planes(corners, distance, 1e4).area
    ours = polygon_area(mitre_offset(corners, distance, MITRE_LIMIT))
    assert ours == pytest.approx(expected, rel=1e-8)


def test_sharp_corner_is_cut_at_the_mitre_limit():
    # A 10 x 0.5 sliver: its two sharp corners reach past 5 offset distances.
    sliver = np.array([[0.0, 0.0], [10.0, 0.0], [10.0, 0.5]])
    ours = mitre_offset(sliver, 1.0, MITRE_LIMIT)
    reference = shapely.buffer(shapely.Polygon(sliver), 1.0, join_style="mitre")
    assert polygon_area(ours) == pytest.approx(reference.area, rel=1e-12)


def test_polygon_union_builds_its_geometry_lazily_and_maps_to_geojson():
    pieces = ConvexPolygons.of(
        [np.array([[0, 0], [2, 0], [2, 2], [0, 2.0]]), np.array([[1, 1], [3, 1], [3, 3], [1, 3.0]])]
    )
    union = PolygonUnion(pieces, 7.0)
    assert "geometry" not in union.__dict__
    assert union.area == 7.0
    assert union.geometry.area == pytest.approx(7.0)
    assert shapely.geometry.mapping(union)["type"] == "Polygon"
    assert union.bounds == (0.0, 0.0, 3.0, 3.0)
    only_first = PolygonUnion(pieces, 4.0, np.array([True, False]))
    assert only_first.geometry.area == pytest.approx(4.0)
