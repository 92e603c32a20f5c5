"""build_robot: built-in and URDF robots from scene entries, overrides, errors."""

from __future__ import annotations

import numpy as np
import pytest
from tests.robots.helpers import ARM6_URDF

from viewplan.errors import SceneError
from viewplan.geometry.transforms import make_transform, rpy_to_matrix
from viewplan.robots import build_robot
from viewplan.robots.puma import PUMA560_HOME, PUMA560_LIMITS, puma560
from viewplan.scene.io import scene_from_dict
from viewplan.scene.model import Robot


def test_builtin_with_base_and_overrides():
    limits = [[-1.0, 1.0]] * 6
    spec = Robot(
        name="arm",
        model="puma560",
        base={"xyz": [1.0, 2.0, 0.0], "rpy": [0.0, 0.0, 0.5]},
        joint_limits=limits,
        home=[0.1] * 6,
    )
    robot = build_robot(spec)
    expected_base = make_transform(rpy_to_matrix((0.0, 0.0, 0.5)), (1.0, 2.0, 0.0))
    np.testing.assert_allclose(robot.base2world, expected_base, atol=1e-15)
    np.testing.assert_allclose(robot.joint_limits, limits)
    np.testing.assert_allclose(robot.home, 0.1)
    joints = np.full(6, 0.3)
    np.testing.assert_allclose(
        robot.flange2world(joints), expected_base @ puma560().flange2world(joints), atol=1e-12
    )


def test_defaults_kept_without_overrides():
    robot = build_robot(Robot(name="arm", model="puma560"))
    np.testing.assert_allclose(robot.joint_limits, PUMA560_LIMITS)
    np.testing.assert_allclose(robot.home, PUMA560_HOME)


def test_urdf_resolved_against_the_scene_file(tmp_path):
    scene_file = tmp_path / "cell" / "scene.yaml"
    (tmp_path / "cell" / "robots").mkdir(parents=True)
    (tmp_path / "cell" / "robots" / "arm6.urdf").write_text(ARM6_URDF.read_text())
    scene = scene_from_dict(
        {
            "camera": {"robot": "arm", "horizontal_fov": 1.0},
            "robots": [
                {"name": "arm", "urdf": "robots/arm6.urdf", "home": [0.0, -0.5, 1.0, 0, 0, 0]}
            ],
            "task": {"box": [0.1, 0.1, 0.1], "frame": {"xyz": [0.5, 0.0, 0.0]}},
        },
        source=scene_file,
    )
    robot = build_robot(scene.robots[0], scene)
    assert robot.dof == 6 and robot.name == "arm"
    np.testing.assert_allclose(robot.home, [0.0, -0.5, 1.0, 0, 0, 0])
    np.testing.assert_allclose(robot.ik_seeds[0], robot.home)


def test_urdf_relative_to_cwd_without_scene(monkeypatch):
    monkeypatch.chdir(ARM6_URDF.parent)
    robot = build_robot(Robot(name="arm", urdf="arm6.urdf"))
    assert robot.link_names[-1] == "tool0"


def test_wrong_override_sizes_are_scene_errors():
    spec = Robot(name="arm", urdf=str(ARM6_URDF), home=[0.0, 0.0])
    with pytest.raises(SceneError) as caught:
        build_robot(spec)
    assert caught.value.field == "robots.arm.home"
    spec = Robot(name="arm", urdf=str(ARM6_URDF), joint_limits=[[-1.0, 1.0]] * 3)
    with pytest.raises(SceneError, match="joint_limits"):
        build_robot(spec)
    spec = Robot(name="arm", urdf=str(ARM6_URDF), joints=[9.0, 0, 0, 0, 0, 0])
    with pytest.raises(SceneError) as caught:
        build_robot(spec)
    assert caught.value.field == "robots.arm.joints"


def test_missing_urdf_is_a_scene_error():
    with pytest.raises(SceneError, match="not found"):
        build_robot(Robot(name="arm", urdf="/nonexistent/arm.urdf"))
