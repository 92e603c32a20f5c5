"""Closed-form IK of 7R arms with joint 7 sampled (robots/redundant.py): detection
from the axes, every branch reaches its pose, the numerical IK's solutions are
branches, ik_batch's sampling of the redundant joint."""

from __future__ import annotations

import numpy as np
import pytest
from tests.robots.helpers import angle_gap, random_joints
from tests.robots.published import PUBLISHED

from viewplan.geometry.transforms import make_transform, rpy_to_matrix
from viewplan.robots.analytic import settle_branches
from viewplan.robots.base import wrap_into_limits
from viewplan.robots.numerical_ik import DlsSettings, draw_seeds, numerical_ik_batch
from viewplan.robots.redundant import RedundantGeometry, free_samples, redundant_ik
from viewplan.robots.urdf import UrdfRobot

TIGHT = DlsSettings(position_tolerance=1e-10, rotation_tolerance=1e-10)
BASE2WORLD = make_transform(rpy_to_matrix([0.3, -0.2, 1.1]), [0.4, -0.1, 0.7])
#: An S-R-S arm (KUKA iiwa shape: axes 5, 6 and 7 meet), joint origin (m) and axis.
SRS_JOINTS = [
    ((0, 0, 0.34), (0, 0, 1)),
    ((0, 0, 0.0), (0, 1, 0)),
    ((0, 0, 0.2), (0, 0, 1)),
    ((0, 0, 0.2), (0, -1, 0)),
    ((0, 0, 0.2), (0, 0, 1)),
    ((0, 0, 0.2), (0, 1, 0)),
    ((0, 0, 0.0), (0, 0, 1)),
]


def seven_joint_urdf(path, joints, flange_offset=0.126):
    """Write a 7R URDF with these (origin, axis) joints and a flange link; its path."""
    parts = ['<robot name="arm7"><link name="link0"/>']
    for i, (origin, axis) in enumerate(joints, start=1):
        parts.append(
            f'<link name="link{i}"/><joint name="j{i}" type="revolute">'
            f'<parent link="link{i - 1}"/><child link="link{i}"/>'
            f'<origin xyz="{" ".join(map(str, origin))}"/><axis xyz="{" ".join(map(str, axis))}"/>'
            '<limit lower="-2.9" upper="2.9" effort="1" velocity="1"/></joint>'
        )
    parts.append(
        '<link name="flange"/><joint name="tip" type="fixed"><parent link="link7"/>'
        f'<child link="flange"/><origin xyz="0 0 {flange_offset}" rpy="0 0 0.4"/></joint>'
    )
    path.write_text("".join(parts) + "</robot>")
    return path


def panda(**options):
    urdf, flange, srdf = PUBLISHED["panda"]
    return UrdfRobot(urdf, flange_link=flange, srdf=srdf, **options)


@pytest.fixture(scope="module", params=["panda", "srs"])
def arm7(request, tmp_path_factory):
    """A Panda or an S-R-S arm on a tilted, shifted base (nothing hard-coded)."""
    if request.param == "panda":
        return panda(base2world=BASE2WORLD)
    path = seven_joint_urdf(tmp_path_factory.mktemp("srs") / "srs.urdf", SRS_JOINTS)
    return UrdfRobot(path, base2world=BASE2WORLD)


def test_the_shape_is_detected_from_the_axes_not_the_name(tmp_path):
    assert isinstance(panda().closed_form, RedundantGeometry)
    assert panda(closed_form=False).closed_form is None
    # Shoulder at the first moving joint's origin, wrist point 0.316 + 0.384 m above.
    geometry = panda().closed_form
    np.testing.assert_allclose(geometry.shoulder, [0, 0, 0.333], atol=1e-12)
    np.testing.assert_allclose(geometry.wrist, [0, 0, 1.033], atol=1e-12)
    # Axis 3 moved 1 cm sideways: axes 1-3 no longer meet.
    skewed = list(SRS_JOINTS)
    skewed[2] = ((0.01, 0, 0.2), (0, 0, 1))
    assert UrdfRobot(seven_joint_urdf(tmp_path / "a.urdf", skewed)).closed_form is None
    # Axis 6 moved 1 cm along axis 5's normal: axes 5 and 6 no longer meet.
    skewed = list(SRS_JOINTS)
    skewed[5] = ((0.01, 0, 0.2), (0, 1, 0))
    assert UrdfRobot(seven_joint_urdf(tmp_path / "b.urdf", skewed)).closed_form is None


