"""Forward kinematics of the standard-DH Puma chain against hand-worked values."""

from __future__ import annotations

import numpy as np
from tests.robots.helpers import random_joints

from viewplan.geometry.transforms import make_transform, rpy_to_matrix
from viewplan.robots.dh import DHTable, dh_link_frames

# Puma table entries, written out again here (not read from the model).
D1, A2, D3, A3, D4, D6 = 0.672, 0.4318, 0.15005, 0.0203, 0.4318, 0.0762


def test_zero_configuration_by_hand(puma):
    # q = 0: x1 = x0, z1 = -y0; elbow at a2 along x, offset d3 along z1 = -y,
    # forearm along z3 = +z0, and the wrist frames end up aligned with the base.
    flange2world = puma.flange2world(np.zeros(6))
    expected = make_transform(np.eye(3), (A2 + A3, -D3, D1 + D4 + D6))
    np.testing.assert_allclose(flange2world, expected, atol=1e-12)
    wrist_centre = puma.link_frames(np.zeros(6))[0, 4, :3, 3]
    np.testing.assert_allclose(wrist_centre, (A2 + A3, -D3, D1 + D4), atol=1e-12)


def test_waist_quarter_turn_by_hand(puma):
    flange2world = puma.flange2world(np.radians([90.0, 0, 0, 0, 0, 0]))
    rot_z90 = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    expected = make_transform(rot_z90, (D3, A2 + A3, D1 + D4 + D6))
    np.testing.assert_allclose(flange2world, expected, atol=1e-12)


def test_shoulder_quarter_turn_by_hand(puma):
    # q2 = 90 deg: upper arm straight up (x2 = z0), elbow offset a3 further up,
    # the forearm then points along z3 = -x0 and the flange z axis too.
    flange2world = puma.flange2world(np.radians([0.0, 90, 0, 0, 0, 0]))
    rotation = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
    expected = make_transform(rotation, (-D4 - D6, -D3, D1 + A2 + A3))
    np.testing.assert_allclose(flange2world, expected, atol=1e-12)


def test_single_revolute_joint_circle():
    # One joint with a = 0.5: the tip moves on a circle of radius 0.5.
    table = DHTable.from_lists(d=[0.2], a=[0.5], alpha=[0.0])
    angles = np.linspace(-np.pi, np.pi, 7)
    frames = dh_link_frames(table, np.eye(4), angles[:, None])
    expected = np.stack([0.5 * np.cos(angles), 0.5 * np.sin(angles), np.full(7, 0.2)], axis=1)
    np.testing.assert_allclose(frames[:, 1, :3, 3], expected, atol=1e-12)


def test_vectorised_equals_one_at_a_time(puma):
    joints = random_joints(puma, 50, np.random.default_rng(0))
    batch = puma.link_frames(joints)
    single = np.stack([puma.link_frames(q)[0] for q in joints])
    assert batch.shape == (50, 7, 4, 4)
    np.testing.assert_allclose(batch, single, atol=1e-14)
    np.testing.assert_allclose(batch[:, 0], np.broadcast_to(np.eye(4), (50, 4, 4)))


def test_flange_shapes(puma):
    assert puma.flange2world(np.zeros(6)).shape == (4, 4)
    assert puma.flange2world(np.zeros((3, 6))).shape == (3, 4, 4)
    assert puma.link_frames(np.zeros(6)).shape == (1, 7, 4, 4)
    assert puma.n_links == 7


def test_base_pose_moves_everything_rigidly():
    from viewplan.robots.puma import puma560

    base2world = make_transform(rpy_to_matrix((0.3, -0.2, 1.1)), (1.0, -2.0, 0.5))
    moved = puma560(base2world=base2world)
    still = puma560()
    joints = random_joints(still, 20, np.random.default_rng(1))
    np.testing.assert_allclose(
        moved.link_frames(joints), base2world @ still.link_frames(joints), atol=1e-12
    )
