"""Helpers shared by the robot tests."""

from __future__ import annotations

from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
ARM6_URDF = REPO / "examples" / "robots" / "arm6.urdf"
DATA = REPO / "tests" / "data" / "robots"


def random_joints(robot, n, rng):
    """(n, dof) configurations uniform within the robot's limits."""
    low, high = robot.joint_limits[:, 0], robot.joint_limits[:, 1]
    return rng.uniform(low, high, size=(n, robot.dof))


def angle_gap(a, b):
    """Largest joint difference modulo 2 pi, (..., dof) -> (...)."""
    return np.abs(np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b))))).max(axis=-1)
