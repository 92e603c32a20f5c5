"""Damped-least-squares IK: convergence, agreement with closed form, determinism."""

from __future__ import annotations

import numpy as np
from tests.robots.helpers import ARM6_URDF, angle_gap, random_joints

from viewplan.robots.numerical_ik import (
    DlsSettings,
    damped_least_squares,
    draw_seeds,
    numerical_ik_batch,
    rotation_vectors,
)
from viewplan.robots.urdf import UrdfRobot

TIGHT = DlsSettings(position_tolerance=1e-10, rotation_tolerance=1e-10)


def test_converges_on_reachable_arm6_targets(arm6):
    joints = random_joints(arm6, 40, np.random.default_rng(10))
    flange2world = arm6.flange2world(joints)
    solutions, valid = arm6.ik_batch(flange2world)
    assert solutions.shape == (40, 8, 6)
    assert np.all(valid.any(axis=1))
    reached = arm6.flange2world(solutions[valid])
    targets = np.broadcast_to(flange2world[:, None], (40, 8, 4, 4))[valid]
    position_error = np.linalg.norm(reached[:, :3, 3] - targets[:, :3, 3], axis=1)
    assert position_error.max() < 1e-6
    cos_angle = (np.einsum("nij,nij->n", reached[:, :3, :3], targets[:, :3, :3]) - 1) / 2
    assert np.arccos(np.clip(cos_angle, -1, 1)).max() < 2e-6
    assert np.all(arm6.within_limits(solutions[valid]))


def test_solutions_are_distinct(arm6):
    joints = random_joints(arm6, 20, np.random.default_rng(11))
    solutions, valid = arm6.ik_batch(arm6.flange2world(joints))
    for row, row_valid in zip(solutions, valid, strict=True):
        found = row[row_valid]
        gaps = np.abs(found[:, None] - found[None]).max(axis=2)
        assert np.all(gaps[~np.eye(len(found), dtype=bool)] > 1e-4)


def test_agrees_with_closed_form_for_the_nearest_branch(puma):
    rng = np.random.default_rng(12)
    joints = random_joints(puma, 30, rng)
    joints = joints[np.abs(np.sin(joints[:, 4])) > 0.1]  # away from the wrist singularity
    flange2world = puma.flange2world(joints)
    closed_form, closed_valid = puma.ik_batch(flange2world)
    # Seed each valid branch with a perturbed copy of itself: DLS must land on it.
    # (Branches within the perturbation of a limit are left out: clamping there can
    # legitimately stall DLS.)
    targets = np.broadcast_to(flange2world[:, None], closed_form.shape[:2] + (4, 4))
    margin = np.minimum(
        closed_form - puma.joint_limits[:, 0], puma.joint_limits[:, 1] - closed_form
    ).min(axis=2)
    chosen = closed_valid & (margin > 0.1)
    branches = closed_form[chosen]
    assert len(branches) > 50
    seeds = branches + rng.uniform(-0.05, 0.05, branches.shape)
    found, converged, _ = damped_least_squares(puma, targets[chosen], seeds, TIGHT)
    assert np.all(converged)
    # It lands on the closed-form branch nearest its seed (usually the seeded one;
    # near the elbow singularity the two elbow branches can be closer than 0.05).
    all_branches = np.repeat(closed_form, 8, axis=0).reshape(-1, 8, 6)[chosen.ravel()]
    all_valid = np.repeat(closed_valid, 8, axis=0)[chosen.ravel()]
    seed_gap = np.where(all_valid, angle_gap(all_branches, seeds[:, None]), np.inf)
    nearest = all_branches[np.arange(len(seeds)), np.argmin(seed_gap, axis=1)]
    assert angle_gap(found, nearest).max() < 1e-8


def test_every_numerical_solution_is_a_closed_form_branch(puma):
    rng = np.random.default_rng(13)
    joints = random_joints(puma, 20, rng)
    flange2world = puma.flange2world(joints)
    numerical, valid = numerical_ik_batch(puma, flange2world, draw_seeds(puma, 8, rng), TIGHT, rng)
    closed_form, closed_valid = puma.ik_batch(flange2world)
    assert valid.any(axis=1).all()
    gap = angle_gap(numerical[:, :, None], closed_form[:, None])
    gap = np.where(closed_valid[:, None], gap, np.inf).min(axis=2)
    assert gap[valid].max() < 1e-6  # joint error = pose error (1e-10) x conditioning


def test_unreachable_target_does_not_converge(arm6):
    far = np.eye(4)
    far[:3, 3] = [3.0, 0.0, 1.0]
    solutions, valid = arm6.ik_batch(far[None])
    assert not valid.any() and np.isnan(solutions).all()
    assert arm6.ik(far).shape == (0, 6)


