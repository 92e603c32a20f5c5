"""A published arm's own links hide the task by their true triangles (issue 7).

The UR5 (tests/data/robots, non-convex collision meshes) stands beside a task and
views it from poses where its upper arm, shoulder or forearm partly hides it; the
occluded fraction must agree within 0.02 with ray casting against every link's mesh at
the joints the evaluator chose (trimesh ray queries, as in test_true_geometry). The
Panda's near-convex meshes are imaged by their hulls: the same agreement there (ray
casting against the true triangles) checks that rule (geometry.convexity).
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from tests.evaluation.test_true_geometry import TOLERANCE, ray_cast_occluded_fraction
from tests.robots.published import table_cell

from viewplan.evaluation.evaluator import Evaluator
from viewplan.evaluation.overlap import image_overlaps
from viewplan.geometry.link_mesh import link_shape_mesh
from viewplan.geometry.projection import task_outlines
from viewplan.geometry.transforms import invert, look_at
from viewplan.scene.io import scene_from_dict

TASK_XYZ = (0.3, 0.0, 0.03)
TASK_BOX = (0.08, 0.08, 0.06)


def beside_the_arm(arm: str) -> Evaluator:
    """Arm ``arm`` at the origin, the task 0.3 m in front of its base, nothing else
    (the camera as in ``table_cell``: clear of the Panda's fingers)."""
    cell = table_cell(arm)
    cell["obstacles"] = []
    cell["task"] = {"frame": {"xyz": list(TASK_XYZ)}, "box": list(TASK_BOX)}
    return Evaluator(scene_from_dict(cell))


def views(count: int) -> np.ndarray:
    """Look-at poses 0.25-0.8 m from the task, from above the horizon."""
    rng = np.random.default_rng(0)
    direction = rng.normal(size=(count, 3))
    direction[:, 2] = np.abs(direction[:, 2]) + 0.1
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    eyes = np.asarray(TASK_XYZ) + direction * rng.uniform(0.25, 0.8, (count, 1))
    return look_at(eyes, np.broadcast_to(TASK_XYZ, eyes.shape))


def arm_meshes(evaluator: Evaluator, joints: np.ndarray) -> list[trimesh.Trimesh]:
    """Every link mesh of the camera robot in the world at ``joints``."""
    robot = evaluator.workcell.camera_robot
    link2world = robot.link_frames(joints)[0]
    return [link_shape_mesh(s).apply_transform(link2world[s.link]) for s in robot.shapes]


def check_poses(evaluator: Evaluator, count: int, wanted: int) -> np.ndarray:
    """Compare at the first ``wanted`` reachable poses the arm hides partly (by the
    evaluator), then at as many it leaves clear; returns the ray-cast fractions."""
    workcell = evaluator.workcell
    box = trimesh.creation.box(extents=TASK_BOX)
    box.apply_translation(TASK_XYZ)
    hidden, clear, expected = 0, 0, []
    for pose in views(count):
        evaluation = evaluator.evaluate(pose, full=True)
        if evaluation.joints is None:
            continue
        measured = evaluation.details["occlusion"]["occluded_fraction"]
        if (measured > 0.0 and hidden >= wanted) or (measured == 0.0 and clear >= wanted):
            continue
        hidden, clear = hidden + (measured > 0.0), clear + (measured == 0.0)
        fraction = ray_cast_occluded_fraction(
            pose,
            workcell.camera_matrix,
            workcell.image_size,
            arm_meshes(evaluator, evaluation.joints),
            task=box,
        )
        assert measured == pytest.approx(fraction, abs=TOLERANCE)
        expected.append(fraction)
    return np.array(expected)


def test_the_ur5s_own_links_hide_the_task_as_ray_casting_finds():
    evaluator = beside_the_arm("ur5")
    assert len(evaluator.workcell.own_facets.triangles) > 1000  # the true triangles
    fractions = check_poses(evaluator, 200, wanted=16)
    assert np.count_nonzero((fractions > 0.05) & (fractions < 0.95)) >= 8


def test_the_pandas_links_imaged_as_hulls_hide_the_task_as_ray_casting_finds():
    evaluator = beside_the_arm("panda")
    assert len(evaluator.workcell.own_facets.triangles) == 0  # near-convex: hulls
    fractions = check_poses(evaluator, 200, wanted=12)
    assert np.count_nonzero((fractions > 0.05) & (fractions < 0.95)) >= 3


@pytest.mark.parametrize("arm", ["ur5", "panda"])
def test_a_batch_of_views_images_the_arm_as_each_view_alone(arm):
    # evaluate_many builds every view's image parts in one compiled call, the UR5's
    # links as true triangles, the Panda's as hulls with planes placed per view; each
    # view must see exactly what it sees alone (checked against ray casting above).
    # Every other view has the arm unplaced (unreachable: static objects only).
    evaluator = beside_the_arm(arm)
    workcell, robot = evaluator.workcell, evaluator.workcell.camera_robot
    evaluations = [evaluator.evaluate(pose, full=True) for pose in views(80)]
    reached = [e for e in evaluations if e.joints is not None]
    cam2world = np.array([e.cam2world for e in reached])
    link2world = robot.link_frames(np.array([e.joints for e in reached]))
    placed = np.arange(len(reached)) % 2 == 0
    _, tasks = task_outlines(
        (workcell.task_vertices[None] - cam2world[:, None, :3, 3]) @ cam2world[:, :3, :3],
        workcell.camera_matrix,
        workcell.z_near,
        workcell.image_size,
    )
    inputs = (cam2world, invert(cam2world), tasks, link2world, placed)
    together = image_overlaps(workcell, *inputs)
    hidden = 0
    for i, batched in enumerate(together):
        one = [value[i : i + 1] for value in inputs[:2]] + [tasks.select([i])]
        (alone,) = image_overlaps(workcell, *one, link2world[i : i + 1], placed[i : i + 1])
        assert batched.names == alone.names
        np.testing.assert_array_equal(batched.in_front, alone.in_front)
        np.testing.assert_array_equal(batched.overlap_areas, alone.overlap_areas)
        assert batched.occluded_area == alone.occluded_area
        assert batched.clutter[:2] == alone.clutter[:2]
        np.testing.assert_array_equal(batched.clutter[2], alone.clutter[2])
        hidden += placed[i] and any(name.startswith(arm) for name in batched.names)
    assert hidden >= 5
