"""The built-in robot registry: one list of names, one unknown-name message."""

from __future__ import annotations

import numpy as np
import pytest

from viewplan.errors import SceneError, ViewplanValueError
from viewplan.robots import RobotModel, build_robot
from viewplan.robots.models import ROBOT_MODELS
from viewplan.scene.io import scene_from_dict
from viewplan.scene.model import BUILTIN_ROBOTS, Robot


@pytest.mark.parametrize("name", ROBOT_MODELS.names())
def test_every_builtin_model_builds_with_its_declared_joint_count(name):
    entry = ROBOT_MODELS.get(name)
    base2world = np.eye(4)
    base2world[:3, 3] = (0.1, 0.2, 0.3)
    robot = entry.build(name="arm", base2world=base2world)
    assert robot.dof == entry.dof == Robot(name="arm", model=name).dof
    assert isinstance(robot, RobotModel)
    assert robot.name == "arm"
    np.testing.assert_array_equal(robot.base2world, base2world)
    assert robot.within_limits(robot.home)


def test_scene_names_are_the_registry_names():
    assert tuple(ROBOT_MODELS.names()) == BUILTIN_ROBOTS


def test_unknown_model_gives_the_registry_message_in_the_scene_and_the_builder():
    with pytest.raises(ViewplanValueError) as registry_error:
        ROBOT_MODELS.get("kuka")
    message = str(registry_error.value)
    assert message == f"unknown robot model 'kuka'; known: {', '.join(ROBOT_MODELS.names())}"
    scene = {
        "camera": {"robot": "arm", "horizontal_fov": 1.0},
        "robots": [{"name": "arm", "model": "kuka"}],
        "task": {"box": [0.1, 0.1, 0.1]},
    }
    with pytest.raises(SceneError) as scene_error:
        scene_from_dict(scene)
    assert message in str(scene_error.value)
    valid = Robot(name="arm", model="puma560")
    spec = valid.model_copy(update={"model": "kuka"})  # past the scene's own check
    with pytest.raises(SceneError) as build_error:
        build_robot(spec)
    assert message in str(build_error.value)
