"""Closed-form inverse kinematics of UR-type and spherical-wrist arms, detected
from the joint screws. The spherical-wrist (ortho-parallel) form is
:class:`WristGeometry` / :func:`wrist_ik`; the UR-type form follows.

The arm is described by its six revolute joint axes in the base frame at the zero
configuration (unit directions ``w_i``, points ``p_i``) and the flange pose ``M`` there
(product of exponentials: flange2base = e^(w1 q1) ... e^(w6 q6) M). It is UR-type when

- axes 2, 3 and 4 are parallel (direction ``n``; each may point either way),
- axis 1 is not parallel to ``n``, axes 5 and 6 intersect (at the wrist point ``c``),
- ``n . R(w5, q5) w6`` takes every value in [-1, 1] as q5 turns (UR: w5 _|_ n, w6 _|_ w5).

Nothing else (lengths, offsets, frame conventions) is assumed. The solution:

1. Rotations about axes parallel to ``n`` keep a point's ``n`` component, so with
   ``n(q1) = R(w1, q1) n``: ``n(q1) . (c - p1) = n . (c0 - p1)`` (2 roots of q1).
2. The axis-6 direction ``a6`` satisfies ``n(q1) . a6 = n . R(w5, q5) w6`` (2 roots).
3. ``R(w6, q6)^T R(w5, q5)^T n = M_R R^T n(q1)`` fixes q6 (``reference`` at q5 = 0).
4. ``R1^T R M_R^T R6^T R5^T`` is a rotation about ``n`` by ``theta = q2 + q3 + q4``
   (signs per axis direction); the wrist point then gives the axis-4 point and a
   planar two-link problem in the plane _|_ ``n`` (2 elbow roots).

Branch index = 4 * shoulder + 2 * wrist + elbow, 8 in all.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

N_BRANCHES = 8
PARALLEL_TOLERANCE = 1e-9
"""|w_i x n| below this: axes parallel (unit vectors)."""
INTERSECT_TOLERANCE = 1e-9
"""Axes 5 and 6 closer than this (m) intersect."""
REACH_TOLERANCE = 1e-10
"""Slack on the cosines of the shoulder and elbow equations for boundary poses."""
SINGULAR = 1e-12
"""Below this a free angle (shoulder on axis 1, wrist q5 = 0) is taken from the reference."""


def rotations(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotations by ``angle`` (...) rad about the unit ``axis`` (3,)."""
    cross = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    angle = np.asarray(angle)[..., None, None]
    return np.eye(3) + np.sin(angle) * cross + (1.0 - np.cos(angle)) * (cross @ cross)


def signed_angle(axis: np.ndarray, start: np.ndarray, end: np.ndarray) -> np.ndarray:
    """(...) angle (rad) of the rotation about unit ``axis`` (3,) taking the projection
    of ``start`` (..., 3) onto the plane _|_ axis toward that of ``end`` (..., 3)."""
    along_start, along_end = start @ axis, end @ axis
    cosine = np.einsum("...i,...i->...", start, end) - along_start * along_end
    return np.arctan2(np.cross(start, end) @ axis, cosine)


