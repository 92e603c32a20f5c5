"""Separating planes of triangles and a convex polytope (geometry.separation).

References: fcl's distance between one triangle and the polytope (positive exactly when
they are disjoint), and hand-worked cases on a unit cube.
"""

from __future__ import annotations

import fcl
import numpy as np
import trimesh

from viewplan.geometry.separation import polytope_axes, triangle_planes

CUBE = np.array([[x, y, z] for x in (0.0, 1.0) for y in (0.0, 1.0) for z in (0.0, 1.0)])


def fcl_gap(triangle: np.ndarray, vertices: np.ndarray) -> float:
    """fcl's distance between a triangle (3, 3) and the hull of ``vertices`` (m)."""
    hull = trimesh.convex.convex_hull(vertices)
    polytope = fcl.BVHModel()
    polytope.beginModel(len(hull.vertices), len(hull.faces))
    polytope.addSubModel(hull.vertices, hull.faces)
    polytope.endModel()
    single = fcl.BVHModel()
    single.beginModel(3, 1)
    single.addSubModel(triangle, np.array([[0, 1, 2]]))
    single.endModel()
    request, result = fcl.DistanceRequest(), fcl.DistanceResult()
    objects = fcl.CollisionObject(single), fcl.CollisionObject(polytope)
    return float(fcl.distance(*objects, request, result))


def test_the_cube_has_three_face_normals_and_three_edge_directions():
    normals, edges = polytope_axes(CUBE)  # qhull's face diagonals are no edges
    expected = sorted(map(tuple, np.eye(3)))
    assert sorted(map(tuple, np.abs(normals))) == expected
    assert sorted(map(tuple, np.abs(edges))) == expected


def test_planes_separate_every_triangle_disjoint_from_a_tilted_box():
    rng = np.random.default_rng(3)
    rotation = trimesh.transformations.random_rotation_matrix(rng.random(3))[:3, :3]
    box = (CUBE - 0.5) * [0.3, 0.2, 0.1] @ rotation.T
    triangles = rng.normal(size=(300, 1, 3)) * 0.25 + rng.normal(size=(300, 3, 3)) * 0.08
    normal, offset = triangle_planes(triangles, box, *polytope_axes(box))
    assert np.allclose(np.linalg.norm(normal, axis=1), 1.0)
    triangle_side = np.einsum("ti,tki->tk", normal, triangles).min(axis=1) - offset
    box_side = (box @ normal.T).max(axis=0) - offset
    disjoint = np.array([fcl_gap(t, box) > 1e-9 for t in triangles])
    assert 50 < disjoint.sum() < 300  # both kinds occur
    assert np.all(triangle_side[disjoint] >= -1e-12)
    assert np.all(box_side[disjoint] <= 1e-12)
    # and where they overlap, no plane can separate them
    assert np.all((triangle_side[~disjoint] < 1e-12) | (box_side[~disjoint] > -1e-12))


def test_a_triangle_above_the_cube_gets_the_plane_halfway_up():
    triangle = np.array([[[0.2, 0.2, 1.4], [0.8, 0.3, 1.4], [0.4, 0.9, 1.4]]])
    normal, offset = triangle_planes(triangle, CUBE, *polytope_axes(CUBE))
    assert np.allclose(normal, [[0.0, 0.0, 1.0]])
    assert np.allclose(offset, [1.2])


def test_a_triangle_lying_on_a_cube_face_gets_that_face_plane():
    triangle = np.array([[[1.0, 0.1, 0.1], [1.0, 0.9, 0.2], [1.0, 0.5, 0.8]]])
    normal, offset = triangle_planes(triangle, CUBE, *polytope_axes(CUBE))
    assert np.allclose(normal, [[1.0, 0.0, 0.0]])
    assert np.allclose(offset, [1.0])


def test_a_triangle_below_the_cube_gets_a_plane_facing_down():
    triangle = np.array([[[0.0, 0.0, -0.5], [1.0, 0.0, -0.5], [0.0, 1.0, -0.5]]])
    normal, offset = triangle_planes(triangle, CUBE, *polytope_axes(CUBE))
    assert np.allclose(normal, [[0.0, 0.0, -1.0]])
    assert np.allclose(offset, [0.25])  # -z = 0.25 halfway between z = 0 and z = -0.5


def test_no_triangles_give_empty_planes():
    normal, offset = triangle_planes(np.empty((0, 3, 3)), CUBE, *polytope_axes(CUBE))
    assert normal.shape == (0, 3) and offset.shape == (0,)
