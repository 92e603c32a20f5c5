"""Compiled damped least squares (robots/chain_kernels.py) against the numpy loop."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from tests.robots.helpers import DATA, random_joints
from tests.robots.published import PUBLISHED

from viewplan.robots import chain_kernels
from viewplan.robots.numerical_ik import (
    DlsSettings,
    damped_least_squares,
    distinct_solutions,
    numerical_ik_batch,
)
from viewplan.robots.urdf import UrdfRobot

NO_RESTART = DlsSettings(max_restarts=0)


class NumpyLoop(UrdfRobot):
    """The same URDF arm without its joint chain: IK runs the numpy loop."""

    def joint_chain(self):
        return None


def panda(cls=UrdfRobot, **options):
    """The Panda with numerical IK (its closed form is tested in test_redundant_ik)."""
    urdf, flange, srdf = PUBLISHED["panda"]
    return cls(urdf, flange_link=flange, srdf=srdf, closed_form=False, **options)


@pytest.fixture(scope="module")
def panda_arm():
    return panda()


@pytest.mark.parametrize("name", ["panda", "slider"])
def test_forward_kinematics_and_jacobian_match_the_link_frames(name):
    robot = panda() if name == "panda" else UrdfRobot(DATA / "slider_tree.urdf")
    chain = robot.joint_chain()
    joints = random_joints(robot, 20, np.random.default_rng(1))
    expected_flange, expected_jacobian = robot.jacobian(joints)
    flange, jacobian = np.empty((4, 4)), np.empty((6, robot.dof))
    work = np.empty((2 * robot.dof + 10, 3))
    for q, want_flange, want_jacobian in zip(
        joints, expected_flange, expected_jacobian, strict=True
    ):
        chain_kernels.forward(
            chain.origin_rotations, chain.origin_shifts, chain.kinds, chain.axes,
            chain.columns, robot.base2world, q, flange, jacobian, 1.0, work,
        )  # fmt: skip
        np.testing.assert_allclose(flange, want_flange, atol=1e-12)
        np.testing.assert_allclose(jacobian, want_jacobian, atol=1e-12)


def test_rotation_vector_matches_scipy_near_zero_and_pi():
    rng = np.random.default_rng(2)
    axes = Rotation.random(300, random_state=3).apply([0.0, 0.0, 1.0])
    angles = np.concatenate([rng.uniform(0, np.pi, 100), 1e-9 * rng.random(100)])
    angles = np.concatenate([angles, np.pi - 1e-7 * rng.random(100)])
    rotvecs = axes * angles[:, None]
    out = np.empty(3)
    for rotvec in rotvecs:
        chain_kernels.rotation_vector(Rotation.from_rotvec(rotvec).as_matrix(), out)
        # At pi the axis sign is free: compare the rotations, and the angle.
        want = Rotation.from_rotvec(rotvec).as_matrix()
        np.testing.assert_allclose(Rotation.from_rotvec(out).as_matrix(), want, atol=1e-9)
        assert abs(np.linalg.norm(out) - np.linalg.norm(rotvec)) < 1e-9


@pytest.mark.parametrize("rotation_weight", [1.0, 0.0])
def test_compiled_runs_the_numpy_loop_step_for_step(panda_arm, rotation_weight):
    # Same seeds, no restarts: every run converges (or not) to the same joints.
    reference = panda(NumpyLoop)
    poses = panda_arm.flange2world(random_joints(panda_arm, 40, np.random.default_rng(4)))
    targets = np.repeat(poses, 8, axis=0)
    seeds = np.tile(panda_arm.ik_seeds, (40, 1))
    groups = np.repeat(np.arange(40), 8)
    settings = DlsSettings(max_restarts=0, rotation_weight=rotation_weight)
    joints, converged, residual = damped_least_squares(
        panda_arm, targets, seeds, settings, None, groups
    )
    want_joints, want_converged, want_residual = damped_least_squares(
        reference, targets, seeds, settings, None, groups
    )
    np.testing.assert_array_equal(converged, want_converged)
    np.testing.assert_allclose(joints, want_joints, atol=1e-8)
    np.testing.assert_allclose(residual, want_residual, atol=1e-9)
    assert converged.mean() > 0.2  # not a vacuous comparison


def test_a_thousand_reachable_panda_poses_are_solved_at_least_as_often_as_before(panda_arm):
    # Poses: FK of joints within the limits, so each is reachable within them. The
    # old solver (numpy loop, one restart) is the reference.
    old = panda(NumpyLoop, ik_settings=DlsSettings(max_restarts=1))
    poses = panda_arm.flange2world(random_joints(panda_arm, 1000, np.random.default_rng(5)))
    solutions, valid = panda_arm.ik_batch(poses)
    _, old_valid = old.ik_batch(poses)
    assert valid.any(axis=1).sum() >= old_valid.any(axis=1).sum()
    reached = panda_arm.flange2world(solutions[valid])
    targets = np.broadcast_to(poses[:, None], valid.shape + (4, 4))[valid]
    position_error = np.linalg.norm(reached[:, :3, 3] - targets[:, :3, 3], axis=1)
    relative = Rotation.from_matrix(reached[:, :3, :3] @ np.swapaxes(targets[:, :3, :3], 1, 2))
    assert position_error.max() <= 1e-6
    assert relative.magnitude().max() <= 1e-6
    assert np.all(panda_arm.within_limits(solutions[valid]))


def test_restarts_are_deterministic(panda_arm):
    poses = panda_arm.flange2world(random_joints(panda_arm, 30, np.random.default_rng(6)))
    first = panda_arm.ik_batch(poses)
    second = panda_arm.ik_batch(poses)
    np.testing.assert_array_equal(first[1], second[1])
    np.testing.assert_array_equal(first[0], second[0])


def test_wrist_sphere_by_hand(panda_arm):
    # Panda: the first moving joint's origin is 0.333 m above the base; the offsets
    # from it to joint 7's origin sum to 0.316 + 0.0825 + |(-0.0825, 0.384)| + 0.088
    # and link8 (the flange) sits 0.107 m along joint 7's axis, its own z.
    radius = 0.316 + 0.0825 + np.hypot(0.0825, 0.384) + 0.088
    centre = np.array([0.0, 0.0, 0.333])
    flange = []
    for z_axis in ([1.0, 0.0, 0.0], [-1.0, 0.0, 0.0]):
        pose = np.eye(4)
        pose[:3, 2] = z_axis
        pose[:3, 1] = [0.0, 1.0, 0.0]
        pose[:3, 0] = np.cross(pose[:3, 1], pose[:3, 2])
        pose[:3, 3] = centre + [0.95, 0.0, 0.0]
        flange.append(pose)
    flange = np.array(flange)
    # Both flanges lie inside the flange sphere (0.95 < radius + 0.107) ...
    np.testing.assert_allclose(panda_arm.sphere_deficit(flange), [0.0, 0.0], atol=1e-12)
    # ... but with z pointing back at the base, joint 7's origin is 0.95 + 0.107 away.
    want = [0.0, 0.95 + 0.107 - radius]
    np.testing.assert_allclose(panda_arm.wrist_deficit(flange), want, atol=1e-9)
    # Every reachable pose passes (FK of joints within the limits).
    joints = random_joints(panda_arm, 500, np.random.default_rng(7))
    assert np.all(panda_arm.wrist_deficit(panda_arm.flange2world(joints)) == 0.0)


def test_one_compiled_call_gives_the_solve_then_duplicates_and_sort(panda_arm):
    # numerical_ik_batch runs solve, duplicate removal and sorting in one kernel
    # (solve_poses); the reference is the solve alone (compiled_least_squares, same
    # restart draws from the same seed) followed by the numpy duplicate rule and
    # sort_solutions, on 1,000 reachable poses (FK of joints within the limits).
    poses = panda_arm.flange2world(random_joints(panda_arm, 1000, np.random.default_rng(6)))
    seeds, settings = panda_arm.ik_seeds, panda_arm.ik_settings
    solutions, valid = numerical_ik_batch(
        panda_arm, poses, seeds, settings, np.random.default_rng(7)
    )
    n, n_seeds = len(poses), len(seeds)
    joints, converged, _ = damped_least_squares(
        panda_arm,
        np.repeat(poses, n_seeds, axis=0),
        np.tile(seeds, (n, 1)),
        settings,
        np.random.default_rng(7),
        np.repeat(np.arange(n), n_seeds),
    )
    want_solutions, want_valid = distinct_solutions(
        panda_arm, joints.reshape(n, n_seeds, -1), converged.reshape(n, n_seeds), settings
    )
    np.testing.assert_array_equal(valid, want_valid)
    np.testing.assert_allclose(solutions, want_solutions, atol=1e-9)  # NaN where invalid
    assert valid.any(axis=1).sum() > 950 and (valid.sum(axis=1) > 1).any()


def test_position_residual_is_the_flange_gap_of_the_final_joints(panda_arm):
    # The residual the position-only solve returns equals the distance between the
    # target and the numpy FK of the joints it ended at (the former second pass).
    rng = np.random.default_rng(8)
    reachable = panda_arm.flange2world(random_joints(panda_arm, 20, rng))
    far = reachable.copy()
    far[:, :3, 3] *= rng.uniform(1.5, 3.0, (20, 1))  # many beyond the reach sphere
    poses = np.concatenate([reachable, far])
    settings = DlsSettings(rotation_weight=0.0, max_iterations=50, first_solution_only=True)
    targets = np.repeat(poses, 8, axis=0)
    joints, converged, residual = damped_least_squares(
        panda_arm, targets, np.tile(panda_arm.ik_seeds, (40, 1)), settings, None,
        np.repeat(np.arange(40), 8),
    )  # fmt: skip
    gap = np.linalg.norm(panda_arm.flange2world(joints)[:, :3, 3] - targets[:, :3, 3], axis=1)
    np.testing.assert_allclose(residual, gap, atol=1e-12)
    assert (~converged).sum() > 100  # the unconverged runs are compared too


def test_runs_given_out_of_group_order_get_the_results_of_the_ordered_solve(panda_arm):
    poses = panda_arm.flange2world(random_joints(panda_arm, 10, np.random.default_rng(9)))
    targets = np.repeat(poses, 8, axis=0)
    seeds = np.tile(panda_arm.ik_seeds, (10, 1))
    groups = np.repeat(np.arange(10), 8)
    shuffle = np.random.default_rng(10).permutation(80)
    ordered = damped_least_squares(panda_arm, targets, seeds, NO_RESTART, None, groups)
    shuffled = damped_least_squares(
        panda_arm, targets[shuffle], seeds[shuffle], NO_RESTART, None, groups[shuffle]
    )
    for want, got in zip(ordered, shuffled, strict=True):
        np.testing.assert_array_equal(got, want[shuffle])
