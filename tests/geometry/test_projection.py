from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from viewplan.errors import ViewplanValueError
from viewplan.geometry.projection import (
    clip_to_image,
    clip_to_near_plane,
    hull_silhouettes,
    image_polygon,
    project_points,
    silhouette,
)
from viewplan.geometry.transforms import invert, look_at

K = np.array([[500.0, 0.0, 320.0], [0.0, 500.0, 240.0], [0.0, 0.0, 1.0]])


def test_camera_at_origin_projects_by_hand():
    points = np.array([[0.1, -0.2, 2.0], [0.0, 0.0, 1.0], [-0.3, 0.3, 3.0]])
    pixels, depths = project_points(points, K, np.eye(4))
    # u = fx x / z + cx, v = fy y / z + cy
    expected = [
        [500 * 0.05 + 320, 500 * -0.1 + 240],
        [320, 240],
        [500 * -0.1 + 320, 500 * 0.1 + 240],
    ]
    np.testing.assert_allclose(pixels, expected)
    np.testing.assert_allclose(depths, [2.0, 1.0, 3.0])


def test_look_at_camera_projects_by_hand():
    # Camera 2 m along world +x from the origin, looking back at it, world z up:
    # image right = world +y, image down = world -z.
    cam2world = look_at([2.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    points = np.array([[0.0, 0.0, 0.0], [0.0, 0.2, 0.0], [0.0, 0.0, 0.4], [1.0, 0.0, 0.0]])
    pixels, depths = project_points(points, K, invert(cam2world))
    np.testing.assert_allclose(depths, [2.0, 2.0, 2.0, 1.0])
    np.testing.assert_allclose(
        pixels, [[320, 240], [320 + 500 * 0.1, 240], [320, 240 - 500 * 0.2], [320, 240]], atol=1e-9
    )


def test_look_at_refuses_an_eye_on_its_target_single_and_in_any_batch_row():
    with pytest.raises(ViewplanValueError, match="camera position equals the look-at point"):
        look_at([0.3, -0.1, 0.5], [0.3, -0.1, 0.5])
    eyes = np.array([[2.0, 0.0, 0.0], [0.3, -0.1, 0.5], [0.0, 1.0, 1.0]])
    targets = np.array([[0.0, 0.0, 0.0], [0.3, -0.1, 0.5], [0.0, 0.0, 0.0]])
    with pytest.raises(ViewplanValueError, match=r"rows \[1\]"):
        look_at(eyes, targets)
    # one nanometre apart is still a direction: a proper, finite rotation
    cam2world = look_at([0.0, 0.0, 0.0], [0.0, 1e-9, 0.0])
    np.testing.assert_allclose(cam2world[:3, 2], [0.0, 1.0, 0.0])
    np.testing.assert_allclose(cam2world[:3, :3] @ cam2world[:3, :3].T, np.eye(3), atol=1e-12)


def test_silhouette_of_square_in_front():
    square = np.array([[-0.1, -0.1, 1.0], [0.1, -0.1, 1.0], [0.1, 0.1, 1.0], [-0.1, 0.1, 1.0]])
    outline = silhouette(square, K)
    assert outline.area == pytest.approx(100.0 * 100.0)
    assert outline.bounds == pytest.approx((270.0, 190.0, 370.0, 290.0))


def test_wholly_behind_is_empty():
    cube = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-3.0, -2.0)])
    assert silhouette(cube, K).is_empty
    assert len(clip_to_near_plane(cube, 0.01)) == 0


def test_partly_behind_gives_the_clipped_part():
    # A square in the plane x = 0.5 spanning z in [-1, 1]: only z >= 0.25 is kept,
    # which projects to u from 320 + 500*0.5/1 = 570 to 320 + 500*0.5/0.25 = 1320.
    square = np.array([[0.5, -0.1, -1.0], [0.5, 0.1, -1.0], [0.5, 0.1, 1.0], [0.5, -0.1, 1.0]])
    clipped = clip_to_near_plane(square, 0.25)
    assert clipped[:, 2].min() == pytest.approx(0.25)
    outline = silhouette(square, K, z_near=0.25)
    assert outline.bounds == pytest.approx((570.0, 240 - 200.0, 1320.0, 240 + 200.0))
    # A trapezoid: edges at u = 570 (half height 50) and u = 1320 (half height 200).
    assert outline.area == pytest.approx(0.5 * (100.0 + 400.0) * 750.0)


