"""Closed-form inverse kinematics of 7R arms with a spherical shoulder and an
intersecting wrist pair (Franka Panda, KUKA iiwa), joint 7 as the free parameter.

The arm is described, as in :mod:`viewplan.robots.analytic`, by its seven revolute
axes at zero joints in the base frame (unit ``w_i``, points ``p_i``) and the flange
pose ``M`` there: flange2base = e^(w1 q1) ... e^(w7 q7) M. It has this shape when

- axes 1, 2 and 3 meet at one point, the shoulder ``S`` (1 and 2, 2 and 3 not parallel),
- axes 5 and 6 meet at one point, the wrist point ``W`` (not parallel),
- turning joint 4 changes the distance |S W| (neither point on axis 4).

Axis 7 is arbitrary: on the Panda it is 88 mm off the wrist point, so no 6-joint
closed form fits any locked joint, but once q7 is chosen the pose of link 6 is known
and the rest is three subproblems (geometric, as in He & Liu, ICCMA 2021, derived
here in product-of-exponentials form; Paden-Kahan subproblems 2 and 3):

1. ``G = flange2base M^-1 e^(-w7 q7) = e^(w1 q1) ... e^(w6 q6)``. e1..e3 fix ``S`` and
   e5, e6 fix ``W``, so |e^(w4 q4) W - S| = |G W - S|: q4 (2 roots, the elbow).
2. ``e^(w5 q5) e^(w6 q6) (G^-1 S) = e^(-w4 q4) S``: two turns about axes through
   ``W`` (2 roots, the wrist).
3. ``R1 R2 R3 = R_G (R4 R5 R6)^T``: R1 R2 w3 = R123 w3 (two turns, 2 roots, the
   shoulder), then q3 as the turn that finishes it.

Branch index = 8 * (q7 sample) + 4 * elbow + 2 * wrist + shoulder. The kernel is
:mod:`viewplan.robots.redundant_kernels` (numba), pose by pose.
"""

from __future__ import annotations

import dataclasses
import functools
import types
from dataclasses import dataclass

import numpy as np

from viewplan.robots.analytic import line_meeting

MIN_ARM = 1e-6
"""Shoulder and wrist points nearer axis 4 than this (m): q4 would not move them apart."""


@dataclass(frozen=True)
class RedundantGeometry:
    """A 7R arm of the module's shape.

    Attributes
    ----------
    axes : (7, 3) unit joint axes (base frame); points : (7, 3) a point on each (m).
    home_inverse : (4, 4) base -> flange at zero joints (M^-1).
    shoulder : (3,) where axes 1-3 meet; wrist : (3,) where axes 5 and 6 meet (m).
    probe : (3,) a unit vector _|_ axis 3 (to read q3).
    """

    axes: np.ndarray
    points: np.ndarray
    home_inverse: np.ndarray
    shoulder: np.ndarray
    wrist: np.ndarray
    probe: np.ndarray

    @classmethod
    def detect(
        cls, axes: np.ndarray, points: np.ndarray, flange2base: np.ndarray
    ) -> RedundantGeometry | None:
        """The geometry if the arm has the module's shape, else None.

        Parameters
        ----------
        axes, points : (7, 3) joint axes and points on them, base frame, zero joints.
        flange2base : (4, 4) flange pose at zero joints.
        """
        axes, points = np.asarray(axes, float), np.asarray(points, float)
        if axes.shape != (7, 3):
            return None
        shoulder = line_meeting(points[0], axes[0], points[1], axes[1])
        other = line_meeting(points[1], axes[1], points[2], axes[2])
        wrist = line_meeting(points[4], axes[4], points[5], axes[5])
        if shoulder is None or other is None or wrist is None:
            return None
        if np.linalg.norm(shoulder - other) > 1e-9:
            return None
        w4 = axes[3]
        for point in (shoulder, wrist):
            arm = point - points[3]
            if np.linalg.norm(arm - (arm @ w4) * w4) < MIN_ARM:
                return None
        probe = np.cross(axes[2], [1.0, 0.0, 0.0])
        if np.linalg.norm(probe) < 0.5:
            probe = np.cross(axes[2], [0.0, 1.0, 0.0])
        home = np.asarray(flange2base, float)
        home_inverse = np.eye(4)
        home_inverse[:3, :3] = home[:3, :3].T
        home_inverse[:3, 3] = -home[:3, :3].T @ home[:3, 3]
        return cls(axes, points, home_inverse, shoulder, wrist, probe / np.linalg.norm(probe))

    def fields(self) -> tuple:
        """The attributes in order, as the compiled solver takes them."""
        return tuple(getattr(self, field.name) for field in dataclasses.fields(self))


@functools.cache
def _kernels() -> types.ModuleType:
    """The compiled solver, imported on first use."""
    from viewplan.robots import redundant_kernels

    return redundant_kernels


def redundant_ik(
    geometry: RedundantGeometry, flange2base: np.ndarray, free: np.ndarray, reference: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All 8 branches at each given q7, for many flange poses, joint limits ignored.

    Parameters
    ----------
    geometry : the arm's :class:`RedundantGeometry`.
    flange2base : (n, 4, 4) flange -> base poses.
    free : (k,) or (n, k) values of joint 7 (rad).
    reference : (7,) or (n, 7) joints whose q1, q5, q6 are used where that angle is
        free (its axis holds the vector it would turn: q2 = 0 or q6 singular).

    Returns
    -------
    joints : (n, 8 k, 7) radians, branch = 8 * sample + 4 * elbow + 2 * wrist +
        shoulder; not reduced to one turn; finite (q1..q6 zero where the elbow
        has no root at that q7).
    reachable : (n, 8 k) bool, False where a subproblem has no real root.
    gap : (n, 8 k) metres the elbow distance misses its range by, or where it
        does not, the wrist (and shoulder) turns miss by; 0 where reachable.
    """
    flange2base = np.ascontiguousarray(flange2base, dtype=float)
    n = len(flange2base)
    samples = np.empty((n, np.shape(free)[-1]))
    samples[:] = free
    references = np.empty((n, 7))
    references[:] = reference
    return _kernels().redundant_ik(*geometry.fields(), flange2base, samples, references)


def free_samples(first: float, low: float, high: float, count: int) -> np.ndarray:
    """(count,) values of the free joint: ``first``, then ``count - 1`` spread evenly
    over [low, high] (the centres of equal parts)."""
    spread = low + (np.arange(count - 1) + 0.5) * ((high - low) / max(count - 1, 1))
    return np.concatenate([[first], spread])
