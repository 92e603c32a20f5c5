"""Compiled (numba) closed-form IK of UR-type and spherical-wrist arms.

The solvers of :mod:`viewplan.robots.analytic` (its docstrings give the steps and the
branch order), written pose by pose and branch by branch in scalar code: a pose costs
microseconds instead of a hundred small numpy calls. Geometry arguments are the
fields of :class:`viewplan.robots.analytic.PlanarArm` in their order.
:func:`settle_branches` wraps, checks and sorts any closed form's branches.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numpy as np
from numba import njit

Array = np.ndarray[Any, Any]
_F = TypeVar("_F", bound=Callable[..., Any])

REACH_TOLERANCE = 1e-10
"""Slack on the cosines of the shoulder and elbow equations for boundary poses."""
SINGULAR = 1e-12
"""Below this a free angle (shoulder on axis 1, wrist q5 = 0) is taken from the reference."""


def _compiled(function: _F) -> _F:
    """``numba.njit(cache=True)``, typed for mypy (numba ships no type hints)."""
    return cast(_F, njit(cache=True)(function))


@_compiled
def dot(a: Array, b: Array) -> float:
    """a . b for (3,) vectors."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@_compiled
def mv(matrix: Array, vector: Array) -> Array:
    """(3, 3) matrix times (3,) vector."""
    out = np.empty(3)
    for i in range(3):
        out[i] = matrix[i, 0] * vector[0] + matrix[i, 1] * vector[1] + matrix[i, 2] * vector[2]
    return out


@_compiled
def mm(a: Array, b: Array) -> Array:
    """(3, 3) product a b."""
    out = np.empty((3, 3))
    for i in range(3):
        for k in range(3):
            out[i, k] = a[i, 0] * b[0, k] + a[i, 1] * b[1, k] + a[i, 2] * b[2, k]
    return out


@_compiled
def tr(matrix: Array) -> Array:
    """(3, 3) transpose (a contiguous copy)."""
    return np.ascontiguousarray(matrix.T)


@_compiled
def rotation(axis: Array, angle: float) -> Array:
    """(3, 3) rotation by ``angle`` rad about the unit ``axis`` (3,) (Rodrigues)."""
    x, y, z = axis[0], axis[1], axis[2]
    c, s = math.cos(angle), math.sin(angle)
    t = 1.0 - c
    out = np.empty((3, 3))
    out[0, 0], out[0, 1], out[0, 2] = c + x * x * t, x * y * t - z * s, x * z * t + y * s
    out[1, 0], out[1, 1], out[1, 2] = y * x * t + z * s, c + y * y * t, y * z * t - x * s
    out[2, 0], out[2, 1], out[2, 2] = z * x * t - y * s, z * y * t + x * s, c + z * z * t
    return out


