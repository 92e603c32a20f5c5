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

import numpy as np

from viewplan.errors import ViewplanValueError
from viewplan.geometry.transforms import invert
from viewplan.robots.base import RobotModel, as_batch, wrap_into_limits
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


def shell_radii(table: DHTable) -> tuple[float, float]:
    """Inner and outer radius (m) of the wrist-centre shell about the shoulder point."""
    forearm = np.hypot(table.a[2], table.d[3])
    offset_sq = table.d[2] ** 2
    inner = np.sqrt(offset_sq + (table.a[1] - forearm) ** 2)
    outer = np.sqrt(offset_sq + (table.a[1] + forearm) ** 2)
    return float(inner), float(outer)


def wrist_centres(table: DHTable, flange2base: np.ndarray) -> np.ndarray:
    """Wrist centre positions (n, 3) in the base frame for flange poses (n, 4, 4)."""
    return flange2base[:, :3, 3] - table.d[5] * flange2base[:, :3, 2]


def wrist_centre_deficit(table: DHTable, centres: np.ndarray) -> np.ndarray:
    """Euclidean distance (m) from wrist centres (n, 3) to the reachable set.

    The set is rotationally symmetric about the waist axis, so the distance is
    measured in the (rho, z) half-plane: the nearest point is a radial projection
    onto a shell sphere, the horizontal foot on the cylinder ``rho = |d3|``, or one
    of the corners where they meet; each candidate counts only if it lies in the set.
    """
    inner, outer = shell_radii(table)
    offset = abs(table.d[2])
    rho = np.hypot(centres[:, 0], centres[:, 1])
    z = centres[:, 2] - table.d[0]
    radius = np.hypot(rho, z)
    inside = (radius >= inner) & (radius <= outer) & (rho >= offset)
    best = np.full(len(centres), np.inf)
    safe_radius = np.where(radius > 0.0, radius, 1.0)
    for shell in (inner, outer):
        scale = shell / safe_radius
        ok = (radius > 0.0) & (rho * scale >= offset)
        best = np.where(ok, np.minimum(best, np.abs(radius - shell)), best)
    foot_radius_sq = offset**2 + z**2
    foot_ok = (foot_radius_sq >= inner**2) & (foot_radius_sq <= outer**2)
    best = np.where(foot_ok, np.minimum(best, np.abs(offset - rho)), best)
    for shell in (inner, outer):
        corner_z = np.sqrt(shell**2 - offset**2)
        for sign in (1.0, -1.0):
            best = np.minimum(best, np.hypot(rho - offset, z - sign * corner_z))
    return np.where(inside, 0.0, best)


