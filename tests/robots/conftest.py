from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from viewplan.robots.puma import puma560
from viewplan.robots.urdf import UrdfRobot

REPO = Path(__file__).resolve().parents[2]
ARM6_URDF = REPO / "examples" / "robots" / "arm6.urdf"
DATA = REPO / "tests" / "data" / "robots"
WIDE_LIMITS = np.tile([-np.pi, np.pi], (6, 1))


@pytest.fixture
def puma():
    return puma560()


@pytest.fixture
def wide_puma():
    """Puma with every joint limited only to (-pi, pi): all 8 branches admissible."""
    return puma560(joint_limits=WIDE_LIMITS, home=np.zeros(6))


@pytest.fixture
def arm6():
    return UrdfRobot(ARM6_URDF, rng=np.random.default_rng(3))


def random_joints(robot, n, rng):
    """(n, dof) configurations uniform within the robot's limits."""
    low, high = robot.joint_limits[:, 0], robot.joint_limits[:, 1]
    return rng.uniform(low, high, size=(n, robot.dof))


def angle_gap(a, b):
    """Largest joint difference modulo 2 pi, (..., dof) -> (...)."""
    return np.abs(np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b))))).max(axis=-1)