def solve_cos_sin(a, b, rhs, fallback) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Both roots of ``a cos q + b sin q = rhs`` (arrays broadcasting together).

    Returns roots (..., 2) (``fallback`` twice where ``hypot(a, b)`` vanishes), ok (...)
    bool (a real root exists within ``REACH_TOLERANCE``) and the gap (...) ``|rhs|`` lies
    beyond ``hypot(a, b)`` (0 where ok).
    """
    amplitude = np.hypot(a, b)
    degenerate = amplitude < SINGULAR
    ratio = rhs / np.where(degenerate, 1.0, amplitude)
    ok = np.where(degenerate, np.abs(rhs) < SINGULAR, np.abs(ratio) <= 1.0 + REACH_TOLERANCE)
    delta = np.arccos(np.clip(ratio, -1.0, 1.0))
    middle = np.where(degenerate, fallback, np.arctan2(b, a))
    delta = np.where(degenerate, 0.0, delta)
    roots = np.stack([middle + delta, middle - delta], axis=-1)
    return roots, ok, np.maximum(np.abs(rhs) - amplitude, 0.0)


def mat_vec(matrix: np.ndarray, vector: np.ndarray) -> np.ndarray:
    """(..., 3) products of (..., 3, 3) matrices and (..., 3) vectors."""
    return np.einsum("...ij,...j->...i", matrix, vector)


def planar_fields(
    axes: np.ndarray,
    points: np.ndarray,
    normal: np.ndarray,
    wrist: np.ndarray,
    fore_end: np.ndarray,
    flange2base: np.ndarray,
    n_parallel: int,
) -> dict[str, Any] | None:
    """The fields of a :class:`PlanarArm`, or None when a link of
    the planar chain p2 -> p3 -> ``fore_end`` has no length across ``normal``.

    ``n_parallel`` : how many axes from axis 2 on are parallel to ``normal`` (3 or 2).
    """
    upper, fore = points[2] - points[1], fore_end - points[2]
    upper, fore = upper - (upper @ normal) * normal, fore - (fore @ normal) * normal
    if min(np.linalg.norm(upper), np.linalg.norm(fore)) < 1e-6:
        return None
    rotation = np.asarray(flange2base, float)[:3, :3]
    return {
        "axes": axes,
        "points": points,
        "flange_rotation": rotation,
        "normal": normal,
        "signs": np.sign(axes[1 : 1 + n_parallel] @ normal),
        "wrist": wrist,
        "wrist_in_flange": rotation.T @ (wrist - flange2base[:3, 3]),
        "shoulder_offset": float(normal @ (wrist - points[0])),
        "upper": upper,
        "fore": fore,
    }


def shoulder(
    geometry: PlanarArm, flange2base: np.ndarray, reference: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Step 1 of both closed forms: the wrist point c of (n, 4, 4) poses and the two q1
    roots of ``n(q1) . (c - p1) = offset`` with ``n(q1) = R(w1, q1) n``.

    Returns arm (n, 3) = c - p1, q1 (n, 2) (``reference[:, 0]`` where c is on axis 1),
    ok (n,) and gap (n,) m as :func:`solve_cos_sin`.
    """
    w1, normal = geometry.axes[0], geometry.normal
    wrist = flange2base[:, :3, 3] + mat_vec(flange2base[:, :3, :3], geometry.wrist_in_flange)
    along = (w1 @ normal) * w1
    perp, side = normal - along, np.cross(w1, normal)
    arm = wrist - geometry.points[0]
    rhs = geometry.shoulder_offset - arm @ along
    q1, ok, gap = solve_cos_sin(arm @ perp, arm @ side, rhs, reference[:, 0])
    return arm, q1, ok, gap


