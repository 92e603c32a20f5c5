"""The drawn robot links are the solids the evaluator's image tests project."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from scipy.spatial import ConvexHull, cKDTree

import viewplan
from viewplan.evaluation.workcell import link_hull
from viewplan.geometry.link_mesh import link_shape_mesh
from viewplan.geometry.transforms import transform_points
from viewplan.render.outputs import scene_robots
from viewplan.render.solids import CAMERA_ROBOT, robot_solids
from viewplan.robots.base import LinkShape


def hull_points(points: np.ndarray) -> np.ndarray:
    """(h, 3) extreme points of a point cloud (scipy, independent of trimesh's hull)."""
    return points[ConvexHull(points).vertices]


def same_point_sets(a: np.ndarray, b: np.ndarray, tolerance: float = 1e-9) -> bool:
    return (
        len(a) == len(b)
        and cKDTree(b).query(a)[0].max() < tolerance
        and cKDTree(a).query(b)[0].max() < tolerance
    )


def test_drawn_links_have_the_hulls_occlusion_projects():
    demo = viewplan.demo_scene()
    robot = scene_robots(demo)[demo.camera.robot]
    joints = robot.home + np.linspace(0.1, 0.6, robot.dof)
    link2world = robot.link_frames(joints)[0]
    solids = robot_solids(robot, joints, CAMERA_ROBOT)
    assert len(solids) == len(robot.shapes)
    for shape, solid in zip(robot.shapes, solids, strict=True):
        drawn = hull_points(np.asarray(solid.mesh.vertices))
        scored = transform_points(link2world[shape.link], np.asarray(link_hull(shape).vertices))
        assert same_point_sets(drawn, scored), (shape.kind, solid.name)


@pytest.mark.parametrize(
    ("kind", "size"),
    [
        ("box", (0.1, 0.2, 0.3)),
        ("sphere", (0.05,)),
        ("capsule", (0.04, 0.3)),
        ("cylinder", (0.04, 0.3)),
    ],
)
def test_link_meshes_stay_inside_the_true_shape(kind, size):
    # Every vertex lies on or inside the primitive (an inscribed tessellation), and the
    # extreme extent along the shape's z axis is the true one.
    shape2link = np.eye(4)
    shape2link[:3, 3] = (0.5, -0.2, 0.1)
    vertices = link_shape_mesh(LinkShape(1, kind, size, shape2link)).vertices - (0.5, -0.2, 0.1)
    x, y, z = vertices.T
    if kind == "box":
        assert np.allclose(np.abs(vertices), np.array(size) / 2)
    elif kind == "sphere":
        assert np.allclose(np.linalg.norm(vertices, axis=1), size[0])
    else:
        radius, length = size
        half = length / 2 + (radius if kind == "capsule" else 0.0)
        assert np.all(np.hypot(x, y) <= radius + 1e-12)
        assert np.isclose(z.max(), half) and np.isclose(z.min(), -half)
        if kind == "capsule":
            beyond = np.maximum(np.abs(z) - length / 2, 0.0)
            assert np.all(np.hypot(np.hypot(x, y), beyond) <= radius + 1e-12)


def test_evaluation_imports_no_matplotlib():
    code = "import sys, viewplan.evaluation.evaluator; sys.exit('matplotlib' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0
