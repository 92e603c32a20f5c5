from __future__ import annotations

import numpy as np
import pytest
from tests.robots.helpers import ARM6_URDF

from viewplan.robots.puma import puma560
from viewplan.robots.urdf import UrdfRobot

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
    """The UR-shaped test arm with numerical IK (its closed form is tested apart)."""
    return UrdfRobot(ARM6_URDF, rng=np.random.default_rng(3), closed_form=False)
