"""Joint-limit guidance for numerical-IK URDF arms: the least violation, graded."""

from __future__ import annotations

import numpy as np
import pytest
from tests.robots.helpers import ARM6_URDF
from tests.robots.published import PUBLISHED

from viewplan.evaluation.evaluator import Evaluator
from viewplan.robots.urdf import UrdfRobot
from viewplan.scene.io import scene_from_dict

PAN = (-0.5, 0.5)
JOINTS = np.array([0.5, -0.3, 0.4, 0.2, 0.5, 0.1])  # q1 replaced by PAN[1] + beyond


@pytest.fixture
def offset_wrist(tmp_path):
    """arm6 with axis 6 moved 3 cm off axis 5: no closed form fits, IK is numerical."""
    text = ARM6_URDF.read_text()
    moved = text.replace('<origin xyz="0 0 0.09" rpy="0 0 0"/>', '<origin xyz="0.03 0 0.09"/>')
    assert moved != text
    path = tmp_path / "arm6_offset_wrist.urdf"
    path.write_text(moved)
    return path


def narrowed(path) -> UrdfRobot:
    robot = UrdfRobot(path)
    limits = robot.joint_limits.copy()
    limits[0] = PAN
    robot.set_limits_and_home(limits)
    return robot


@pytest.mark.parametrize("beyond", [0.1, 0.3])
def test_a_pan_beyond_its_limit_is_measured_by_hand(offset_wrist, beyond):
    # The pose of JOINTS with q1 = 0.5 + beyond: that branch violates the pan limit by
    # `beyond` (every other joint is well inside its +-2 pi or +-2.97 limits). The
    # other solutions' q1 is the mirrored shoulder, 1.84 rad for beyond = 0.3 (400
    # random seeds with the limits lifted found q1 in {0.8, 1.84} only), violating more.
    robot = narrowed(offset_wrist)
    assert robot.closed_form is None
    joints = JOINTS.copy()
    joints[0] = PAN[1] + beyond
    pose = robot.flange2world(joints)
    assert not robot.ik_batch(pose)[1].any()
    assert robot.reach_deficit(pose)[0] == 0.0
    assert robot.limit_excess(pose)[0] == pytest.approx(beyond, abs=1e-6)


def test_numerical_excess_agrees_with_the_ur5_closed_form():
    # Second method: the UR5's closed form gives the exact least violation over its 8
    # branches. Numerically the term is the least over the solutions found from the
    # seeds: never below the exact one (beyond the IK tolerance), equal on most poses.
    urdf, flange, srdf = PUBLISHED["ur5"]
    exact = UrdfRobot(urdf, flange_link=flange, srdf=srdf)
    numerical = UrdfRobot(urdf, flange_link=flange, srdf=srdf, closed_form=False)
    for robot in (exact, numerical):
        robot.set_limits_and_home(np.tile([-1.2, 1.2], (6, 1)))
    joints = np.random.default_rng(0).uniform(-1.8, 1.8, (120, 6))
    poses = exact.flange2world(joints)
    poses = poses[~exact.ik_batch(poses)[1].any(axis=1)]  # reachable only beyond limits
    assert len(poses) > 80
    want, got = exact.limit_excess(poses), numerical.limit_excess(poses)
    assert np.all(np.isfinite(want))
    assert np.all(got >= want - 1e-3)  # joint error of a 1e-6 pose tolerance, near-singular
    assert np.mean(np.abs(got - want) < 1e-3) > 0.7


@pytest.mark.parametrize("beyond", [0.1, 0.3])
def test_the_kinematics_test_pays_per_radian_for_a_urdf_arm(offset_wrist, beyond):
    limits = narrowed(offset_wrist).joint_limits.tolist()
    cell = scene_from_dict(
        {
            "camera": {"robot": "arm", "horizontal_fov": 0.8, "body": [0.01, 0.01, 0.01]},
            "robots": [{"name": "arm", "urdf": str(offset_wrist), "joint_limits": limits}],
            "task": {"box": [0.1, 0.1, 0.1], "frame": {"xyz": [0.5, 0.0, 0.0]}},
        }
    )
    evaluator = Evaluator(cell)
    joints = JOINTS.copy()
    joints[0] = PAN[1] + beyond
    cam2world = evaluator.workcell.camera_robot.flange2world(joints)  # identity mount
    evaluation = evaluator.evaluate(cam2world, full=True)
    kinematics = evaluation.details["kinematics"]
    assert kinematics["reason"] == "joint limits"
    assert kinematics["limit_excess"] == pytest.approx(beyond, abs=1e-6)
    expected = cell.evaluator.infeasible * (1.0 + beyond)
    assert evaluation.breakdown["kinematics"] == pytest.approx(expected, rel=1e-6)
    assert Evaluator(cell).evaluate_batch(cam2world[None])[0] >= expected
