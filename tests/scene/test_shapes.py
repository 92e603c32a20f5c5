from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import SCENES

from viewplan.errors import SceneError
from viewplan.scene import load_scene
from viewplan.scene.model import Obstacle
from viewplan.scene.shapes import (
    CYLINDER_SECTIONS,
    load_obstacle_mesh,
    obstacle_mesh,
    obstacle_world_mesh,
    read_mesh_file,
)


@pytest.fixture(scope="module")
def scene():
    return load_scene(SCENES / "full.yaml")


def by_name(scene, name: str) -> Obstacle:
    return next(o for o in scene.obstacles if o.name == name)


def test_box_mesh_spans_its_size(scene):
    mesh = obstacle_mesh(by_name(scene, "table"), scene)
    np.testing.assert_allclose(mesh.bounds, [[-0.8, -0.5, -0.02], [0.8, 0.5, 0.02]])
    assert mesh.volume == pytest.approx(1.6 * 1.0 * 0.04)


def test_cylinder_mesh_is_the_inscribed_prism(scene):
    mesh = obstacle_mesh(by_name(scene, "post"), scene)
    n, radius, length = CYLINDER_SECTIONS, 0.03, 0.5
    polygon_area = 0.5 * n * radius**2 * math.sin(2 * math.pi / n)
    assert mesh.volume == pytest.approx(polygon_area * length)
    np.testing.assert_allclose(mesh.bounds[:, 2], [-0.25, 0.25])
    assert mesh.is_watertight


def test_sphere_mesh_vertices_lie_on_the_sphere(scene):
    mesh = obstacle_mesh(by_name(scene, "lamp"), scene)
    np.testing.assert_allclose(np.linalg.norm(mesh.vertices, axis=1), 0.08)
    assert 0.95 < mesh.volume / (4 / 3 * math.pi * 0.08**3) < 1.0


def test_mesh_file_obstacles_are_scaled(scene):
    wedge = load_obstacle_mesh(scene, by_name(scene, "wedge"))
    assert wedge.volume == pytest.approx(0.5 * 0.2 * 0.1 * 0.1)
    tetra = obstacle_mesh(by_name(scene, "fixture"), scene)  # file in mm, scale 0.001
    assert tetra.volume == pytest.approx(0.1**3 / 6)
    np.testing.assert_allclose(tetra.bounds, [[0, 0, 0], [0.1, 0.1, 0.1]])


def test_world_mesh_applies_the_obstacle_pose(scene):
    mesh = obstacle_world_mesh(by_name(scene, "wedge"), scene)  # at (0.2, 0.1, 0), yaw 0.5
    corner = (0.2 + 0.2 * math.cos(0.5), 0.1 + 0.2 * math.sin(0.5), 0.0)
    assert np.min(np.linalg.norm(mesh.vertices - corner, axis=1)) < 1e-6  # STL: float32
    lamp = obstacle_world_mesh(by_name(scene, "lamp"), scene)
    np.testing.assert_allclose(lamp.vertices.mean(axis=0), (0.3, -0.3, 0.8), atol=1e-12)


def test_returned_meshes_are_fresh_copies(scene):
    obstacle = by_name(scene, "wedge")
    first = obstacle_mesh(obstacle, scene)
    first.apply_scale(10.0)
    assert obstacle_mesh(obstacle, scene).volume == pytest.approx(0.001)


def test_load_obstacle_mesh_needs_a_mesh_obstacle(scene):
    with pytest.raises(ValueError, match="not a mesh obstacle"):
        load_obstacle_mesh(scene, by_name(scene, "table"))


def test_read_mesh_file_errors_name_the_file(tmp_path):
    path = tmp_path / "missing.stl"
    with pytest.raises(SceneError) as info:
        read_mesh_file(path)
    assert info.value.file == str(path) and "not found" in info.value.message
