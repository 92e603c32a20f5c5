"""Closed-form inverse kinematics of a Puma-type arm with a spherical wrist.

The arm is a standard-DH chain (see :mod:`viewplan.robots.dh`) of this shape::

    joint   d    a    alpha
      1     d1   0     pi/2    waist (d1: shoulder height)
      2     0    a2    0       shoulder
      3     d3   a3   -pi/2    elbow (d3: shoulder offset, a3: elbow offset)
      4     d4   0     pi/2    wrist roll (d4: forearm length)
      5     0    0    -pi/2    wrist pitch
      6     d6   0     0       flange roll (d6: wrist centre -> flange)

with zero joint offsets. The wrist centre ``c = p - d6 z6`` depends on q1..q3 only:
with ``r = px cos q1 + py sin q1`` and ``z = pz - d1``,

    px sin q1 - py cos q1 = d3                             (waist, 2 roots)
    r = a2 cos q2 + a3 cos q23 - d4 sin q23
    z = a2 sin q2 + a3 sin q23 + d4 cos q23                (elbow, 2 roots)

and the wrist angles follow from R36 = R03^T R06, whose third column is
``(-cos q4 sin q5, -sin q4 sin q5, cos q5)`` (wrist flip: q4 + pi, -q5, q6 + pi).
Branch index = 4 * shoulder + 2 * elbow + flip, 8 in all.

Reachable wrist centres (joint limits ignored) form a spherical shell about the
shoulder point (0, 0, d1), radii ``sqrt(d3^2 + (a2 -+ L3)^2)`` with
``L3 = hypot(a3, d4)``, minus the cylinder ``rho < |d3|`` about the waist axis.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from viewplan.errors import ViewplanValueError
from viewplan.robots.base import RobotModel, as_batch, limit_violation, wrap_into_limits
from viewplan.robots.dh import DHTable, dh_link_frames

N_BRANCHES = 8
SPHERICAL_WRIST_ALPHA = np.array([np.pi / 2, 0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, 0.0])
REACH_TOLERANCE = 1e-10
"""Slack on the cosine/sine of the elbow and waist equations for boundary poses."""
SINGULAR_SIN_Q5 = 1e-12
"""Below this |sin q5| the wrist is singular: q4 is taken from the reference."""


def check_spherical_wrist_table(table: DHTable) -> None:
    """Raise ViewplanValueError unless ``table`` has the shape this solver handles."""
    zero_entries = np.concatenate([table.a[[0, 3, 4, 5]], table.d[[1, 4]], table.offset])
    if (
        table.dof != 6
        or not np.allclose(table.alpha, SPHERICAL_WRIST_ALPHA, atol=1e-12)
        or not np.allclose(zero_entries, 0.0, atol=1e-12)
        or table.a[1] <= 0.0
    ):
        raise ViewplanValueError(
            "closed-form IK needs a Puma-type DH table: alpha = [pi/2, 0, -pi/2, pi/2, "
            "-pi/2, 0], a1 = a4 = a5 = a6 = 0, d2 = d5 = 0, zero offsets, a2 > 0"
        )


class WristArmGeometry(NamedTuple):
    """The lengths (m) and angle (rad) of a Puma-shape table the solver uses."""

    shoulder_height: float  # d1
    upper_arm: float  # a2
    shoulder_offset: float  # d3
    flange_offset: float  # d6, wrist centre -> flange along z6
    forearm: float  # hypot(a3, d4), elbow -> wrist centre
    elbow_angle: float  # atan2(d4, a3), gamma = q3 + elbow_angle
    inner: float  # inner radius of the wrist-centre shell about the shoulder point
    outer: float  # outer radius of the shell

    @classmethod
    def from_table(cls, table: DHTable) -> WristArmGeometry:
        """Check ``table`` (:func:`check_spherical_wrist_table`) and extract its geometry."""
        check_spherical_wrist_table(table)
        d1, a2, d3, d6 = (
            float(value) for value in (table.d[0], table.a[1], table.d[2], table.d[5])
        )
        forearm = float(np.hypot(table.a[2], table.d[3]))
        return cls(
            shoulder_height=d1,
            upper_arm=a2,
            shoulder_offset=d3,
            flange_offset=d6,
            forearm=forearm,
            elbow_angle=float(np.arctan2(table.d[3], table.a[2])),
            inner=float(np.hypot(d3, a2 - forearm)),
            outer=float(np.hypot(d3, a2 + forearm)),
        )


def wrist_centres(geometry: WristArmGeometry, flange2base: np.ndarray) -> np.ndarray:
    """Wrist centre positions (n, 3) in the base frame for flange poses (n, 4, 4)."""
    return flange2base[:, :3, 3] - geometry.flange_offset * flange2base[:, :3, 2]


def wrist_centre_deficit(geometry: WristArmGeometry, centres: np.ndarray) -> np.ndarray:
    """Euclidean distance (m) from wrist centres (n, 3) to the reachable set.

    The set is rotationally symmetric about the waist axis, so the distance is
    measured in the (rho, z) half-plane: the nearest point is a radial projection
    onto a shell sphere, the horizontal foot on the cylinder ``rho = |d3|``, or one
    of the corners where they meet; each candidate counts only if it lies in the set.
    """
    inner, outer = geometry.inner, geometry.outer
    offset = abs(geometry.shoulder_offset)
    shells = np.array([inner, outer])
    corner_z = np.sqrt(shells**2 - offset**2)
    corner_z = np.concatenate([corner_z, -corner_z])
    rho = np.hypot(centres[:, 0], centres[:, 1])[:, None]
    z = (centres[:, 2] - geometry.shoulder_height)[:, None]
    radius = np.hypot(rho, z)
    # Radial projection onto each shell: in the set if it stays outside the cylinder.
    projection_ok = (rho * shells >= offset * radius) & (radius > 0.0)
    shell_gap = np.where(projection_ok, np.abs(radius - shells), np.inf).min(axis=1)
    # Horizontal foot on the cylinder: in the set if it lies between the shells.
    foot_radius_sq = offset**2 + z[:, 0] ** 2
    foot_ok = (foot_radius_sq >= inner**2) & (foot_radius_sq <= outer**2)
    foot_gap = np.where(foot_ok, np.abs(offset - rho[:, 0]), np.inf)
    corner_gap = np.hypot(rho - offset, z - corner_z).min(axis=1)
    best = np.minimum(np.minimum(shell_gap, foot_gap), corner_gap)
    inside = (radius[:, 0] >= inner) & (radius[:, 0] <= outer) & (rho[:, 0] >= offset)
    return np.where(inside, 0.0, best)


BRANCH_SHAPE = (2, 2, 2)
"""Branch axes (shoulder, elbow, flip); flattened C-order they give the branch index."""
SHOULDER_SIGN = np.array([1.0, -1.0]).reshape(2, 1, 1)
SHOULDER_TURN = np.array([0.0, np.pi]).reshape(2, 1, 1)
ELBOW_SIGN = np.array([1.0, -1.0]).reshape(2, 1)
FLIP_SIGN = np.array([1.0, -1.0])
FLIP_TURN = np.array([0.0, np.pi])


def spherical_wrist_ik(
    geometry: WristArmGeometry, flange2base: np.ndarray, reference: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """All 8 closed-form branches for many flange poses, joint limits ignored.

    Every quantity lives on the branch axes (n, shoulder, elbow, flip) it depends on
    (size 1 on the others) and broadcasting fans it out, so the cost is a fixed,
    small number of array operations whatever n is.

    Parameters
    ----------
    geometry : the arm's :class:`WristArmGeometry`.
    flange2base : (n, 4, 4) flange -> base (frame 0) poses.
    reference : (n, 6) or (6,) joints whose q4 (and waist angle, if the wrist centre
        is on the waist axis) is used at singularities.

    Returns
    -------
    joints : (n, 8, 6) radians, branch index = 4 * shoulder + 2 * elbow + flip;
        angles are not reduced to one turn (see :func:`wrap_into_limits`); finite.
    reachable : (n, 8) bool, False where the branch's equations have no real root.
    """
    n = flange2base.shape[0]
    a2, d3, forearm = geometry.upper_arm, geometry.shoulder_offset, geometry.forearm
    # Pose and reference entries as (n, 1, 1, 1): they broadcast over the branch axes.
    pose = flange2base.reshape(n, 1, 1, 1, 4, 4)
    rot = pose[..., :3, :3]
    centre = pose[..., :3, 3] - geometry.flange_offset * pose[..., :3, 2]
    px, py, z = centre[..., 0], centre[..., 1], centre[..., 2] - geometry.shoulder_height
    reference = np.asarray(reference, dtype=float).reshape(-1, 1, 1, 1, 6)

    # Waist: rho sin(q1 - phi) = d3; on the waist axis (rho = 0, then only reachable
    # if d3 = 0) phi is free and taken from the reference.
    rho = np.hypot(px, py)
    phi = np.where(rho < 1e-12, reference[..., 0], np.arctan2(py, px))
    sin_ratio = d3 / np.maximum(rho, 1e-12)
    waist_ok = np.abs(sin_ratio) <= 1.0 + REACH_TOLERANCE
    q1 = (
        phi
        + SHOULDER_TURN
        + SHOULDER_SIGN * np.arcsin(np.minimum(np.maximum(sin_ratio, -1.0), 1.0))
    )
    c1, s1 = np.cos(q1), np.sin(q1)  # (n, 2, 1, 1)
    r = px * c1 + py * s1

    # Elbow: law of cosines in the arm plane, gamma = q3 + elbow_angle.
    cos_gamma = (r * r + z * z - (a2 * a2 + forearm * forearm)) / (2.0 * a2 * forearm)
    elbow_ok = np.abs(cos_gamma) <= 1.0 + REACH_TOLERANCE
    cos_gamma = np.minimum(np.maximum(cos_gamma, -1.0), 1.0)  # = cos(gamma) of both elbows
    gamma = ELBOW_SIGN * np.arccos(cos_gamma)  # (n, 2, 2, 1)
    q3 = gamma - geometry.elbow_angle
    q2 = np.arctan2(z, r) - np.arctan2(forearm * np.sin(gamma), a2 + forearm * cos_gamma)
    c23, s23 = np.cos(q2 + q3), np.sin(q2 + q3)

    # Wrist: R36 = R03^T R06 with (from the DH table) the columns of R03
    # (c1 c23, s1 c23, s23), (-s1, c1, 0), (-c1 s23, -s1 s23, c23). Only R36's first
    # (x) and third (approach) columns are needed: both at once on a trailing axis.
    columns = rot[..., ::2]  # (n, 1, 1, 1, 3 rows, 2 columns) of R06: x6 and z6
    x, y, w = columns[..., 0, :], columns[..., 1, :], columns[..., 2, :]
    c1, s1, c23, s23 = c1[..., None], s1[..., None], c23[..., None], s23[..., None]
    along = c1 * x + s1 * y
    wrist_rot = (c23 * along + s23 * w, c1 * y - s1 * x, c23 * w - s23 * along)
    x6 = [row[..., 0] for row in wrist_rot]
    approach = [row[..., 1] for row in wrist_rot]
    sin_q5 = np.hypot(approach[0], approach[1])
    q4_up = np.where(
        sin_q5 < SINGULAR_SIN_Q5,
        reference[..., 3],
        np.arctan2(-approach[1], -approach[0]),
    )
    q5_up = np.arctan2(sin_q5, approach[2])
    # q6 from R56 = R35^T R36, exact whatever q4 was chosen; the columns of
    # R35 = Rz(q4) Rx(pi/2) Rz(q5) Rx(-pi/2) are (c4 c5, s4 c5, s5) and (-s4, c4, 0).
    # The flip (q4 + pi, -q5) negates c4, s4 and s5, hence both q6 terms: q6 + pi.
    c4, s4, c5, s5 = np.cos(q4_up), np.sin(q4_up), np.cos(q5_up), np.sin(q5_up)
    cos_q6 = c5 * (c4 * x6[0] + s4 * x6[1]) + s5 * x6[2]
    sin_q6 = c4 * x6[1] - s4 * x6[0]

    joints = np.empty((n, *BRANCH_SHAPE, 6))
    joints[..., 0] = q1
    joints[..., 1] = q2
    joints[..., 2] = q3
    joints[..., 3] = q4_up + FLIP_TURN
    joints[..., 4] = q5_up * FLIP_SIGN
    joints[..., 5] = np.arctan2(sin_q6, cos_q6) + FLIP_TURN
    reachable = np.empty((n, *BRANCH_SHAPE), dtype=bool)
    reachable[...] = waist_ok & elbow_ok
    return joints.reshape(n, N_BRANCHES, 6), reachable.reshape(n, N_BRANCHES)


class SphericalWristArm(RobotModel):
    """A 6R Puma-type arm with closed-form IK (see the module docstring).

    Parameters
    ----------
    name : robot name.
    table : standard DH table of the Puma shape; the last frame is the flange.
    joint_limits : (6, 2) radians.
    home : (6,) radians, preferred configuration (and q4 at wrist singularities).
    base2world : (4, 4) robot base (DH frame 0) -> world.
    shapes : collision primitives on links 0..6.
    """

    def __init__(self, name, table, joint_limits, home, base2world, shapes=()):
        self.geometry = WristArmGeometry.from_table(table)
        self.name = name
        self.table = table
        self.dof = 6
        self.joint_limits = np.asarray(joint_limits, dtype=float)
        self.home = np.asarray(home, dtype=float)
        self.base2world = base2world
        self.shapes = tuple(shapes)

    def link_frames(self, joints) -> np.ndarray:
        return dh_link_frames(self.table, self.base2world, joints)

    def joint_axes(self, joints) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # Standard DH: joint i turns about z of frame i - 1.
        link2world = self.link_frames(joints)
        return link2world, link2world[:, :-1, :3, 2], link2world[:, :-1, :3, 3]

    def ik_batch(self, flange2world, reference=None) -> tuple[np.ndarray, np.ndarray]:
        """All 8 branches for (n, 4, 4) flange poses; see :meth:`RobotModel.ik_batch`.

        ``reference`` ((6,) or (n, 6), default ``home``) supplies q4 at wrist
        singularities (q5 = 0), where q6 then absorbs the whole roll.
        """
        flange2world, _ = as_batch(flange2world, 2)
        flange2base = self.world2base @ flange2world
        reference = self.home if reference is None else reference
        joints, reachable = spherical_wrist_ik(self.geometry, flange2base, reference)
        joints, inside = wrap_into_limits(joints, self.joint_limits, self.home)
        return self.sort_solutions(joints, reachable & inside)

    def limit_excess(self, flange2world) -> np.ndarray:
        """See :meth:`RobotModel.limit_excess`: the least summed limit violation over
        the 8 closed-form branches that reach the pose."""
        flange2world, _ = as_batch(flange2world, 2)
        joints, reachable = spherical_wrist_ik(
            self.geometry, self.world2base @ flange2world, self.home
        )
        excess = np.where(reachable, limit_violation(joints, self.joint_limits), np.inf)
        return excess.min(axis=1)

    def reach_deficit(self, flange2world) -> np.ndarray:
        flange2world, _ = as_batch(flange2world, 2)
        flange2base = self.world2base @ flange2world
        return wrist_centre_deficit(self.geometry, wrist_centres(self.geometry, flange2base))