def test_same_rng_same_result():
    first = UrdfRobot(ARM6_URDF, rng=np.random.default_rng(7))
    second = UrdfRobot(ARM6_URDF, rng=np.random.default_rng(7))
    np.testing.assert_array_equal(first.ik_seeds, second.ik_seeds)
    target = first.flange2world(np.array([0.3, -0.8, 1.2, 0.1, 0.6, -0.2]))
    np.testing.assert_array_equal(first.ik(target), second.ik(target))
    np.testing.assert_array_equal(first.ik_seeds[0], first.home)


def test_joint_limits_respected_by_clamping():
    robot = UrdfRobot(ARM6_URDF, rng=np.random.default_rng(8))
    robot.set_limits_and_home(np.tile([-0.5, 0.5], (6, 1)))
    inside = robot.flange2world(np.full(6, 0.2))
    outside = robot.flange2world(np.array([1.5, 0.0, 0.0, 0.0, 0.0, 0.0]))
    assert robot.ik(inside).shape[0] >= 1
    assert np.all(robot.within_limits(robot.ik(inside)))
    assert np.all(np.abs(robot.ik_seeds) <= 0.5)
    # Shoulder pan 1.5 rad is outside +-0.5; no other configuration in the box reaches it.
    assert robot.ik(outside).shape[0] == 0


def test_rotation_vectors_match_scipy():
    from scipy.spatial.transform import Rotation

    rng = np.random.default_rng(14)
    rotvecs = Rotation.random(500, random_state=1).as_rotvec()
    # Include tiny angles and angles right at / next to pi.
    axes = rng.normal(size=(4, 3))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    extra = axes * np.array([[1e-9], [1e-5], [np.pi - 1e-6], [np.pi - 1e-3]])
    rotvecs = np.concatenate([rotvecs, extra])
    rotations = Rotation.from_rotvec(rotvecs).as_matrix()
    found = rotation_vectors(rotations)
    np.testing.assert_allclose(Rotation.from_rotvec(found).as_matrix(), rotations, atol=1e-12)
    np.testing.assert_allclose(
        np.linalg.norm(found, axis=1), np.linalg.norm(rotvecs, axis=1), atol=1e-12
    )


def test_position_only_solve_reaches_the_position_with_any_orientation(arm6):
    # Targets: positions the arm reaches, each with an unrelated random orientation.
    rng = np.random.default_rng(15)
    positions = arm6.flange2world(random_joints(arm6, 20, rng))[:, :3, 3]
    targets = arm6.flange2world(random_joints(arm6, 20, rng))
    targets[:, :3, 3] = positions
    settings = DlsSettings(rotation_weight=0.0, position_tolerance=1e-9)
    found, converged, _ = damped_least_squares(arm6, targets, np.tile(arm6.home, (20, 1)), settings)
    assert converged.mean() > 0.8  # from home alone; a few may stall
    reached = arm6.flange2world(found[converged])[:, :3, 3]
    assert np.abs(reached - positions[converged]).max() < 1e-9


def test_no_restarts_allowed_is_the_same_as_no_restart_generator(arm6):
    joints = random_joints(arm6, 10, np.random.default_rng(16))
    targets = np.repeat(arm6.flange2world(joints), 4, axis=0)
    seeds = np.tile(draw_seeds(arm6, 4, np.random.default_rng(17)), (10, 1))
    groups = np.repeat(np.arange(10), 4)
    settings = DlsSettings(max_restarts=0)
    with_rng = damped_least_squares(
        arm6, targets, seeds, settings, np.random.default_rng(1), groups
    )
    without = damped_least_squares(arm6, targets, seeds, settings, None, groups)
    np.testing.assert_array_equal(with_rng[0], without[0])
    np.testing.assert_array_equal(with_rng[1], without[1])


def test_first_solution_only_still_solves_every_pose(arm6):
    joints = random_joints(arm6, 10, np.random.default_rng(18))
    targets = np.repeat(arm6.flange2world(joints), 4, axis=0)
    seeds = np.tile(draw_seeds(arm6, 4, np.random.default_rng(19)), (10, 1))
    groups = np.repeat(np.arange(10), 4)
    found, converged, _ = damped_least_squares(
        arm6, targets, seeds, DlsSettings(first_solution_only=True), None, groups
    )
    assert converged.reshape(10, 4).any(axis=1).all()
    reached = arm6.flange2world(found[converged])
    np.testing.assert_allclose(reached, targets[converged], atol=2e-6)
