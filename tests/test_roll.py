"""Image roll near the vertical, the aim point and the alignment preference (issue 8)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import viewplan
from viewplan.evaluation.evaluator import Evaluator
from viewplan.geometry.transforms import look_at, rpy_to_matrix
from viewplan.robots import build_robot
from viewplan.scene.io import scene_from_dict
from viewplan.spaces import make_space

YAW = 0.4
PART = (0.1, 0.07, 0.02)  # a 100 x 70 mm part, long along its frame's x


def cell(**task) -> dict:
    return {
        "camera": {"robot": "arm", "image_size": [640, 480], "horizontal_fov": 0.8},
        "robots": [{"name": "arm", "model": "puma560"}],
        "obstacles": [
            {
                "name": "table",
                "pose": {"xyz": [0, 0, -0.025]},
                "box": {"size": [2, 2, 0.05]},
                "clutter": False,
            }
        ],
        "task": {
            "type": "inspection",
            "frame": {"xyz": [0.45, 0.15, 0.01], "rpy": [0.0, 0.0, YAW]},
            "box": list(PART),
            **task,
        },
    }


def image_angle_of(cam2world: np.ndarray, direction_world) -> float:
    """Angle (deg, folded to [0, 90]) between image u and a world direction's image."""
    in_camera = cam2world[:3, :3].T @ np.asarray(direction_world, dtype=float)
    return math.degrees(math.atan2(abs(in_camera[1]), abs(in_camera[0])))


@pytest.fixture(scope="module")
def space():
    scene = scene_from_dict(cell())
    return make_space("upright", scene, build_robot(scene.camera_robot(), scene))


def test_top_down_views_put_the_long_side_along_u_within_2_degrees(space):
    long_side = rpy_to_matrix((0.0, 0.0, YAW))[:, 0]
    rng = np.random.default_rng(3)
    tilt = np.radians(rng.uniform(0.0, 8.0, 40))
    azimuth = rng.uniform(-np.pi, np.pi, 40)
    offsets = 0.5 * np.column_stack(
        [np.sin(tilt) * np.cos(azimuth), np.sin(tilt) * np.sin(azimuth), np.cos(tilt)]
    )
    for cam2world in space.to_cam2world(space.target + offsets):
        assert image_angle_of(cam2world, long_side) < 2.0
    straight_down = space.to_cam2world((space.target + [0, 0, 0.5])[None])[0]
    np.testing.assert_allclose(straight_down[:3, 0], long_side, atol=1e-12)  # task x = u


def test_roll_turns_smoothly_from_the_task_axis_to_world_up(space):
    # along a meridian from the vertical to 40 degrees, image x never jumps
    tilt = np.radians(np.linspace(0.0, 40.0, 400))
    offsets = 0.5 * np.column_stack([np.sin(tilt), np.zeros_like(tilt), np.cos(tilt)])
    x_axes = space.to_cam2world(space.target + offsets)[:, :3, 0]
    steps = np.degrees(np.arccos(np.clip(np.einsum("ni,ni->n", x_axes[1:], x_axes[:-1]), -1, 1)))
    assert steps.max() < 3.0
    assert abs(x_axes[-1, 2]) < 1e-12  # beyond 30 degrees: world up is image up


def test_every_seed_gives_the_same_top_down_roll():
    scene = scene_from_dict(cell())
    long_side = rpy_to_matrix((0.0, 0.0, YAW))[:, 0]
    angles = []
    for seed in range(3):
        cam2world = np.asarray(viewplan.plan(scene, max_evals=250, seed=seed).cam2world)
        assert np.degrees(np.arccos(-cam2world[2, 2])) < 10  # a top-down view
        angles.append(image_angle_of(cam2world, long_side))
    assert max(angles) < 2.0


def test_the_upright_space_aims_at_the_hull_centre_or_the_named_point():
    vertices = [
        [0, 0, 0],
        [0.2, 0, 0],
        [0, 0.1, 0],
        [0.2, 0.1, 0],
        [0, 0, 0.04],
        [0.2, 0, 0.04],
        [0, 0.1, 0.04],
        [0.2, 0.1, 0.04],
    ]
    for task, expected in (
        ({"box": None, "vertices": vertices}, [0.1, 0.05, 0.02]),
        ({"aim": [0.02, 0.0, 0.0]}, [0.02, 0.0, 0.0]),
    ):
        fields = cell()["task"] | task
        if fields.get("box") is None:
            fields.pop("box")
        scene = scene_from_dict(cell() | {"task": fields})
        space = make_space("upright", scene, build_robot(scene.camera_robot(), scene))
        task2world = scene.task.frame.matrix()
        np.testing.assert_allclose(space.target, task2world[:3, :3] @ expected + task2world[:3, 3])
        cam2world = space.to_cam2world((space.target + [0.1, -0.2, 0.4])[None])[0]
        evaluation = Evaluator(scene).evaluate(cam2world, full=True)
        assert evaluation.details["axis_offset"]["angle"] == pytest.approx(0.0, abs=1e-7)


@pytest.mark.parametrize("roll_deg", [0.0, 45.0, 90.0, 180.0])
def test_the_alignment_term_by_hand_for_a_camera_straight_above(roll_deg):
    scene = scene_from_dict(cell())
    evaluator = Evaluator(scene)
    centre = scene.task.frame.matrix()[:3, 3]
    long_side = rpy_to_matrix((0.0, 0.0, YAW))[:, 0]
    cam2world = look_at(centre + [0, 0, 0.5], centre, up=np.cross([0, 0, -1], long_side) * -1)
    assert image_angle_of(cam2world, long_side) == pytest.approx(0.0, abs=1e-9)
    rolled = cam2world.copy()
    rolled[:3, :3] = cam2world[:3, :3] @ rpy_to_matrix((0.0, 0.0, math.radians(roll_deg)))
    term = evaluator.evaluate(rolled, full=True).details["task_view"]["alignment_term"]
    elongation = 1.0 - PART[1] / PART[0]  # inspection's alignment weight is 1
    assert term == pytest.approx(elongation * math.sin(math.radians(roll_deg)) ** 2, abs=1e-9)
