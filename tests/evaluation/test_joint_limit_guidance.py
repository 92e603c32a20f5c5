"""A pose that fails only on joint limits is guided by how far beyond them it is."""

from __future__ import annotations

import numpy as np
import pytest

from viewplan.evaluation.evaluator import Evaluator
from viewplan.robots import build_robot
from viewplan.robots.base import limit_violation
from viewplan.scene.io import scene_from_dict

WAIST = (-0.5, 0.5)


def scene(limits=None):
    robot = {"name": "arm", "model": "puma560"}
    if limits is not None:
        robot["joint_limits"] = limits
    return scene_from_dict(
        {
            "camera": {"robot": "arm", "horizontal_fov": 0.8, "body": [0.01, 0.01, 0.01]},
            "robots": [robot],
            "task": {"box": [0.1, 0.1, 0.1], "frame": {"xyz": [0.5, 0.0, 0.0]}},
        }
    )


def test_limit_violation_by_hand():
    limits = np.array([[-1.0, 1.0], [0.0, 0.5]])
    assert limit_violation(np.array([1.2, 0.6]), limits) == pytest.approx(0.3)
    assert limit_violation(np.array([-1.0, 0.25]), limits) == 0.0
    # a revolute angle counts at its 2 pi equivalent nearest the limits
    assert limit_violation(np.array([1.1 + 2 * np.pi, 0.0]), limits) == pytest.approx(0.1)


@pytest.mark.parametrize("beyond", [0.1, 0.3])
def test_a_waist_beyond_its_limit_pays_per_radian(beyond):
    wide = scene()
    robot = build_robot(wide.camera_robot(), wide)
    limits = robot.joint_limits.copy()
    limits[0] = WAIST
    narrow = scene(limits.tolist())
    joints = robot.home.copy()
    joints[0] = WAIST[1] + beyond
    joints[1:3] = [-0.3, 0.4]  # a plain elbow-up pose, every other joint well inside
    cam2world = robot.flange2world(joints)  # camera on the flange (identity mount)
    evaluation = Evaluator(narrow).evaluate(cam2world, full=True)
    settings = narrow.evaluator
    # the other waist solution is pi away, so this branch is the least violating one
    assert evaluation.details["kinematics"]["reason"] == "joint limits"
    assert evaluation.details["kinematics"]["limit_excess"] == pytest.approx(beyond, abs=1e-6)
    expected = settings.infeasible * (1.0 + beyond)
    assert evaluation.breakdown["kinematics"] == pytest.approx(expected, rel=1e-6)
    assert not evaluation.feasible
    # the batch path agrees
    batch = Evaluator(narrow).evaluate_batch(cam2world[None])
    assert batch[0] >= expected