def test_clip_keeps_the_hull_of_a_crossing_cube():
    rng = np.random.default_rng(0)
    cube = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1.0, 1.0)])
    clipped = clip_to_near_plane(cube, 0.0)
    # The kept part is the half cube z in [0, 1]: its hull has volume 4.
    from scipy.spatial import ConvexHull

    assert ConvexHull(clipped).volume == pytest.approx(4.0)
    # Every point of the half cube is inside: random samples lie in the clipped hull.
    samples = rng.uniform([-1, -1, 0], [1, 1, 1], (200, 3))
    hull = ConvexHull(clipped)
    assert np.all(samples @ hull.equations[:, :3].T + hull.equations[:, 3] <= 1e-9)


def test_clip_to_image_half_outside():
    image = image_polygon((640, 480))
    assert image.area == 640 * 480
    straddling = shapely.box(600.0, 100.0, 680.0, 200.0)
    assert clip_to_image(straddling, (640, 480)).area == pytest.approx(0.5 * straddling.area)


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    points=arrays(np.float64, (10, 3), elements=st.floats(-1.0, 1.0)),
    z_near=st.floats(-0.5, 0.5),
)
def test_clip_volume_matches_halfspace_intersection(points, z_near):
    # Second method: scipy's half-space intersection of the hull with z >= z_near,
    # started from the Chebyshev centre of that intersection (a linear programme), so
    # the reference never depends on the clip under test.
    from scipy.optimize import linprog
    from scipy.spatial import ConvexHull, HalfspaceIntersection, QhullError

    clipped = clip_to_near_plane(points, z_near)
    if np.all(points[:, 2] < z_near):
        assert len(clipped) == 0  # wholly behind the plane: nothing kept
        return
    try:
        hull = ConvexHull(points)
    except QhullError:
        hull = None
    assume(hull is not None)  # degenerate sample: no solid to clip
    halfspaces = np.vstack([hull.equations, [0.0, 0.0, -1.0, z_near]])
    # Largest ball inside {x : A x + b <= 0}: maximise r with A x + r |A_i| <= -b.
    row_norms = np.linalg.norm(halfspaces[:, :3], axis=1, keepdims=True)
    ball = linprog(
        c=[0.0, 0.0, 0.0, -1.0],
        A_ub=np.hstack([halfspaces[:, :3], row_norms]),
        b_ub=-halfspaces[:, 3],
        bounds=[(None, None)] * 3 + [(0.0, None)],
    )
    assume(ball.status == 0 and ball.x[3] > 1e-6)  # a sliver: qhull's reference is unreliable
    try:
        expected = ConvexHull(HalfspaceIntersection(halfspaces, ball.x[:3]).intersections).volume
    except QhullError:
        expected = None
    assume(expected is not None)
    # The clip itself is always checked: a solid in front must come out as one.
    assert len(clipped) >= 4
    assert np.all(clipped[:, 2] >= z_near - 1e-12)
    assert ConvexHull(clipped).volume == pytest.approx(expected, rel=1e-6, abs=1e-9)


def test_stacked_hull_silhouettes_equal_one_at_a_time_and_skip_far_or_hidden_ones():
    import trimesh

    from viewplan.evaluation.workcell import ImageObjects

    boxes = [trimesh.creation.box(extents=(0.2, 0.2, 0.2)) for _ in range(4)]
    centres = [(0.0, 0.0, 1.0), (0.1, 0.05, 0.05), (5.0, 0.0, 1.0), (0.0, 0.0, -1.0)]
    frames = [np.eye(4) for _ in centres]
    for frame, centre in zip(frames, centres, strict=True):
        frame[:3, 3] = centre
    hulls = ImageObjects.stack("abcd", boxes, frames)
    # a: in front; b: crosses the near plane; c: far outside the bounds; d: behind
    index, outlines = hull_silhouettes(hulls.vertices, hulls, K, 0.01, np.array([0, 0, 640, 480]))
    assert index.tolist() == [0, 1]
    for slot, which in enumerate(index):
        points = hulls.vertices[hulls.owner == which]
        outline = shapely.Polygon(outlines[slot])
        assert outline.symmetric_difference(silhouette(points, K, 0.01)).area < 1e-6
