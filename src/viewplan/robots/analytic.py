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

Branch index = 4 * shoulder + 2 * wrist + elbow, 8 in all. Both solvers run compiled,
pose by pose (:mod:`viewplan.robots.closed_form_kernels`, numba).
"""

from __future__ import annotations

import dataclasses
import functools
import types
from dataclasses import dataclass
from typing import Any

import numpy as np

from viewplan.robots.base import LIMIT_TOLERANCE

PARALLEL_TOLERANCE = 1e-9
"""|w_i x n| below this: axes parallel (unit vectors)."""
INTERSECT_TOLERANCE = 1e-9
"""Axes 5 and 6 closer than this (m) intersect."""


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

    def fields(self) -> tuple:
        """The attributes in order, as the compiled solvers take them."""
        return tuple(getattr(self, field.name) for field in dataclasses.fields(self))


def _batch(flange2base: np.ndarray, reference: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(n, 4, 4) poses and (n, 6) references as contiguous float arrays."""
    flange2base = np.ascontiguousarray(flange2base, dtype=float)
    references = np.empty((len(flange2base), 6))  # writable: one compiled signature
    references[:] = reference
    return flange2base, references


@functools.cache
def _kernels() -> types.ModuleType:
    """The compiled solvers, imported on first use (the first call compiles them or
    loads them from numba's on-disk cache)."""
    from viewplan.robots import closed_form_kernels

    return closed_form_kernels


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
    return _kernels().ur_ik(*geometry.fields(), *_batch(flange2base, reference))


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
    return _kernels().wrist_ik(*geometry.fields(), *_batch(flange2base, reference))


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


def settle_branches(
    joints: np.ndarray,
    reachable: np.ndarray,
    joint_limits: np.ndarray,
    home: np.ndarray,
    families: int = 0,
) -> tuple[np.ndarray, np.ndarray]:
    """Closed-form branches (n, m, dof) and (n, m) reachable as
    :meth:`~viewplan.robots.base.RobotModel.ik_batch` returns them: each angle wrapped
    into ``joint_limits`` nearest ``home`` (:func:`~viewplan.robots.base.wrap_into_limits`),
    valid where reachable and inside, sorted as
    :meth:`~viewplan.robots.base.RobotModel.sort_solutions` does (compiled, one pass).
    ``families`` > 0 keeps, of the branches b with equal b % families, the valid one
    nearest ``home`` only: (n, families, dof) out."""
    return _kernels().settle_branches(
        np.ascontiguousarray(joints, dtype=float),
        np.ascontiguousarray(reachable, dtype=bool),
        np.ascontiguousarray(joint_limits, dtype=float),
        np.ascontiguousarray(home, dtype=float),
        LIMIT_TOLERANCE,
        families,
    )
