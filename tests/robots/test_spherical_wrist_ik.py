"""Closed-form IK of the Puma: round trips, branch counts, singularities, reach."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree
from tests.robots.helpers import angle_gap, random_joints

from viewplan.geometry.transforms import make_transform, rpy_to_matrix
from viewplan.robots.puma import puma560

D1, A2, D3, A3, D4, D6 = 0.672, 0.4318, 0.15005, 0.0203, 0.4318, 0.0762
OUTER_RADIUS = np.hypot(D3, A2 + np.hypot(A3, D4))  # wrist-centre reach about the shoulder


def round_trip_error(robot, flange2world, solutions, valid):
    """Largest |FK(solution) - target| entry over all valid solutions."""
    reached = robot.flange2world(solutions[valid])
    targets = np.broadcast_to(flange2world[:, None], solutions.shape[:2] + (4, 4))[valid]
    return np.abs(reached - targets).max()


def test_every_branch_reproduces_the_pose(puma):
    joints = random_joints(puma, 3000, np.random.default_rng(0))
    flange2world = puma.flange2world(joints)
    solutions, valid = puma.ik_batch(flange2world)
    assert solutions.shape == (3000, 8, 6) and valid.shape == (3000, 8)
    assert round_trip_error(puma, flange2world, solutions, valid) < 1e-9
    assert np.all(puma.within_limits(solutions[valid]))
    # The configuration that made the pose is among the solutions (modulo 2 pi).
    gap = np.where(valid, angle_gap(solutions, joints[:, None]), np.inf).min(axis=1)
    assert gap.max() < 1e-8


def test_eight_branches_with_wide_limits(wide_puma):
    rng = np.random.default_rng(1)
    joints = random_joints(wide_puma, 2000, rng)
    # Keep generic poses: away from the wrist (q5 = 0), elbow and shoulder singularities.
    joints = joints[np.abs(np.sin(joints[:, 4])) > 0.05]
    flange2world = wide_puma.flange2world(joints)
    centres = wide_puma.link_frames(joints)[:, 4, :3, 3]
    rho = np.hypot(centres[:, 0], centres[:, 1])
    radius = np.linalg.norm(centres - [0.0, 0.0, D1], axis=1)
    generic = (rho > D3 + 0.02) & (radius < OUTER_RADIUS - 0.02) & (radius > 0.2)
    solutions, valid = wide_puma.ik_batch(flange2world[generic])
    assert np.all(valid.sum(axis=1) == 8)
    assert round_trip_error(wide_puma, flange2world[generic], solutions, valid) < 1e-9
    # The 8 branches are 8 different configurations.
    pairwise = angle_gap(solutions[:, :, None], solutions[:, None, :])
    off_diagonal = ~np.eye(8, dtype=bool)
    assert pairwise[:, off_diagonal].min() > 1e-6


def test_solutions_sorted_by_distance_to_home(puma):
    joints = random_joints(puma, 500, np.random.default_rng(2))
    solutions, valid = puma.ik_batch(puma.flange2world(joints))
    distance = np.where(valid, np.linalg.norm(solutions - puma.home, axis=2), np.inf)
    assert np.all(distance[:, :-1] <= distance[:, 1:])
    assert np.all(np.isnan(solutions[~valid]))
    assert np.all(valid[:, :-1] >= valid[:, 1:])  # valid ones first


def test_ik_single_pose_matches_batch(puma):
    joints = np.radians([10.0, 60.0, -150.0, 20.0, 30.0, -40.0])
    solutions = puma.ik(puma.flange2world(joints))
    assert solutions.ndim == 2 and solutions.shape[1] == 6
    assert angle_gap(solutions, joints).min() < 1e-9
    np.testing.assert_allclose(
        puma.flange2world(solutions[0]), puma.flange2world(joints), atol=1e-9
    )


def test_angles_wrapped_into_limits():
    # q6 limits beyond pi: a q6 of 200 deg must come back as 200 deg, not -160 deg.
    puma = puma560(home=np.radians([0.0, 45.0, -180.0, 0.0, 45.0, 180.0]))
    joints = np.radians([0.0, 45.0, -180.0, 0.0, 45.0, 200.0])
    solutions = puma.ik(puma.flange2world(joints))
    np.testing.assert_allclose(solutions[0], joints, atol=1e-9)


def test_wrist_singularity_uses_reference_q4(wide_puma):
    joints = np.array([0.3, 1.0, -2.0, 0.7, 0.0, -0.4])  # q5 = 0: only q4 + q6 matters
    flange2world = wide_puma.flange2world(joints)
    reference = np.array([0.0, 0.0, 0.0, -0.5, 0.0, 0.0])
    solutions, valid = wide_puma.ik_batch(flange2world[None], reference=reference)
    assert np.all(np.isfinite(solutions[valid])) and valid.sum() == 8
    assert round_trip_error(wide_puma, flange2world[None], solutions, valid) < 1e-9
    unflipped = solutions[valid][np.abs(solutions[valid][:, 4]) < 1e-9]
    assert np.any(np.abs(unflipped[:, 3] - (-0.5)) < 1e-12)
    # q6 absorbs the roll: q4 + q6 is unchanged.
    matching = unflipped[np.abs(unflipped[:, 3] + 0.5) < 1e-12]
    np.testing.assert_allclose(
        np.angle(np.exp(1j * (matching[:, 3] + matching[:, 5]))), 0.3, atol=1e-9
    )


def test_shoulder_singularity_is_finite(wide_puma):
    # Wrist centre on the cylinder rho = d3 (r = 0): both waist roots coincide.
    q3 = -np.pi / 2 - 0.6
    gamma = q3 + np.arctan2(D4, A3)
    elbow = A2 + np.hypot(A3, D4) * np.exp(1j * gamma)
    q2 = np.pi / 2 - np.angle(elbow)
    joints = np.array([0.4, q2, q3, 0.2, 0.8, 0.1])
    centre = wide_puma.link_frames(joints)[0, 4, :3, 3]
    assert np.hypot(centre[0], centre[1]) == pytest.approx(D3, abs=1e-12)
    flange2world = wide_puma.flange2world(joints)
    solutions, valid = wide_puma.ik_batch(flange2world[None])
    assert valid.sum() >= 4 and np.all(np.isfinite(solutions[valid]))
    assert round_trip_error(wide_puma, flange2world[None], solutions, valid) < 1e-7
    assert angle_gap(solutions[valid], joints).min() < 1e-6


def flange_for_wrist_centre(centres, rotation=None):
    """Flange poses (n, 4, 4) whose wrist centre is at ``centres`` (n, 3)."""
    rotation = np.eye(3) if rotation is None else rotation
    poses = np.broadcast_to(make_transform(rotation), (len(centres), 4, 4)).copy()
    poses[:, :3, 3] = centres + D6 * rotation[:, 2]
    return poses


def test_far_pose_deficit_is_distance_beyond_reach(puma):
    direction = np.array([np.cos(0.7), np.sin(0.7), 0.3])
    direction /= np.linalg.norm(direction)
    beyond = np.array([0.01, 0.5, 3.0])
    centres = [0.0, 0.0, D1] + (OUTER_RADIUS + beyond)[:, None] * direction
    flange2world = flange_for_wrist_centre(centres, rpy_to_matrix((0.2, 0.4, -1.0)))
    np.testing.assert_allclose(puma.reach_deficit(flange2world), beyond, atol=1e-9)
    solutions, valid = puma.ik_batch(flange2world)
    assert not valid.any() and np.all(np.isnan(solutions))
    assert puma.ik(flange2world[0]).shape == (0, 6)


def test_deficit_inside_the_waist_cylinder(puma):
    # Straight above the shoulder: the nearest reachable centre is d3 away sideways.
    flange2world = flange_for_wrist_centre(np.array([[0.0, 0.0, D1 + 0.5]]))
    np.testing.assert_allclose(puma.reach_deficit(flange2world), [D3], atol=1e-12)
    # Higher up, beyond the outer shell: the nearest point is where the shell meets
    # the cylinder, at height sqrt(R^2 - d3^2) above the shoulder.
    flange2world = flange_for_wrist_centre(np.array([[0.0, 0.0, D1 + 1.2]]))
    corner = np.hypot(D3, 1.2 - np.sqrt(OUTER_RADIUS**2 - D3**2))
    np.testing.assert_allclose(puma.reach_deficit(flange2world), [corner], atol=1e-12)


def test_deficit_with_a_moved_base():
    base2world = make_transform(rpy_to_matrix((0.0, 0.0, 2.0)), (3.0, 1.0, 0.2))
    puma = puma560(base2world=base2world)
    direction = np.array([1.0, 0.5, 0.2]) / np.linalg.norm([1.0, 0.5, 0.2])
    centre_in_base = [0.0, 0.0, D1] + (OUTER_RADIUS + 0.25) * direction[None]
    centre = centre_in_base @ base2world[:3, :3].T + base2world[:3, 3]
    flange2world = flange_for_wrist_centre(centre)
    np.testing.assert_allclose(puma.reach_deficit(flange2world), [0.25], atol=1e-9)


def test_reachable_poses_have_zero_deficit(puma):
    joints = random_joints(puma, 1000, np.random.default_rng(4))
    assert np.all(puma.reach_deficit(puma.flange2world(joints)) == 0.0)


def test_deficit_zero_exactly_where_ik_finds_a_solution(wide_puma):
    # Second method: with limits ignored, IK succeeds iff the deficit is 0, and the
    # deficit never exceeds the distance to a wrist centre the arm does reach.
    rng = np.random.default_rng(5)
    centres = rng.uniform([-1.2, -1.2, -0.4], [1.2, 1.2, 1.8], size=(4000, 3))
    rotation = rpy_to_matrix((0.5, -0.3, 0.9))
    deficit = wide_puma.reach_deficit(flange_for_wrist_centre(centres, rotation))
    _, valid = wide_puma.ik_batch(flange_for_wrist_centre(centres, rotation))
    clear = np.abs(deficit) > 1e-9
    assert np.array_equal(valid.any(axis=1)[clear], deficit[clear] == 0.0)
    assert np.all(valid.any(axis=1)[deficit == 0.0])
    reached = wide_puma.link_frames(random_joints(wide_puma, 3000, rng))[:, 4, :3, 3]
    nearest, _ = cKDTree(reached).query(centres)
    assert np.all(deficit <= nearest + 1e-12)
    assert deficit.max() > 0.3 and np.mean(deficit > 0) > 0.2


def test_per_pose_references_at_the_wrist_singularity(wide_puma):
    joints = np.array([[0.3, 1.0, -2.0, 0.7, 0.0, -0.4], [-0.5, 0.8, -1.5, 0.1, 0.0, 0.9]])
    flange2world = wide_puma.flange2world(joints)
    reference = np.zeros((2, 6))
    reference[:, 3] = [-0.5, 1.2]  # q4 to use at q5 = 0, one per pose
    solutions, valid = wide_puma.ik_batch(flange2world, reference=reference)
    assert round_trip_error(wide_puma, flange2world, solutions, valid) < 1e-9
    for row, row_valid, q4 in zip(solutions, valid, reference[:, 3], strict=True):
        unflipped = row[row_valid][np.abs(row[row_valid][:, 4]) < 1e-9]
        assert np.any(np.abs(unflipped[:, 3] - q4) < 1e-12)  # the flip gives q4 + pi