def spherical_wrist_ik(
    table: DHTable, flange2base: np.ndarray, reference: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """All 8 closed-form branches for many flange poses, joint limits ignored.

    Parameters
    ----------
    table : a table accepted by :func:`check_spherical_wrist_table`.
    flange2base : (n, 4, 4) flange -> base (frame 0) poses.
    reference : (n, 6) or (6,) joints whose q4 (and waist angle, if the wrist centre
        is on the waist axis with d3 = 0) is used at singularities.

    Returns
    -------
    joints : (n, 8, 6) radians, branch index = 4 * shoulder + 2 * elbow + flip;
        angles are not reduced to one turn (see :func:`wrap_into_limits`); finite.
    reachable : (n, 8) bool, False where the branch's equations have no real root.
    """
    n = flange2base.shape[0]
    reference = np.broadcast_to(reference, (n, 6))
    d1, a2, a3, d3, d4 = table.d[0], table.a[1], table.a[2], table.d[2], table.d[3]
    centre = wrist_centres(table, flange2base)
    px, py, z = centre[:, 0], centre[:, 1], centre[:, 2] - d1

    # Waist: rho sin(q1 - phi) = d3.
    rho = np.hypot(px, py)
    on_axis = rho < 1e-12
    phi = np.where(on_axis, reference[:, 0], np.arctan2(py, px))
    sin_ratio = np.where(on_axis, 0.0, d3 / np.where(on_axis, 1.0, rho))
    waist_ok = (np.abs(sin_ratio) <= 1.0 + REACH_TOLERANCE) & ~(on_axis & (abs(d3) > 0))
    lean = np.arcsin(np.clip(sin_ratio, -1.0, 1.0))
    q1 = np.stack([phi + lean, phi + np.pi - lean], axis=1)  # (n, 2)
    r = px[:, None] * np.cos(q1) + py[:, None] * np.sin(q1)

    # Elbow: law of cosines in the arm plane, gamma = q3 + beta.
    forearm = np.hypot(a3, d4)
    beta = np.arctan2(d4, a3)
    cos_gamma = (r**2 + z[:, None] ** 2 - a2**2 - forearm**2) / (2.0 * a2 * forearm)
    elbow_ok = np.abs(cos_gamma) <= 1.0 + REACH_TOLERANCE
    gamma_abs = np.arccos(np.clip(cos_gamma, -1.0, 1.0))
    gamma = np.stack([gamma_abs, -gamma_abs], axis=2)  # (n, 2 shoulder, 2 elbow)
    q3 = gamma - beta
    q2 = np.arctan2(z[:, None, None], r[..., None]) - np.arctan2(
        forearm * np.sin(gamma), a2 + forearm * np.cos(gamma)
    )
    q1 = np.broadcast_to(q1[..., None], q2.shape)

    # Wrist: R36 = R03^T R06 from the 4 arm solutions, with (from the DH table)
    # R03 = [[c1 c23, -s1, -c1 s23], [s1 c23, c1, -s1 s23], [s23, 0, c23]].
    c1, s1 = np.cos(q1), np.sin(q1)
    c23, s23 = np.cos(q2 + q3), np.sin(q2 + q3)
    zero = np.zeros_like(c1)
    link3_rot = np.stack(
        [c1 * c23, -s1, -c1 * s23, s1 * c23, c1, -s1 * s23, s23, zero, c23], axis=-1
    ).reshape(n * 4, 3, 3)
    flange_rot = np.repeat(flange2base[:, :3, :3], 4, axis=0)
    wrist_rot = np.swapaxes(link3_rot, 1, 2) @ flange_rot  # R36, (4n, 3, 3)
    approach = wrist_rot[:, :, 2]
    sin_q5 = np.hypot(approach[:, 0], approach[:, 1])
    singular = sin_q5 < SINGULAR_SIN_Q5
    ref_q4 = np.repeat(reference[:, 3], 4)
    q4_up = np.where(singular, ref_q4, np.arctan2(-approach[:, 1], -approach[:, 0]))
    q5_up = np.arctan2(sin_q5, approach[:, 2])
    q4 = np.stack([q4_up, q4_up + np.pi], axis=1)  # (4n, 2 flip)
    q5 = np.stack([q5_up, -q5_up], axis=1)
    # q6 from R56 = R35^T R36, exact whatever q4 was chosen; the columns of
    # R35 = Rz(q4) Rx(pi/2) Rz(q5) Rx(-pi/2) are (c4 c5, s4 c5, s5) and (-s4, c4, 0).
    c4, s4, c5, s5 = np.cos(q4), np.sin(q4), np.cos(q5), np.sin(q5)
    x6 = wrist_rot[:, None, :, 0]  # first column of R36
    cos_q6 = c4 * c5 * x6[..., 0] + s4 * c5 * x6[..., 1] + s5 * x6[..., 2]
    sin_q6 = -s4 * x6[..., 0] + c4 * x6[..., 1]
    q6 = np.arctan2(sin_q6, cos_q6)

    arm = np.stack([q1, q2, q3], axis=-1).reshape(n * 4, 1, 3)
    arm_rep = np.broadcast_to(arm, (n * 4, 2, 3))
    joints = np.concatenate([arm_rep, np.stack([q4, q5, q6], axis=-1)], axis=-1)
    joints = joints.reshape(n, N_BRANCHES, 6)
    reachable = np.broadcast_to(waist_ok[:, None, None] & elbow_ok[..., None], (n, 2, 2))
    reachable = reachable.reshape(n, 4)
    return joints, np.repeat(reachable, 2, axis=1)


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
        check_spherical_wrist_table(table)
        self.name = name
        self.table = table
        self.dof = 6
        self.joint_limits = np.asarray(joint_limits, dtype=float)
        self.home = np.asarray(home, dtype=float)
        self.base2world = np.asarray(base2world, dtype=float)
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
        flange2base = invert(self.base2world) @ flange2world
        reference = self.home if reference is None else np.asarray(reference, dtype=float)
        joints, reachable = spherical_wrist_ik(self.table, flange2base, reference)
        joints, inside = wrap_into_limits(joints, self.joint_limits, self.home)
        return self.sort_solutions(joints, reachable & inside)

    def reach_deficit(self, flange2world) -> np.ndarray:
        flange2world, _ = as_batch(flange2world, 2)
        flange2base = invert(self.base2world) @ flange2world
        return wrist_centre_deficit(self.table, wrist_centres(self.table, flange2base))