def test_every_branch_reaches_its_pose_and_the_drawn_joints_are_among_them(arm7):
    joints = random_joints(arm7, 1000, np.random.default_rng(50))
    flange2world = arm7.flange2world(joints)
    flange2base = arm7.world2base @ flange2world
    # At the drawn q7 the drawn configuration is one of the 8 branches (mod 2 pi).
    branches, reachable, gap = redundant_ik(arm7.closed_form, flange2base, joints[:, 6:], arm7.home)
    assert reachable.any(axis=1).all() and np.all(gap[reachable] == 0.0)
    drawn = np.where(reachable, angle_gap(branches, joints[:, None]), np.inf).min(axis=1)
    assert drawn.max() < 1e-6
    # Every reachable branch at every sampled q7 reproduces the pose.
    branches, reachable, _ = arm7.closed_form_branches(flange2world)
    assert branches.shape == (1000, 8 * arm7.n_free_samples, 7)
    reached = arm7.flange2world(branches[reachable])
    target = np.repeat(flange2world, reachable.sum(axis=1), axis=0)
    np.testing.assert_allclose(reached, target, rtol=0, atol=1e-9)
    np.testing.assert_array_equal(branches[7, :, 6], np.repeat(arm7.free_joint_samples(), 8))


def test_every_numerical_solution_is_a_branch_at_its_own_q7():
    robot, numerical_arm = panda(), panda(closed_form=False)
    rng = np.random.default_rng(51)
    flange2world = robot.flange2world(random_joints(robot, 1000, rng))
    numerical, valid = numerical_ik_batch(
        numerical_arm, flange2world, draw_seeds(numerical_arm, 2, rng), TIGHT, rng
    )
    assert valid.any(axis=1).mean() > 0.9
    pose_index, seed_index = np.nonzero(valid)
    found = numerical[pose_index, seed_index]
    branches, reachable, _ = redundant_ik(
        robot.closed_form, robot.world2base @ flange2world[pose_index], found[:, 6:], robot.home
    )
    gap = np.where(reachable, angle_gap(branches, found[:, None]), np.inf).min(axis=1)
    assert gap.max() < 1e-6  # joint error = pose error (1e-10) x conditioning


def test_ik_batch_samples_q7_and_solves_as_often_as_the_numerical_ik():
    robot, numerical_arm = panda(), panda(closed_form=False)
    joints = random_joints(robot, 1000, np.random.default_rng(52))
    flange2world = robot.flange2world(joints)
    solutions, valid = robot.ik_batch(flange2world)
    _, numerical_valid = numerical_arm.ik_batch(flange2world)
    assert solutions.shape == (1000, 8, 7)  # one joint-7 sample of each branch
    assert valid.any(axis=1).sum() >= numerical_valid.any(axis=1).sum()
    assert np.all(robot.within_limits(solutions[valid]))
    reached = robot.flange2world(solutions[valid])
    target = np.repeat(flange2world, valid.sum(axis=1), axis=0)
    np.testing.assert_allclose(reached, target, rtol=0, atol=1e-9)
    # Valid first, nearest home first (the rule every IK here uses).
    distance, both = robot.joint_distance(solutions), valid[:, 1:]
    assert np.all(distance[:, 1:][both] - distance[:, :-1][both] >= -1e-12)  # ties: rounding
    assert np.all(valid[:, :-1] | ~valid[:, 1:])
    assert np.all(robot.limit_excess(flange2world[valid.any(axis=1)]) == 0.0)
    assert np.all(robot.reach_deficit(flange2world[valid.any(axis=1)]) == 0.0)


