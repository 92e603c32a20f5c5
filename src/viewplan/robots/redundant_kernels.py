"""Compiled (numba) closed-form IK of 7R arms with a spherical shoulder and an
intersecting wrist pair, one value of joint 7 at a time.

The steps and the branch order are those of :mod:`viewplan.robots.redundant`.
Vectors are 3-tuples and rotations 3-tuples of rows, so nothing is allocated per
branch (array temporaries cost more than the arithmetic at this size).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from viewplan.robots.closed_form_kernels import REACH_TOLERANCE, SINGULAR, _compiled

Array = np.ndarray[Any, Any]
Vector = tuple[float, float, float]
Matrix = tuple[Vector, Vector, Vector]


@_compiled
def add(a: Vector, b: Vector) -> Vector:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


@_compiled
def sub(a: Vector, b: Vector) -> Vector:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


@_compiled
def scale(a: Vector, factor: float) -> Vector:
    return (a[0] * factor, a[1] * factor, a[2] * factor)


@_compiled
def dot(a: Vector, b: Vector) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


@_compiled
def cross(a: Vector, b: Vector) -> Vector:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


@_compiled
def apply(matrix: Matrix, vector: Vector) -> Vector:
    """matrix @ vector."""
    return (dot(matrix[0], vector), dot(matrix[1], vector), dot(matrix[2], vector))


@_compiled
def transpose(matrix: Matrix) -> Matrix:
    a, b, c = matrix
    return ((a[0], b[0], c[0]), (a[1], b[1], c[1]), (a[2], b[2], c[2]))


@_compiled
def compose(a: Matrix, b: Matrix) -> Matrix:
    """a @ b."""
    columns = transpose(b)
    return (apply(columns, a[0]), apply(columns, a[1]), apply(columns, a[2]))


@_compiled
def rotation(axis: Vector, angle: float) -> Matrix:
    """Rotation by ``angle`` rad about the unit ``axis`` (Rodrigues)."""
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    t = 1.0 - c
    return (
        (c + x * x * t, x * y * t - z * s, x * z * t + y * s),
        (y * x * t + z * s, c + y * y * t, y * z * t - x * s),
        (z * x * t - y * s, z * y * t + x * s, c + z * z * t),
    )


@_compiled
def signed_angle(axis: Vector, start: Vector, end: Vector) -> float:
    """Angle (rad) of the turn about unit ``axis`` taking the projection of ``start``
    onto the plane _|_ axis toward that of ``end``."""
    cosine = dot(start, end) - dot(start, axis) * dot(end, axis)
    return math.atan2(dot(cross(start, end), axis), cosine)


@_compiled
def turn_point(axis: Vector, point: Vector, angle: float, moved: Vector) -> Vector:
    """``moved`` turned by ``angle`` about the line (unit ``axis`` through ``point``)."""
    return add(apply(rotation(axis, angle), sub(moved, point)), point)


@_compiled
def two_turns(
    first: Vector, second: Vector, start: Vector, end: Vector, first_ref: float,
    second_ref: float,
) -> tuple[tuple[float, float], tuple[float, float], bool, float]:  # fmt: skip
    """Both solutions (a, b) of ``R(first, a) R(second, b) start = end`` for unit axes
    through one point and vectors from it (Paden-Kahan subproblem 2).

    Returns the two a, the two b, whether a real solution exists (within
    ``REACH_TOLERANCE``) and the gap (length units of ``start``, 0 when it does). An
    angle whose axis holds the vector it turns is free and taken from its reference.
    """
    c = dot(first, second)
    normal = cross(first, second)
    denominator = c * c - 1.0
    alpha = (c * dot(second, start) - dot(first, end)) / denominator
    beta = (c * dot(first, end) - dot(second, start)) / denominator
    length_sq = dot(start, start)
    rest = length_sq - alpha * alpha - beta * beta - 2.0 * alpha * beta * c
    ok = rest >= -REACH_TOLERANCE * max(length_sq, 1.0)
    gap = 0.0 if ok else math.sqrt(-rest)
    gamma = math.sqrt(max(rest, 0.0) / dot(normal, normal))
    in_span = add(scale(first, alpha), scale(second, beta))
    off_second = cross(second, start)
    second_free = dot(off_second, off_second) < SINGULAR * SINGULAR
    off_first = cross(first, end)
    first_free = dot(off_first, off_first) < SINGULAR * SINGULAR
    a0 = a1 = first_ref
    b0 = b1 = second_ref
    for k in range(2):
        middle = add(in_span, scale(normal, gamma if k == 0 else -gamma))
        b = second_ref if second_free else signed_angle(second, start, middle)
        turned = apply(rotation(second, b), start)
        a = first_ref if first_free else signed_angle(first, turned, end)
        if k == 0:
            a0, b0 = a, b
        else:
            a1, b1 = a, b
    return (a0, a1), (b0, b1), ok, gap


@_compiled
def distance_turn(
    axis: Vector, point: Vector, moving: Vector, fixed: Vector, distance: float
) -> tuple[tuple[float, float], bool, float]:
    """Both angles of the turn about the line (unit ``axis`` through ``point``) that
    puts ``moving`` at ``distance`` (m) from ``fixed`` (Paden-Kahan subproblem 3);
    whether one exists and the gap (m) to the reachable distance range."""
    u, v = sub(moving, point), sub(fixed, point)
    height = dot(axis, sub(moving, fixed))
    u_plane, v_plane = sub(u, scale(axis, dot(axis, u))), sub(v, scale(axis, dot(axis, v)))
    radius_u, radius_v = math.sqrt(dot(u_plane, u_plane)), math.sqrt(dot(v_plane, v_plane))
    nearest = math.hypot(height, radius_u - radius_v)
    farthest = math.hypot(height, radius_u + radius_v)
    gap = max(distance - farthest, nearest - distance, 0.0)
    planar_sq = distance * distance - height * height
    cosine = (radius_u**2 + radius_v**2 - planar_sq) / (2.0 * radius_u * radius_v)
    spread = math.acos(min(max(cosine, -1.0), 1.0))
    middle = signed_angle(axis, u_plane, v_plane)
    return (middle - spread, middle + spread), gap <= REACH_TOLERANCE, gap


@_compiled
def vector(array: Array) -> Vector:
    return (array[0], array[1], array[2])


@_compiled
def redundant_ik(
    axes: Array, points: Array, home_inverse: Array, shoulder: Array, wrist: Array,
    probe: Array, flange2base: Array, free: Array, reference: Array,
) -> tuple[Array, Array, Array]:  # fmt: skip
    """:func:`viewplan.robots.redundant.redundant_ik` for (n, 4, 4) poses, (n, k)
    joint-7 values and (n, 7) references: (n, 8 k, 7) joints, reachable, gaps."""
    n, k = free.shape
    joints = np.empty((n, 8 * k, 7))
    reachable = np.zeros((n, 8 * k), dtype=np.bool_)
    gaps = np.zeros((n, 8 * k))
    w1, w2, w3, w4 = vector(axes[0]), vector(axes[1]), vector(axes[2]), vector(axes[3])
    w5, w6, w7 = vector(axes[4]), vector(axes[5]), vector(axes[6])
    p4, p7 = vector(points[3]), vector(points[6])
    centre, wrist0, probe3 = vector(shoulder), vector(wrist), vector(probe)
    for i in range(n):
        # e1 ... e7 = flange2base M^-1 (product of exponentials).
        whole = flange2base[i] @ home_inverse
        whole_rot = (vector(whole[0, :3]), vector(whole[1, :3]), vector(whole[2, :3]))
        whole_shift = (whole[0, 3], whole[1, 3], whole[2, 3])
        ref = reference[i]
        for j in range(k):
            q7 = free[i, j]
            # G = e1 ... e6 = (e1 ... e7) e7^-1: rotation and where it takes a point.
            rot_g = compose(whole_rot, rotation(w7, -q7))
            wrist_g = add(apply(whole_rot, turn_point(w7, p7, -q7, wrist0)), whole_shift)
            # Elbow: e1 e2 e3 fix the shoulder, e5 e6 the wrist point.
            distance = math.sqrt(dot(sub(wrist_g, centre), sub(wrist_g, centre)))
            q4, elbow_ok, elbow_gap = distance_turn(w4, p4, wrist0, centre, distance)
            if not elbow_ok:  # no branch at this q7: only the gap is needed
                for b in range(8 * j, 8 * j + 8):
                    joints[i, b, :6] = 0.0
                    joints[i, b, 6] = q7
                    gaps[i, b] = elbow_gap
                continue
            # G^-1 S: undo the shift, then the rotation.
            shift_g = sub(wrist_g, apply(rot_g, wrist0))
            shoulder_g = apply(transpose(rot_g), sub(centre, shift_g))
            for e in range(2):
                shoulder_4 = turn_point(w4, p4, -q4[e], centre)  # e4^-1 S
                # Wrist pair: e5 e6 (G^-1 S) = e4^-1 S, axes through the wrist point.
                q5, q6, wrist_ok, wrist_gap = two_turns(
                    w5, w6, sub(shoulder_g, wrist0), sub(shoulder_4, wrist0), ref[4], ref[5]
                )
                rot4 = rotation(w4, q4[e])
                for w in range(2):
                    rot456 = compose(compose(rot4, rotation(w5, q5[w])), rotation(w6, q6[w]))
                    rot123 = compose(rot_g, transpose(rot456))
                    # Shoulder: R1 R2 w3 = R123 w3, then q3 finishes the rotation.
                    q1, q2, shoulder_ok, shoulder_gap = two_turns(
                        w1, w2, w3, apply(rot123, w3), ref[0], ref[1]
                    )
                    ok = wrist_ok and shoulder_ok
                    for s in range(2):
                        rot12 = compose(rotation(w1, q1[s]), rotation(w2, q2[s]))
                        rot3 = compose(transpose(rot12), rot123)
                        b = 8 * j + 4 * e + 2 * w + s
                        joints[i, b, 0] = q1[s]
                        joints[i, b, 1] = q2[s]
                        joints[i, b, 2] = signed_angle(w3, probe3, apply(rot3, probe3))
                        joints[i, b, 3] = q4[e]
                        joints[i, b, 4] = q5[w]
                        joints[i, b, 5] = q6[w]
                        joints[i, b, 6] = q7
                        reachable[i, b] = ok
                        if not ok:
                            gaps[i, b] = wrist_gap + shoulder_gap
    return joints, reachable, gaps
