"""Closed-form IK of UR-type and spherical-wrist URDF arms: detection, all branches,
agreement with DLS."""

from __future__ import annotations

import numpy as np
import pytest
from tests.robots.helpers import ARM6_URDF, angle_gap, random_joints
from tests.robots.published import PUBLISHED

from viewplan.geometry.transforms import make_transform, rpy_to_matrix
from viewplan.robots.analytic import UrGeometry, WristGeometry
from viewplan.robots.numerical_ik import DlsSettings, draw_seeds, numerical_ik_batch
from viewplan.robots.redundant import RedundantGeometry
from viewplan.robots.urdf import UrdfRobot

TIGHT = DlsSettings(position_tolerance=1e-10, rotation_tolerance=1e-10)
BASE2WORLD = make_transform(rpy_to_matrix([0.3, -0.2, 1.1]), [0.4, -0.1, 0.7])


@pytest.fixture(scope="module", params=["ur5", "arm6", "irb2400"])
def ur_arm(request):
    """A UR-type or spherical-wrist arm on a tilted, shifted base (nothing about it
    is hard-coded)."""
    if request.param in PUBLISHED:
        urdf, flange, srdf = PUBLISHED[request.param]
        return UrdfRobot(urdf, flange_link=flange, srdf=srdf, base2world=BASE2WORLD)
    return UrdfRobot(ARM6_URDF, base2world=BASE2WORLD)


DETECTED = [("ur5", UrGeometry), ("panda", RedundantGeometry), ("irb2400", WristGeometry)]


@pytest.mark.parametrize(("name", "expected"), DETECTED)
def test_closed_form_detected_from_the_axes(name, expected):
    urdf, flange, srdf = PUBLISHED[name]
    assert type(UrdfRobot(urdf, flange_link=flange, srdf=srdf).closed_form) is expected
    assert UrdfRobot(urdf, flange_link=flange, closed_form=False).closed_form is None


def test_every_branch_reaches_the_pose_and_the_drawn_joints_are_among_them(ur_arm):
    joints = random_joints(ur_arm, 1000, np.random.default_rng(40))
    flange2world = ur_arm.flange2world(joints)
    solutions, valid = ur_arm.ik_batch(flange2world)
    assert solutions.shape == (1000, 8, 6)
    reached = ur_arm.flange2world(solutions[valid])
    target = np.repeat(flange2world, valid.sum(axis=1), axis=0)
    np.testing.assert_allclose(reached, target, rtol=0, atol=1e-9)
    assert np.all(ur_arm.within_limits(solutions[valid]))
    # The configuration the pose came from is one of the branches (modulo 2 pi).
    gap = np.where(valid, angle_gap(solutions, joints[:, None]), np.inf).min(axis=1)
    assert gap.max() < 1e-7
    assert np.all(ur_arm.reach_deficit(flange2world) == 0.0)
    assert np.all(ur_arm.limit_excess(flange2world) == 0.0)


def test_every_numerical_solution_is_a_closed_form_branch(ur_arm):
    rng = np.random.default_rng(41)
    flange2world = ur_arm.flange2world(random_joints(ur_arm, 1000, rng))
    numerical, valid = numerical_ik_batch(
        ur_arm, flange2world, draw_seeds(ur_arm, 2, rng), TIGHT, rng
    )
    closed_form, closed_valid = ur_arm.ik_batch(flange2world)
    assert valid.any(axis=1).mean() > 0.9
    gap = angle_gap(numerical[:, :, None], closed_form[:, None])
    gap = np.where(closed_valid[:, None], gap, np.inf).min(axis=2)
    assert gap[valid].max() < 1e-6  # joint error = pose error (1e-10) x conditioning


def test_out_of_reach_pose_has_no_branch_and_a_positive_deficit(ur_arm):
    far = ur_arm.base2world @ make_transform(np.eye(3), [4.0, 0.0, 0.5])
    solutions, valid = ur_arm.ik_batch(far[None])
    assert not valid.any() and np.isnan(solutions).all()
    # The wrist point alone is about 2.5 m beyond reach of any of these arms (< 1.5 m).
    assert ur_arm.reach_deficit(far)[0] > 1.5
    assert ur_arm.limit_excess(far)[0] == np.inf


def test_tight_limits_leave_the_branches_within_them_and_measure_the_excess():
    urdf, flange, _ = PUBLISHED["ur5"]
    robot = UrdfRobot(urdf, flange_link=flange)
    joints = np.array([0.3, -1.2, 1.5, -0.8, 1.1, 0.4])
    pose = robot.flange2world(joints)
    all_branches = robot.ik(pose)
    limits = np.tile([-2 * np.pi, 2 * np.pi], (6, 1))
    limits[2] = [0.0, np.pi]  # elbow only one way: the other elbow branches drop out
    robot.set_limits_and_home(limits, np.zeros(6))
    kept = robot.ik(pose)
    assert 0 < len(kept) < len(all_branches)
    assert np.all((kept[:, 2] >= 0.0) & (kept[:, 2] <= np.pi))
    assert robot.limit_excess(pose)[0] == 0.0
    limits[2] = [1.6, 1.7]  # 0.1 rad above this pose's elbow angle 1.5 (its best branch)
    robot.set_limits_and_home(limits, np.r_[0, 0, 1.65, 0, 0, 0])
    assert len(robot.ik(pose)) == 0
    assert robot.limit_excess(pose)[0] == pytest.approx(0.1, abs=1e-9)