@_compiled
def cross(a: Array, b: Array) -> Array:
    """a x b for (3,) vectors."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


@_compiled
def signed_angle(axis: Array, start: Array, end: Array) -> float:
    """Angle (rad) of the turn about unit ``axis`` taking the projection of ``start``
    onto the plane _|_ axis toward that of ``end`` (all (3,))."""
    cosine = dot(start, end) - dot(start, axis) * dot(end, axis)
    return math.atan2(dot(cross(start, end), axis), cosine)


@_compiled
def solve_cos_sin(a: float, b: float, rhs: float, fallback: float) -> tuple[Array, bool, float]:
    """Both roots (2,) of ``a cos q + b sin q = rhs`` (``fallback`` twice where
    ``hypot(a, b)`` vanishes), whether a real root exists (within ``REACH_TOLERANCE``)
    and the gap ``|rhs| - hypot(a, b)`` (>= 0)."""
    amplitude = math.hypot(a, b)
    gap = max(abs(rhs) - amplitude, 0.0)
    if amplitude < SINGULAR:
        return np.array([fallback, fallback]), abs(rhs) < SINGULAR, gap
    ratio = rhs / amplitude
    delta = math.acos(min(max(ratio, -1.0), 1.0))
    middle = math.atan2(b, a)
    return np.array([middle + delta, middle - delta]), abs(ratio) <= 1.0 + REACH_TOLERANCE, gap


@_compiled
def shoulder(
    axes: Array, points: Array, normal: Array, wrist_in_flange: Array, offset: float,
    flange2base: Array, reference: float,
) -> tuple[Array, Array, bool, float]:  # fmt: skip
    """The wrist point's arm vector c - p1 (3,) of a (4, 4) pose and the two q1 roots
    (2,) of ``n(q1) . (c - p1) = offset``; ok and gap as :func:`solve_cos_sin`."""
    w1 = axes[0]
    wrist = flange2base[:3, 3] + mv(flange2base[:3, :3], wrist_in_flange)
    along = dot(w1, normal) * w1
    arm = wrist - points[0]
    q1, ok, gap = solve_cos_sin(
        dot(arm, normal - along), dot(arm, cross(w1, normal)), offset - dot(arm, along), reference
    )
    return arm, q1, ok, gap


@_compiled
def planar_two_link(
    points: Array, normal: Array, upper: Array, fore: Array, target: Array
) -> tuple[Array, Array, bool, float]:
    """Both elbows of the planar chain ``upper``, ``fore`` from p2 to the in-plane part
    of ``target`` (3,): turn2, turn3 (2,) (s2 q2, s3 q3), elbow ok, gap (m, <= 0 inside)."""
    reach = target - points[1]
    reach = reach - dot(reach, normal) * normal
    length2, length3 = math.sqrt(dot(upper, upper)), math.sqrt(dot(fore, fore))
    distance = math.sqrt(dot(reach, reach))
    cos_elbow = (distance**2 - length2**2 - length3**2) / (2.0 * length2 * length3)
    ok = abs(cos_elbow) <= 1.0 + REACH_TOLERANCE
    gap = max(distance - (length2 + length3), abs(length2 - length3) - distance)
    bend = math.acos(min(max(cos_elbow, -1.0), 1.0))
    offset = signed_angle(normal, upper, fore)
    turn2, turn3 = np.empty(2), np.empty(2)
    for elbow in range(2):
        turn3[elbow] = (bend if elbow == 0 else -bend) - offset
        folded = upper + mv(rotation(normal, turn3[elbow]), fore)
        turn2[elbow] = signed_angle(normal, folded, reach)
    return turn2, turn3, ok, gap


@_compiled
def ur_ik(
    axes: Array, points: Array, flange_rotation: Array, normal: Array, signs: Array,
    wrist: Array, wrist_in_flange: Array, shoulder_offset: float, upper: Array,
    fore: Array, flange2base: Array, reference: Array,
) -> tuple[Array, Array, Array]:  # fmt: skip
    """:func:`viewplan.robots.analytic.ur_ik` for (n, 4, 4) poses, (n, 6) references."""
    n = len(flange2base)
    joints = np.empty((n, 8, 6))
    reachable = np.zeros((n, 8), dtype=np.bool_)
    gaps = np.zeros((n, 8))
    w1, w5, w6 = axes[0], axes[4], axes[5]
    cos5, sin5 = dot(normal, w6 - dot(w5, w6) * w5), dot(normal, cross(w5, w6))
    probe = upper / math.sqrt(dot(upper, upper))
    for i in range(n):
        pose = flange2base[i]
        rot = np.ascontiguousarray(pose[:3, :3])
        arm, q1, shoulder_ok, shoulder_gap = shoulder(
            axes, points, normal, wrist_in_flange, shoulder_offset, pose, reference[i, 0]
        )
        target = mm(rot, tr(flange_rotation))  # flange rotation relative to zero joints
        axis6 = mv(target, w6)
        for s in range(2):
            rot1 = rotation(w1, q1[s])
            normal1 = mv(rot1, normal)
            q5, _, _ = solve_cos_sin(
                cos5, sin5, dot(normal1, axis6) - dot(w5, w6) * dot(normal, w5), 0.0
            )
            end = mv(flange_rotation, mv(tr(rot), normal1))
            rest = mm(tr(rot1), target)
            wrist1 = mv(tr(rot1), arm) + points[0]
            for w in range(2):
                rot5 = rotation(w5, q5[w])
                start = mv(tr(rot5), normal)
                free = math.sqrt(dot(cross(start, w6), cross(start, w6))) < SINGULAR
                q6 = reference[i, 5] if free else -signed_angle(w6, start, end)
                rot234 = mm(mm(rest, tr(rotation(w6, q6))), tr(rot5))
                theta = signed_angle(normal, probe, mv(rot234, probe))
                point4 = wrist1 - mv(rot234, wrist - points[3])
                turn2, turn3, elbow_ok, elbow_gap = planar_two_link(
                    points, normal, upper, fore, point4
                )
                for e in range(2):
                    b = 4 * s + 2 * w + e
                    joints[i, b, 0] = q1[s]
                    joints[i, b, 1] = signs[0] * turn2[e]
                    joints[i, b, 2] = signs[1] * turn3[e]
                    joints[i, b, 3] = signs[2] * (theta - turn2[e] - turn3[e])
                    joints[i, b, 4] = q5[w]
                    joints[i, b, 5] = q6
                    reachable[i, b] = shoulder_ok and elbow_ok
                    if not reachable[i, b]:
                        gaps[i, b] = shoulder_gap + max(elbow_gap, 0.0)
    return joints, reachable, gaps


@_compiled
def wrist_ik(
    axes: Array, points: Array, flange_rotation: Array, normal: Array, signs: Array,
    wrist: Array, wrist_in_flange: Array, shoulder_offset: float, upper: Array,
    fore: Array, flange2base: Array, reference: Array,
) -> tuple[Array, Array, Array]:  # fmt: skip
    """:func:`viewplan.robots.analytic.wrist_ik` for (n, 4, 4) poses, (n, 6) references."""
    n = len(flange2base)
    joints = np.empty((n, 8, 6))
    reachable = np.zeros((n, 8), dtype=np.bool_)
    gaps = np.zeros((n, 8))
    w1, w4, w5, w6 = axes[0], axes[3], axes[4], axes[5]
    cos5, sin5 = dot(w4, w6 - dot(w5, w6) * w5), dot(w4, cross(w5, w6))
    probe = cross(w6, w5)
    probe = probe / math.sqrt(dot(probe, probe))
    for i in range(n):
        pose = flange2base[i]
        rot = np.ascontiguousarray(pose[:3, :3])
        arm, q1, shoulder_ok, shoulder_gap = shoulder(
            axes, points, normal, wrist_in_flange, shoulder_offset, pose, reference[i, 0]
        )
        target = mm(rot, tr(flange_rotation))
        for s in range(2):
            rot1 = rotation(w1, q1[s])
            turn2, turn3, elbow_ok, elbow_gap = planar_two_link(
                points, normal, upper, fore, mv(tr(rot1), arm) + points[0]
            )
            for e in range(2):
                wrist_rot = mm(tr(mm(rot1, rotation(normal, turn2[e] + turn3[e]))), target)  # Q
                q_w6 = mv(wrist_rot, w6)
                q5, _, _ = solve_cos_sin(cos5, sin5, dot(q_w6, w4) - dot(w5, w6) * dot(w4, w5), 0.0)
                for f in range(2):
                    rot5 = rotation(w5, q5[f])
                    turned6 = mv(rot5, w6)
                    free = math.sqrt(dot(cross(turned6, w4), cross(turned6, w4))) < SINGULAR
                    q4 = reference[i, 3] if free else signed_angle(w4, turned6, q_w6)
                    rest = mm(tr(mm(rotation(w4, q4), rot5)), wrist_rot)  # R6
                    b = 4 * s + 2 * e + f
                    joints[i, b, 0] = q1[s]
                    joints[i, b, 1] = signs[0] * turn2[e]
                    joints[i, b, 2] = signs[1] * turn3[e]
                    joints[i, b, 3] = q4
                    joints[i, b, 4] = q5[f]
                    joints[i, b, 5] = signed_angle(w6, probe, mv(rest, probe))
                    reachable[i, b] = shoulder_ok and elbow_ok
                    if not reachable[i, b]:
                        gaps[i, b] = shoulder_gap + max(elbow_gap, 0.0)
    return joints, reachable, gaps


@_compiled
def settle_branches(
    joints: Array, reachable: Array, limits: Array, home: Array, tolerance: float,
    families: int,
) -> tuple[Array, Array]:  # fmt: skip
    """:func:`~viewplan.robots.base.wrap_into_limits` then
    :meth:`~viewplan.robots.base.RobotModel.sort_solutions` for (n, m, dof) revolute
    branches and (n, m) reachable flags, in one pass: each angle turned by 2 pi
    nearest ``home`` within ``limits`` (dof, 2) widened by ``tolerance``; valid =
    reachable and every joint inside; valid first, nearest home first (stable),
    invalid rows NaN.

    ``families`` > 0: branch b belongs to family b % families and only the valid one
    of each family nearest ``home`` is kept (the redundant form's samples of one
    branch); the result then has ``families`` columns, else m.
    Returns the sorted (n, m or families, dof) solutions and valid flags.
    """
    n, m, dof = joints.shape
    width = families if families > 0 else m
    two_pi = 2.0 * math.pi
    solutions = np.full((n, width, dof), np.nan)
    valid = np.zeros((n, width), dtype=np.bool_)
    wrapped = np.empty((m, dof))
    distance = np.empty(m)
    kept = np.empty(width, dtype=np.int64)
    kept_distance = np.empty(width)
    for i in range(n):
        for b in range(m):
            inside = reachable[i, b]
            total = 0.0
            for d in range(dof):
                low, high = limits[d, 0] - tolerance, limits[d, 1] + tolerance
                angle = joints[i, b, d]
                near = angle + two_pi * np.rint((home[d] - angle) / two_pi)
                turned = near - two_pi * (near > high) + two_pi * (near < low)
                if low <= turned <= high:
                    near = turned
                else:
                    inside = False
                wrapped[b, d] = near
                total += (near - home[d]) ** 2
            distance[b] = math.sqrt(total) if inside else np.inf
        if families > 0:
            kept_distance[:] = np.inf
            kept[:] = np.arange(width)
            for b in range(m):
                family = b % families
                if distance[b] < kept_distance[family]:
                    kept_distance[family], kept[family] = distance[b], b
        else:
            kept[:] = np.arange(m)
            kept_distance[:] = distance
        order = np.argsort(kept_distance, kind="mergesort")
        for rank in range(width):
            if kept_distance[order[rank]] == np.inf:
                break
            valid[i, rank] = True
            solutions[i, rank] = wrapped[kept[order[rank]]]
    return solutions, valid
