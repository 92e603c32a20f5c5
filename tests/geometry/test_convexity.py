"""Which meshes image as their hull (geometry.convexity).

A unit cube with one top corner raised by h and its top quad split along the low
diagonal is closed and folded: by hand, its hull (split along the high diagonal) is
h / (2 sqrt(1 + 2 h^2)) above the mesh at the quad's centre, its farthest point. The
published arms are checked against a second method: dense random samples of the
hull's surface and their distances to the mesh.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from tests.robots.published import PUBLISHED

from viewplan.geometry.convexity import HULL_TOLERANCE, images_as_hull
from viewplan.geometry.link_mesh import link_shape_mesh
from viewplan.robots.urdf import UrdfRobot


def folded_cube(h: float) -> trimesh.Trimesh:
    """Unit cube, corner (1, 1, 1) raised to 1 + h, top split along (1, 0)-(0, 1)."""
    vertices = np.array(
        [[x, y, z] for x in (0.0, 1.0) for y in (0.0, 1.0) for z in (0.0, 1.0)], dtype=float
    )
    vertices[7, 2] += h  # index 4x + 2y + z: (1, 1, 1)
    a, b, c, d = 1, 5, 7, 3  # top corners (0,0), (1,0), (1,1), (0,1)
    faces = [[a, b, d], [b, c, d]]  # the low diagonal b-d
    faces += [[0, 2, 4], [2, 6, 4]]  # bottom
    faces += [[0, 4, 1], [4, 5, 1], [4, 6, 5], [6, 7, 5]]  # y = 0, x = 1
    faces += [[6, 2, 7], [2, 3, 7], [2, 0, 3], [0, 1, 3]]  # y = 1, x = 0
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    mesh.fix_normals()
    return mesh


@pytest.mark.parametrize(("h", "expected"), [(0.0016, True), (0.0024, False)])
def test_a_folded_cube_images_as_its_hull_only_within_the_tolerance(h, expected):
    mesh = folded_cube(h)
    assert mesh.is_watertight and not mesh.is_convex
    gap = h / (2 * np.sqrt(1 + 2 * h**2))  # 0.8 mm and 1.2 mm
    assert (gap <= HULL_TOLERANCE) == expected
    assert images_as_hull(mesh) == expected


def test_convex_and_open_meshes():
    assert images_as_hull(trimesh.creation.box())
    open_box = trimesh.creation.box()
    open_box.update_faces(np.arange(len(open_box.faces)) > 1)  # a face removed
    assert not images_as_hull(open_box)


def test_a_box_with_a_deep_slot_keeps_its_triangles():
    solid = trimesh.creation.box(extents=(0.1, 0.1, 0.1))
    slot = trimesh.creation.box(extents=(0.02, 0.2, 0.06))
    slot.apply_translation((0.0, 0.0, 0.03))
    pytest.importorskip("manifold3d")
    assert not images_as_hull(trimesh.boolean.difference([solid, slot], engine="manifold"))


@pytest.mark.parametrize("arm", ["ur5", "panda"])
def test_published_links_by_sampled_hull_distance(arm):
    urdf, flange, srdf = PUBLISHED[arm]
    robot = UrdfRobot(urdf, flange_link=flange, srdf=srdf)
    rng = np.random.default_rng(5)
    for shape in robot.shapes:
        mesh = link_shape_mesh(shape)
        hull = mesh.convex_hull
        points, _ = trimesh.sample.sample_surface(hull, 3000, seed=rng)
        _, distance, _ = trimesh.proximity.closest_point(mesh, points)
        # the published Panda meshes are within 0.5 mm of their hulls, the UR5's not
        # within 5 mm: a clear verdict either way
        assert distance.max() < 0.5e-3 or distance.max() > 5e-3
        assert images_as_hull(mesh) == (distance.max() < HULL_TOLERANCE)
