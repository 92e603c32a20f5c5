from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from conftest import SCENES

from viewplan.scene import load_scene, task_hull_vertices, task_vertices, view_preference
from viewplan.scene.model import Pose, Task, ViewOverride
from viewplan.scene.presets import PRESETS


def angle_from_z(direction) -> float:
    direction = np.asarray(direction, dtype=float)
    return math.degrees(math.acos(direction[2] / np.linalg.norm(direction)))


def test_every_task_type_has_a_preset():
    assert set(PRESETS) == {"inspection", "location", "servoing", "monitoring"}


def test_preset_geometry_matches_the_task_kinds():
    inspection, location = PRESETS["inspection"], PRESETS["location"]
    servoing, monitoring = PRESETS["servoing"], PRESETS["monitoring"]
    # inspection and location look along the task z, servoing 45 degrees off it
    assert angle_from_z(inspection.direction) == pytest.approx(0.0)
    assert angle_from_z(servoing.direction) == pytest.approx(45.0)
    # cones widen from close inspection to wide monitoring, distances grow
    assert inspection.cone < location.cone < monitoring.cone
    assert inspection.distance[1] <= location.distance[1] < monitoring.distance[1]
    assert monitoring.distance[0] >= 1.0
    # farther views fill less of the image
    assert monitoring.fill[0] < location.fill[0] < inspection.fill[0]


def test_no_overrides_gives_the_preset():
    task = Task(type="location", box=(0.1, 0.1, 0.1))
    assert view_preference(task) == PRESETS["location"]


def test_overrides_replace_only_their_fields_and_direction_is_unit():
    task = Task(
        type="servoing",
        box=(0.1, 0.1, 0.1),
        view=ViewOverride(direction=(0.0, 3.0, 4.0), fill=(0.3, 0.4)),
    )
    merged = view_preference(task)
    np.testing.assert_allclose(merged.direction, (0.0, 0.6, 0.8))
    assert merged.fill == (0.3, 0.4)
    assert merged.cone == PRESETS["servoing"].cone
    assert merged.distance == PRESETS["servoing"].distance


def test_fixture_overrides_from_the_file():
    merged = view_preference(load_scene(SCENES / "full.yaml").task)
    np.testing.assert_allclose(merged.direction, (0.0, math.sqrt(0.5), math.sqrt(0.5)))
    assert merged.distance == (0.5, 0.9)


def test_box_vertices_of_a_rotated_translated_box_by_hand():
    # box 2 x 4 x 6 m at (1, 2, 3), yawed 90 degrees: task x -> world y, task y -> -world x
    task = Task(box=(2.0, 4.0, 6.0), frame=Pose(xyz=(1, 2, 3), rpy=(0, 0, math.pi / 2)))
    expected = [
        (1 - 2 * sy, 2 + 1 * sx, 3 + 3 * sz) for sx, sy, sz in itertools.product((-1, 1), repeat=3)
    ]
    np.testing.assert_allclose(task_vertices(task), expected, atol=1e-12)
    np.testing.assert_allclose(task_hull_vertices(task), expected, atol=1e-12)


def test_box_vertices_under_a_pitch_given_as_a_matrix():
    # pitch +90 degrees about y: task x -> world -z, task z -> world x
    task2world = [[0, 0, 1, 0.5], [0, 1, 0, 0], [-1, 0, 0, 0], [0, 0, 0, 1]]
    task = Task(box=(0.2, 0.4, 0.6), frame=Pose(matrix=task2world))
    corners = task_vertices(task)
    np.testing.assert_allclose(corners.min(axis=0), (0.5 - 0.3, -0.2, -0.1), atol=1e-12)
    np.testing.assert_allclose(corners.max(axis=0), (0.5 + 0.3, 0.2, 0.1), atol=1e-12)


def test_vertex_task_hull_drops_interior_points():
    tetra = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)]
    inside = (0.1, 0.1, 0.1)
    task = Task(vertices=(*tetra[:2], inside, *tetra[2:]), frame=Pose(xyz=(0, 0, 1)))
    assert task_vertices(task).shape == (5, 3)
    np.testing.assert_allclose(task_hull_vertices(task), np.add(tetra, (0, 0, 1)))
