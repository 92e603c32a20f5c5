"""The built-in ``puma560``: a Puma-560-like 6R arm with a spherical wrist.

DH table (standard DH, Corke's classic Puma 560 table) with the 0.672 m pedestal
folded into d1 and the flange offset in d6::

    joint   d (m)     a (m)    alpha
      1     0.672     0         pi/2
      2     0         0.4318    0
      3     0.15005   0.0203   -pi/2
      4     0.4318    0         pi/2
      5     0         0        -pi/2
      6     0.0762    0         0      (0.0562 wrist centre -> flange + 0.02 tool plate)

At q = 0 the upper arm points along base +x, the forearm straight up.
Joint limits (degrees), Corke's Puma limits, each symmetric about the middle of
its joint's travel: q1 +-160, q2 -45..225 (about 90, the upper arm up), q3 -225..45
(about -90, the arm straight), q4 +-170 (Corke: -110..170), q5 +-100, q6 +-266.
Flipping the shoulder maps q2 -> 180 - q2 (with the elbow mirrored), and the two
elbow branches mirror q3 about -90 + atan(a3/d4), so these ranges keep most
branches admissible.
Home: q = (0, 45, -180, 0, 45, 0) degrees: elbow up, the flange 0.67 m ahead of the
waist axis at 0.66 m height, its z axis (the camera axis) pointing along base +x.
"""

from __future__ import annotations

import numpy as np

from viewplan.geometry.transforms import make_transform
from viewplan.robots.base import LinkShape
from viewplan.robots.dh import DHTable
from viewplan.robots.spherical_wrist import SphericalWristArm

PUMA560_TABLE = DHTable.from_lists(
    d=[0.672, 0.0, 0.15005, 0.4318, 0.0, 0.0762],
    a=[0.0, 0.4318, 0.0203, 0.0, 0.0, 0.0],
    alpha=[np.pi / 2, 0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, 0.0],
)
PUMA560_LIMITS = np.radians(
    [[-160.0, 160.0], [-45.0, 225.0], [-225.0, 45.0], [-170.0, 170.0], [-100.0, 100.0]]
    + [[-266.0, 266.0]]
)
PUMA560_HOME = np.radians([0.0, 45.0, -180.0, 0.0, 45.0, 0.0])

LOCAL_Z_TO_X = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
"""Rotation taking a shape's local z axis onto the link's x axis."""


def puma560_shapes(table: DHTable = PUMA560_TABLE) -> tuple[LinkShape, ...]:
    """Collision primitives sized like a Puma 560 (metres), one or two per link."""
    shoulder_height, upper_arm, shoulder_offset = table.d[0], table.a[1], table.d[2]
    forearm, flange = table.d[3], table.d[5]
    return (
        # Pedestal column up to just below the shoulder housing.
        LinkShape(
            0,
            "cylinder",
            (0.11, shoulder_height - 0.1),
            make_transform(None, (0.0, 0.0, (shoulder_height - 0.1) / 2)),
        ),
        # Shoulder housing along the shoulder axis z1, reaching the arm plane z1 = d3.
        LinkShape(
            1,
            "cylinder",
            (0.1, shoulder_offset + 0.1),
            make_transform(None, (0.0, 0.0, (shoulder_offset - 0.1) / 2)),
        ),
        # Upper arm from the shoulder (-a2, 0) to the elbow, in the plane z2 = d3.
        LinkShape(
            2,
            "capsule",
            (0.075, upper_arm),
            make_transform(LOCAL_Z_TO_X, (-upper_arm / 2, 0.0, shoulder_offset)),
        ),
        # Forearm along z3 from the elbow to the wrist centre.
        LinkShape(3, "capsule", (0.055, forearm), make_transform(None, (0.0, 0.0, forearm / 2))),
        # Wrist from the wrist centre to the flange along z5.
        LinkShape(5, "cylinder", (0.04, flange), make_transform(None, (0.0, 0.0, flange / 2))),
    )


def puma560(
    name: str = "puma560", base2world=None, joint_limits=None, home=None
) -> SphericalWristArm:
    """The built-in Puma-560-like arm.

    Parameters
    ----------
    name : robot name.
    base2world : (4, 4) base -> world, default identity (base on the floor at the origin).
    joint_limits : (6, 2) radians, default ``PUMA560_LIMITS``.
    home : (6,) radians, default ``PUMA560_HOME``.
    """
    return SphericalWristArm(
        name=name,
        table=PUMA560_TABLE,
        joint_limits=PUMA560_LIMITS if joint_limits is None else joint_limits,
        home=PUMA560_HOME if home is None else home,
        base2world=np.eye(4) if base2world is None else base2world,
        shapes=puma560_shapes(),
    )