def planar_two_link(
    geometry: PlanarArm, target: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Both elbows of the planar two-link chain ``upper``, ``fore`` from p2 to the
    in-plane (_|_ n) part of ``target`` (..., 3), base frame rotated back by q1.

    Returns turn2, turn3 (..., 2) the signed turns (s2 q2, s3 q3) about n, elbow ok
    (...) and the gap (...) m the target lies outside the reachable annulus (<= 0 inside).
    """
    normal, upper, fore = geometry.normal, geometry.upper, geometry.fore
    reach = target - geometry.points[1]
    reach = reach - (reach @ normal)[..., None] * normal
    length2, length3 = np.linalg.norm(upper), np.linalg.norm(fore)
    distance = np.linalg.norm(reach, axis=-1)
    cos_elbow = (distance**2 - length2**2 - length3**2) / (2.0 * length2 * length3)
    elbow_ok = np.abs(cos_elbow) <= 1.0 + REACH_TOLERANCE
    elbow_gap = np.maximum(distance - (length2 + length3), abs(length2 - length3) - distance)
    bend = np.arccos(np.clip(cos_elbow, -1.0, 1.0))[..., None] * np.array([1.0, -1.0])
    turn3 = bend - signed_angle(normal, upper, fore)
    folded = upper + mat_vec(rotations(normal, turn3), fore)
    turn2 = signed_angle(normal, folded, reach[..., None, :])
    return turn2, turn3, elbow_ok, elbow_gap


@dataclass(frozen=True)
class PlanarArm:
    """What both closed forms need, from the zero-configuration screws: an arm whose
    axis 2 and the next one or two are parallel (a planar chain), turned by axis 1.

    Attributes
    ----------
    axes : (6, 3) unit joint axes (base frame); points : (6, 3) a point on each (m).
    flange_rotation : (3, 3) flange -> base rotation at zero joints.
    normal : (3,) the direction ``n`` of the parallel axes; signs : ``w_i . n`` for
        each of them (i = 2..4 UR-type, 2..3 spherical wrist).
    wrist : (3,) the wrist point at zero joints (base, m): where axes 5 and 6 meet
        (UR-type) or the wrist centre (spherical wrist).
    wrist_in_flange : (3,) the same point in the flange frame (m).
    shoulder_offset : ``n . (wrist - p1)`` (m).
    upper, fore : (3,) the in-plane (_|_ n) vectors p3 - p2 and p4 - p3 (UR-type) or
        wrist - p3 (spherical wrist) (m).
    """

    axes: np.ndarray
    points: np.ndarray
    flange_rotation: np.ndarray
    normal: np.ndarray
    signs: np.ndarray
    wrist: np.ndarray
    wrist_in_flange: np.ndarray
    shoulder_offset: float
    upper: np.ndarray
    fore: np.ndarray


@dataclass(frozen=True)
class UrGeometry(PlanarArm):
    """The UR-type arm (module docstring): axes 2-4 parallel, 5 and 6 meeting."""

    @classmethod
    def detect(
        cls, axes: np.ndarray, points: np.ndarray, flange2base: np.ndarray
    ) -> UrGeometry | None:
        """The geometry if the arm is UR-type (module docstring), else None.

        Parameters
        ----------
        axes, points : (6, 3) joint axes and points on them, base frame, zero joints.
        flange2base : (4, 4) flange pose at zero joints.
        """
        axes, points = np.asarray(axes, float), np.asarray(points, float)
        if axes.shape != (6, 3):
            return None
        normal = axes[1]
        if any(np.linalg.norm(np.cross(axes[i], normal)) > PARALLEL_TOLERANCE for i in (2, 3)):
            return None
        if np.linalg.norm(np.cross(axes[0], normal)) < 0.1:
            return None
        cross = np.cross(axes[4], axes[5])
        cross_norm = np.linalg.norm(cross)
        gap = points[5] - points[4]
        if cross_norm < 0.1 or abs(gap @ cross) / cross_norm > INTERSECT_TOLERANCE:
            return None
        wrist = points[4] + (np.cross(gap, axes[5]) @ cross) / cross_norm**2 * axes[4]
        w5, w6 = axes[4], axes[5]
        amplitude = np.hypot(normal @ (w6 - (w5 @ w6) * w5), normal @ np.cross(w5, w6))
        if abs(amplitude - 1.0) > 1e-9 or abs((w5 @ w6) * (normal @ w5)) > 1e-9:
            return None
        fields = planar_fields(axes, points, normal, wrist, points[3], flange2base, 3)
        return None if fields is None else cls(**fields)


def ur_ik(
    geometry: UrGeometry, flange2base: np.ndarray, reference: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All 8 closed-form branches for many flange poses, joint limits ignored.

    Parameters
    ----------
    geometry : the arm's :class:`UrGeometry`.
    flange2base : (n, 4, 4) flange -> base poses.
    reference : (n, 6) or (6,) joints whose q1 (wrist point on axis 1) and q6 (q5 = 0)
        are used at singularities.

    Returns
    -------
    joints : (n, 8, 6) radians, branch = 4 * shoulder + 2 * wrist + elbow; not reduced
        to one turn (see :func:`~viewplan.robots.base.wrap_into_limits`); finite.
    reachable : (n, 8) bool, False where the branch's equations have no real root.
    gap : (n, 8) metres the shoulder and elbow equations miss by (0 where reachable).
    """
    g = geometry
    n = len(flange2base)
    reference = np.broadcast_to(np.asarray(reference, dtype=float), (n, 6))
    w1, w5, w6, normal = g.axes[0], g.axes[4], g.axes[5], g.normal
    rot = flange2base[:, :3, :3]

    # 1. Shoulder: n(q1) . (c - p1) = offset, n(q1) = R(w1, q1) n.
    arm, q1, shoulder_ok, shoulder_gap = shoulder(g, flange2base, reference)
    rot1 = rotations(w1, q1)  # (n, 2, 3, 3)
    normal1 = mat_vec(rot1, normal)  # (n, 2, 3)

    # 2. Wrist: n(q1) . a6 = n . R(w5, q5) w6.
    axis6 = mat_vec(rot @ g.flange_rotation.T, w6)  # (n, 3)
    cos5, sin5 = normal @ (w6 - (w5 @ w6) * w5), normal @ np.cross(w5, w6)
    rhs = np.einsum("nbi,ni->nb", normal1, axis6) - (w5 @ w6) * (normal @ w5)
    q5, _, _ = solve_cos_sin(cos5, sin5, rhs, 0.0)  # (n, 2, 2); always solvable
    rot5 = rotations(w5, q5)  # (n, 2, 2, 3, 3)

    # 3. q6: R6^T (R5^T n) = M_R R^T n(q1).
    start = mat_vec(np.swapaxes(rot5, -1, -2), normal)  # (n, 2, 2, 3)
    end = mat_vec((g.flange_rotation @ np.swapaxes(rot, 1, 2))[:, None], normal1)[:, :, None]
    free = np.linalg.norm(np.cross(start, w6), axis=-1) < SINGULAR
    q6 = np.where(free, reference[:, 5, None, None], -signed_angle(w6, start, end))
    rot6 = rotations(w6, q6)

    # 4. theta = s2 q2 + s3 q3 + s4 q4 from R234 = R1^T R M_R^T R6^T R5^T.
    rest = (np.swapaxes(rot1, -1, -2) @ (rot @ g.flange_rotation.T)[:, None])[:, :, None]
    rot234 = rest @ np.swapaxes(rot6, -1, -2) @ np.swapaxes(rot5, -1, -2)  # (n, 2, 2, 3, 3)
    probe = g.upper / np.linalg.norm(g.upper)
    theta = signed_angle(normal, probe, mat_vec(rot234, probe))

    # Planar two-link: axis-4 point p4' = c' - R234 (c0 - p4) with c' = R1^T (c - p1) + p1.
    wrist1 = mat_vec(np.swapaxes(rot1, -1, -2), arm[:, None]) + g.points[0]  # (n, 2, 3)
    point4 = wrist1[:, :, None] - mat_vec(rot234, g.wrist - g.points[3])  # (n, 2, 2, 3)
    turn2, turn3, elbow_ok, elbow_gap = planar_two_link(g, point4)  # s2 q2, s3 q3 (n, 2, 2, 2)
    turn4 = theta[..., None] - turn2 - turn3

    joints = np.empty((n, 2, 2, 2, 6))
    joints[..., 0] = q1[:, :, None, None]
    joints[..., 1] = g.signs[0] * turn2
    joints[..., 2] = g.signs[1] * turn3
    joints[..., 3] = g.signs[2] * turn4
    joints[..., 4] = q5[..., None]
    joints[..., 5] = q6[..., None]
    reachable = shoulder_ok[:, None, None, None] & elbow_ok[..., None]
    gap = shoulder_gap[:, None, None, None] + np.maximum(elbow_gap, 0.0)[..., None]
    shape = (n, N_BRANCHES)
    return (
        joints.reshape(n, N_BRANCHES, 6),
        np.broadcast_to(reachable, (n, 2, 2, 2)).reshape(shape),
        np.where(reachable, 0.0, np.broadcast_to(gap, (n, 2, 2, 2))).reshape(shape),
    )


def line_meeting(point_a, axis_a, point_b, axis_b) -> np.ndarray | None:
    """The point (3,) where two lines meet (within ``INTERSECT_TOLERANCE``), else None
    (also for near-parallel lines)."""
    cross = np.cross(axis_a, axis_b)
    cross_norm = np.linalg.norm(cross)
    gap = point_b - point_a
    if cross_norm < 0.1 or abs(gap @ cross) / cross_norm > INTERSECT_TOLERANCE:
        return None
    return point_a + (np.cross(gap, axis_b) @ cross) / cross_norm**2 * axis_a


@dataclass(frozen=True)
class WristGeometry(PlanarArm):
    """The spherical-wrist (ortho-parallel, e.g. ABB IRB 2400) arm: axes 2 and 3
    parallel (direction ``normal``), axis 1 not parallel to them, axes 4, 5 and 6
    meeting at one point (the wrist centre)."""

    @classmethod
    def detect(
        cls, axes: np.ndarray, points: np.ndarray, flange2base: np.ndarray
    ) -> WristGeometry | None:
        """The geometry if the arm has this shape, else None (see :meth:`UrGeometry.detect`)."""
        axes, points = np.asarray(axes, float), np.asarray(points, float)
        if axes.shape != (6, 3):
            return None
        normal = axes[1]
        if np.linalg.norm(np.cross(axes[2], normal)) > PARALLEL_TOLERANCE:
            return None
        if np.linalg.norm(np.cross(axes[0], normal)) < 0.1:
            return None
        wrist = line_meeting(points[3], axes[3], points[4], axes[4])
        other = line_meeting(points[4], axes[4], points[5], axes[5])
        if wrist is None or other is None or np.linalg.norm(wrist - other) > INTERSECT_TOLERANCE:
            return None
        w4, w6 = axes[3], axes[5]
        if np.hypot(w4 @ (w6 - (axes[4] @ w6) * axes[4]), w4 @ np.cross(axes[4], w6)) < 0.1:
            return None
        fields = planar_fields(axes, points, normal, wrist, wrist, flange2base, 2)
        return None if fields is None else cls(**fields)


def wrist_ik(
    geometry: WristGeometry, flange2base: np.ndarray, reference: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All 8 branches of a spherical-wrist arm (:class:`WristGeometry`); as :func:`ur_ik`.

    The wrist centre c depends on q1..q3 only: q1 from ``n(q1) . (c - p1) = offset``,
    q2, q3 from the planar two-link problem of c in the plane _|_ n; then
    ``R4 R5 R6 = Q = (R1 R2 R3)^T R M_R^T``: q5 from ``w4 . Q w6 = w4 . R5 w6``, q4 and
    q6 as the turns about w4 and w6 that finish it (q4 from ``reference`` at q5
    singularities). Branch = 4 * shoulder + 2 * elbow + wrist.
    """
    g = geometry
    n = len(flange2base)
    reference = np.broadcast_to(np.asarray(reference, dtype=float), (n, 6))
    w1, w4, w5, w6, normal = g.axes[0], g.axes[3], g.axes[4], g.axes[5], g.normal
    rot = flange2base[:, :3, :3]
    arm, q1, shoulder_ok, shoulder_gap = shoulder(g, flange2base, reference)
    rot1 = rotations(w1, q1)
    wrist1 = mat_vec(np.swapaxes(rot1, -1, -2), arm[:, None]) + g.points[0]  # (n, 2, 3)
    turn2, turn3, elbow_ok, elbow_gap = planar_two_link(g, wrist1)  # s2 q2, s3 q3 (n, 2, 2)
    rot123 = rot1[:, :, None] @ rotations(normal, turn2 + turn3)  # (n, 2, 2, 3, 3)
    target = (rot @ g.flange_rotation.T)[:, None, None]
    wrist_rot = np.swapaxes(rot123, -1, -2) @ target  # Q, (n, 2, 2, 3, 3)
    q_w6 = mat_vec(wrist_rot, w6)  # Q w6
    cos5, sin5 = w4 @ (w6 - (w5 @ w6) * w5), w4 @ np.cross(w5, w6)
    q5, _, _ = solve_cos_sin(cos5, sin5, q_w6 @ w4 - (w5 @ w6) * (w4 @ w5), 0.0)  # (n, 2, 2, 2)
    rot5 = rotations(w5, q5)
    turned6 = mat_vec(rot5, w6)  # R5 w6
    free = np.linalg.norm(np.cross(turned6, w4), axis=-1) < SINGULAR
    q4 = np.where(
        free, reference[:, 3, None, None, None], signed_angle(w4, turned6, q_w6[..., None, :])
    )
    rot4 = rotations(w4, q4)
    rest = np.swapaxes(rot4 @ rot5, -1, -2) @ wrist_rot[..., None, :, :]  # R6
    probe = np.cross(w6, w5)
    probe = probe / np.linalg.norm(probe)
    q6 = signed_angle(w6, probe, mat_vec(rest, probe))

    joints = np.empty((n, 2, 2, 2, 6))
    joints[..., 0] = q1[:, :, None, None]
    joints[..., 1] = g.signs[0] * turn2[..., None]
    joints[..., 2] = g.signs[1] * turn3[..., None]
    joints[..., 3] = q4
    joints[..., 4] = q5
    joints[..., 5] = q6
    reachable = (shoulder_ok[:, None] & elbow_ok)[:, :, None, None]  # (n, shoulder)
    reachable = np.broadcast_to(reachable, (n, 2, 2, 2))
    gap = (shoulder_gap[:, None] + np.maximum(elbow_gap, 0.0))[:, :, None, None]
    gap = np.broadcast_to(gap, (n, 2, 2, 2))
    shape = (n, N_BRANCHES)
    return (
        joints.reshape(n, N_BRANCHES, 6),
        reachable.reshape(shape),
        np.where(reachable, 0.0, gap).reshape(shape),
    )


ClosedForm = UrGeometry | WristGeometry


def detect_closed_form(
    axes: np.ndarray, points: np.ndarray, flange2base: np.ndarray
) -> ClosedForm | None:
    """The first closed form (UR-type, then spherical wrist) the arm's zero-joint
    screws (6, 3) and flange pose (4, 4) fit, or None."""
    return UrGeometry.detect(axes, points, flange2base) or WristGeometry.detect(
        axes, points, flange2base
    )


def closed_form_ik(
    geometry: ClosedForm, flange2base: np.ndarray, reference: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`ur_ik` or :func:`wrist_ik`, whichever fits ``geometry``."""
    if isinstance(geometry, UrGeometry):
        return ur_ik(geometry, flange2base, reference)
    return wrist_ik(geometry, flange2base, reference)