def test_the_reference_q7_is_sampled_first():
    robot = panda()
    joints = random_joints(robot, 200, np.random.default_rng(53))
    for q, pose in zip(joints, robot.flange2world(joints), strict=True):
        assert robot.free_joint_samples(q)[0] == q[6]
        branches, reachable, _ = robot.closed_form_branches(pose[None], reference=q)
        assert angle_gap(branches[0, :8][reachable[0, :8]], q).min() < 1e-6


def test_free_samples_by_hand():
    # Centres of 3 equal parts of [-3, 3]: -2, 0, 2.
    np.testing.assert_allclose(free_samples(0.5, -3.0, 3.0, 4), [0.5, -2.0, 0.0, 2.0])
    np.testing.assert_allclose(free_samples(1.0, -3.0, 3.0, 1), [1.0])


def test_out_of_reach_pose_has_no_branch_and_a_positive_deficit(arm7):
    far = arm7.base2world @ make_transform(np.eye(3), [3.0, 0.0, 0.5])
    solutions, valid = arm7.ik_batch(far[None])
    assert not valid.any() and np.isnan(solutions).all()
    # The flange is 3 m from the shoulder, the wrist point within 0.14 m of it, and
    # the shoulder-wrist distance at most 0.72 m (Panda) or 0.8 m: the elbow misses
    # by more than 2 m whatever q7.
    assert arm7.reach_deficit(far)[0] > 2.0
    assert arm7.limit_excess(far)[0] == np.inf


def test_compiled_settle_is_wrap_into_limits_then_sort_solutions():
    robot = panda()
    rng = np.random.default_rng(54)
    joints = rng.uniform(-9.0, 9.0, size=(300, 40, 7))
    joints[:, :5] = random_joints(robot, 300 * 5, rng).reshape(300, 5, 7) + 2 * np.pi
    reachable = rng.random((300, 40)) < 0.8
    solutions, valid = settle_branches(joints, reachable, robot.joint_limits, robot.home)
    wrapped, inside = wrap_into_limits(joints, robot.joint_limits, robot.home)
    want, want_valid = robot.sort_solutions(wrapped, reachable & inside)
    assert want_valid[:, 0].mean() > 0.9
    np.testing.assert_array_equal(valid, want_valid)
    np.testing.assert_allclose(solutions, want, rtol=0, atol=1e-12)
    # Families: of the branches b, b + 8, b + 16, ... the valid one nearest home.
    solutions, valid = settle_branches(joints, reachable, robot.joint_limits, robot.home, 8)
    distance = np.where(reachable & inside, robot.joint_distance(wrapped), np.inf)
    nearest = distance.reshape(300, 5, 8).argmin(axis=1)  # sample index per family
    picked = wrapped.reshape(300, 5, 8, 7)[np.arange(300)[:, None], nearest, np.arange(8)]
    picked_valid = np.isfinite(distance.reshape(300, 5, 8).min(axis=1))
    want, want_valid = robot.sort_solutions(picked, picked_valid)
    np.testing.assert_array_equal(valid, want_valid)
    np.testing.assert_allclose(solutions, want, rtol=0, atol=1e-12)


def test_new_limits_and_home_move_the_samples():
    robot = panda()
    limits = robot.joint_limits.copy()
    limits[6] = [0.2, 0.6]
    home = np.clip(robot.home, limits[:, 0], limits[:, 1])
    home[6] = 0.5
    robot.set_limits_and_home(limits, home)
    # home's 0.5, then the centres of 23 equal parts of [0.2, 0.6].
    want = np.concatenate([[0.5], 0.2 + (np.arange(23) + 0.5) * (0.4 / 23)])
    np.testing.assert_allclose(robot.free_joint_samples(), want, rtol=0, atol=1e-15)
    joints = random_joints(robot, 300, np.random.default_rng(55))
    solutions, valid = robot.ik_batch(robot.flange2world(joints))
    assert valid.any(axis=1).mean() > 0.9
    assert np.all((solutions[valid][:, 6] >= 0.2) & (solutions[valid][:, 6] <= 0.6))
