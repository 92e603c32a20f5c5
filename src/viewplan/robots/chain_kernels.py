"""Compiled (numba) damped least squares on a serial chain of URDF joints.

The same algorithm as :func:`viewplan.robots.numerical_ik.damped_least_squares` (its
docstring and :class:`~viewplan.robots.numerical_ik.DlsSettings` give the rules: the
step, the damping schedule, the stall window, the group restarts), run one pose group
at a time with forward kinematics, the geometric Jacobian, the rotation log and the
6x6 Cholesky solve written out, so a pose costs microseconds instead of one round of
numpy calls per iteration. Restart configurations are drawn by the caller.

Chain data (:class:`viewplan.robots.numerical_ik.SerialChain`): per chain joint its
origin (4, 4), kind (0 fixed, 1 revolute, 2 prismatic), unit axis in the child frame
and dof column (-1 if fixed); the base -> world transform; the (dof, 2) limits and
the (dof,) home into which revolute joints are wrapped.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numpy as np
from numba import njit

Array = np.ndarray[Any, Any]
_F = TypeVar("_F", bound=Callable[..., Any])

FIXED, REVOLUTE, PRISMATIC = 0, 1, 2
LIMIT_TOLERANCE = 1e-9  # as viewplan.robots.base.LIMIT_TOLERANCE
TWO_PI = 2.0 * math.pi


def _compiled(function: _F) -> _F:
    """``numba.njit(cache=True)``, typed for mypy (numba ships no type hints)."""
    return cast(_F, njit(cache=True)(function))


@_compiled
def multiply_into(a: Array, b: Array, out: Array) -> None:
    """``out = a @ b`` for (3, 3) matrices (``out`` distinct from both)."""
    for i in range(3):
        for k in range(3):
            out[i, k] = a[i, 0] * b[0, k] + a[i, 1] * b[1, k] + a[i, 2] * b[2, k]


@_compiled
def forward(
    origin_rotations: Array,
    origin_shifts: Array,
    kinds: Array,
    axes: Array,
    columns: Array,
    base2world: Array,
    joints: Array,
    flange: Array,
    jacobian: Array,
    rotation_weight: float,
    work: Array,
) -> None:
    """Flange -> world (4, 4) into ``flange`` and the weighted geometric Jacobian
    (6, dof) into ``jacobian`` (rows 3-5 scaled by ``rotation_weight``) at ``joints``.

    Chain joint j: child -> parent is (``origin_rotations[j]``, ``origin_shifts[j]``)
    times its motion about / along ``axes[j]`` (child frame) by ``joints[columns[j]]``.
    ``work`` : (2 dof + 10, 3) scratch space.
    """
    n_dof = len(joints)
    world_axes, points = work[:n_dof], work[n_dof : 2 * n_dof]
    rot, product, local = (
        work[2 * n_dof : 2 * n_dof + 3],
        work[2 * n_dof + 3 : 2 * n_dof + 6],
        work[2 * n_dof + 6 : 2 * n_dof + 9],
    )
    pos = work[2 * n_dof + 9]
    rot[:] = base2world[:3, :3]
    pos[:] = base2world[:3, 3]
    for j in range(len(kinds)):
        shift = origin_shifts[j]
        for i in range(3):
            pos[i] += rot[i, 0] * shift[0] + rot[i, 1] * shift[1] + rot[i, 2] * shift[2]
        multiply_into(rot, origin_rotations[j], product)
        rot[:] = product
        kind = kinds[j]
        if kind == FIXED:
            continue
        column = columns[j]
        ax, ay, az = axes[j, 0], axes[j, 1], axes[j, 2]
        for i in range(3):
            world_axes[column, i] = rot[i, 0] * ax + rot[i, 1] * ay + rot[i, 2] * az
        value = joints[column]
        if kind == PRISMATIC:
            for i in range(3):
                pos[i] += value * world_axes[column, i]
            points[column] = pos
            continue
        points[column] = pos
        c, s = math.cos(value), math.sin(value)
        t = 1.0 - c
        local[0, 0], local[0, 1], local[0, 2] = (
            c + ax * ax * t,
            ax * ay * t - az * s,
            ax * az * t + ay * s,
        )
        local[1, 0], local[1, 1], local[1, 2] = (
            ay * ax * t + az * s,
            c + ay * ay * t,
            ay * az * t - ax * s,
        )
        local[2, 0], local[2, 1], local[2, 2] = (
            az * ax * t - ay * s,
            az * ay * t + ax * s,
            c + az * az * t,
        )
        multiply_into(rot, local, product)
        rot[:] = product
    flange[:3, :3] = rot
    flange[:3, 3] = pos
    flange[3, :3] = 0.0
    flange[3, 3] = 1.0
    for j in range(len(kinds)):
        kind = kinds[j]
        if kind == FIXED:
            continue
        column = columns[j]
        w = world_axes[column]
        if kind == PRISMATIC:
            jacobian[:3, column] = w
            jacobian[3:, column] = 0.0
            continue
        lx, ly, lz = (
            pos[0] - points[column, 0],
            pos[1] - points[column, 1],
            pos[2] - points[column, 2],
        )
        jacobian[0, column] = w[1] * lz - w[2] * ly
        jacobian[1, column] = w[2] * lx - w[0] * lz
        jacobian[2, column] = w[0] * ly - w[1] * lx
        for i in range(3):
            jacobian[3 + i, column] = rotation_weight * w[i]


@_compiled
def rotation_vector(rotation: Array, out: Array) -> None:
    """Axis * angle (3,) into ``out`` of a rotation matrix (3, 3), angle in [0, pi]
    (through the unit quaternion, Shepperd's branch choice: accurate at 0 and pi)."""
    r = rotation
    trace = r[0, 0] + r[1, 1] + r[2, 2]
    if trace >= max(r[0, 0], r[1, 1], r[2, 2]):
        w = 0.5 * math.sqrt(max(1.0 + trace, 0.0))
        x, y, z = (
            (r[2, 1] - r[1, 2]) / (4 * w),
            (r[0, 2] - r[2, 0]) / (4 * w),
            (r[1, 0] - r[0, 1]) / (4 * w),
        )
    elif r[0, 0] >= r[1, 1] and r[0, 0] >= r[2, 2]:
        x = 0.5 * math.sqrt(max(1.0 + r[0, 0] - r[1, 1] - r[2, 2], 0.0))
        w, y, z = (
            (r[2, 1] - r[1, 2]) / (4 * x),
            (r[0, 1] + r[1, 0]) / (4 * x),
            (r[0, 2] + r[2, 0]) / (4 * x),
        )
    elif r[1, 1] >= r[2, 2]:
        y = 0.5 * math.sqrt(max(1.0 - r[0, 0] + r[1, 1] - r[2, 2], 0.0))
        w, x, z = (
            (r[0, 2] - r[2, 0]) / (4 * y),
            (r[0, 1] + r[1, 0]) / (4 * y),
            (r[1, 2] + r[2, 1]) / (4 * y),
        )
    else:
        z = 0.5 * math.sqrt(max(1.0 - r[0, 0] - r[1, 1] + r[2, 2], 0.0))
        w, x, y = (
            (r[1, 0] - r[0, 1]) / (4 * z),
            (r[0, 2] + r[2, 0]) / (4 * z),
            (r[1, 2] + r[2, 1]) / (4 * z),
        )
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    sin_half = math.sqrt(x * x + y * y + z * z)
    scale = 2.0 * math.atan2(sin_half, w) / sin_half if sin_half > 1e-300 else 2.0
    out[0], out[1], out[2] = scale * x, scale * y, scale * z


@_compiled
def pose_error(
    target: Array, flange: Array, rotation_weight: float, error: Array, relative: Array
) -> float:
    """The weighted error twist (6,) into ``error`` (position, rotation weight times the
    rotation vector of R* R^T); returns its norm. ``relative`` : (3, 3) scratch."""
    for i in range(3):
        error[i] = target[i, 3] - flange[i, 3]
    if rotation_weight == 0.0:
        error[3:] = 0.0
    else:
        for i in range(3):
            for k in range(3):
                relative[i, k] = (
                    target[i, 0] * flange[k, 0]
                    + target[i, 1] * flange[k, 1]
                    + target[i, 2] * flange[k, 2]
                )
        rotation_vector(relative, error[3:])
        error[3:] *= rotation_weight
    total = 0.0
    for i in range(6):
        total += error[i] * error[i]
    return math.sqrt(total)


@_compiled
def measure(
    chain: tuple[Array, Array, Array, Array, Array, Array],
    joints: Array,
    target: Array,
    settings: Array,
    jacobian: Array,
    error: Array,
    scratch: tuple[Array, Array, Array],
) -> tuple[float, bool]:
    """Forward kinematics at ``joints`` (``chain``: the arguments of :func:`forward`
    before them): the Jacobian into ``jacobian`` and the error twist toward ``target``
    into ``error`` (``settings`` as :func:`solve_groups`'s); returns its norm and
    whether it meets both tolerances. ``scratch``: (4, 4), forward's work, (3, 3)."""
    rotations, shifts, kinds, axes, columns, base2world = chain
    flange, work, relative = scratch
    weight = settings[6]
    forward(
        rotations, shifts, kinds, axes, columns, base2world, joints, flange, jacobian, weight, work
    )
    norm = pose_error(target, flange, weight, error, relative)
    return norm, within_tolerance(error, settings[0], settings[1], weight)


@_compiled
def within_tolerance(
    error: Array, position_tolerance: float, rotation_tolerance: float, rotation_weight: float
) -> bool:
    """Both tolerances met by the (weighted) error twist (6,)."""
    position = error[0] ** 2 + error[1] ** 2 + error[2] ** 2
    rotation = error[3] ** 2 + error[4] ** 2 + error[5] ** 2
    return (
        position <= position_tolerance**2
        and rotation <= (rotation_weight * rotation_tolerance) ** 2
    )


@_compiled
def project(joints: Array, limits: Array, home: Array, revolute: Array) -> None:
    """In place: wrap revolute joints by 2 pi into their limits nearest ``home`` (where
    possible), then clamp every joint into its limits (as numerical_ik.project_into_limits)."""
    for i in range(len(joints)):
        low, high = limits[i, 0], limits[i, 1]
        value = joints[i]
        if revolute[i]:
            near = value + TWO_PI * np.rint((home[i] - value) / TWO_PI)
            turned = near
            if near > high + LIMIT_TOLERANCE:
                turned = near - TWO_PI
            elif near < low - LIMIT_TOLERANCE:
                turned = near + TWO_PI
            inside = low - LIMIT_TOLERANCE <= turned <= high + LIMIT_TOLERANCE
            value = turned if inside else near
        joints[i] = min(max(value, low), high)


@_compiled
def damped_step(jacobian: Array, error: Array, damping: float, step: Array, work: Array) -> None:
    """``step = J^T (J J^T + damping^2 I)^-1 error`` (Cholesky of the 6x6 normal
    matrix). ``work`` : (13, 6) scratch."""
    n_dof = jacobian.shape[1]
    normal, lower, solution = work[:6], work[6:12], work[12]
    for i in range(6):
        for k in range(i + 1):
            total = 0.0
            for m in range(n_dof):
                total += jacobian[i, m] * jacobian[k, m]
            normal[i, k] = total
        normal[i, i] += damping * damping
    for i in range(6):
        for k in range(i + 1):
            total = normal[i, k]
            for m in range(k):
                total -= lower[i, m] * lower[k, m]
            lower[i, k] = math.sqrt(max(total, 1e-300)) if i == k else total / lower[k, k]
    for i in range(6):
        total = error[i]
        for m in range(i):
            total -= lower[i, m] * solution[m]
        solution[i] = total / lower[i, i]
    for i in range(5, -1, -1):
        total = solution[i]
        for m in range(i + 1, 6):
            total -= lower[m, i] * solution[m]
        solution[i] = total / lower[i, i]
    for m in range(n_dof):
        total = 0.0
        for i in range(6):
            total += jacobian[i, m] * solution[i]
        step[m] = total


@_compiled
def solve_groups(
    chain: tuple[Array, Array, Array, Array, Array, Array],
    limits: Array,
    home: Array,
    revolute: Array,
    targets: Array,
    seeds: Array,
    group_starts: Array,
    restart_joints: Array,
    settings: Array,
    first_solution_only: bool,
) -> tuple[Array, Array, Array]:
    """Damped least squares of every run, group after group.

    Parameters
    ----------
    chain : the arguments of :func:`forward` before ``joints``.
    limits, home, revolute : (dof, 2), (dof,), (dof,) bool; see :func:`project`.
    targets : (b, 4, 4) flange poses; seeds : (b, dof); group_starts : (g + 1,) the
        runs of group i are ``group_starts[i]:group_starts[i + 1]`` (contiguous).
    restart_joints : (b, max_restarts, dof) configurations restarts start from
        (``max_restarts`` = 0: no restarts).
    settings : (position_tolerance, rotation_tolerance, max_iterations, damping,
        stall_window, stall_ratio, rotation_weight).

    Returns
    -------
    joints (b, dof) within limits; converged (b,) bool; residual (b,) the norm of the
    final (weighted) error twist.
    """
    max_iterations, initial_damping = int(settings[2]), settings[3]
    stall_window, stall_ratio = int(settings[4]), settings[5]
    n_runs, n_dof = seeds.shape
    max_restarts = restart_joints.shape[1]
    joints = seeds.copy()
    converged = np.zeros(n_runs, dtype=np.bool_)
    errors = np.empty((n_runs, 6))
    jacobians = np.empty((n_runs, 6, n_dof))
    norms = np.empty(n_runs)
    window_start = np.empty(n_runs)
    damping = np.empty(n_runs)
    retired = np.zeros(n_runs, dtype=np.bool_)
    restarts_used = np.zeros(n_runs, dtype=np.int64)
    trial = np.empty(n_dof)
    trial_jacobian = np.empty((6, n_dof))
    trial_error = np.empty(6)
    step = np.empty(n_dof)
    scratch = (np.empty((4, 4)), np.empty((2 * n_dof + 10, 3)), np.empty((3, 3)))
    step_work = np.empty((13, 6))
    for g in range(len(group_starts) - 1):
        first, last = group_starts[g], group_starts[g + 1]
        for r in range(first, last):
            project(joints[r], limits, home, revolute)
            norms[r], converged[r] = measure(
                chain, joints[r], targets[r], settings, jacobians[r], errors[r], scratch
            )
            window_start[r] = norms[r]
            damping[r] = initial_damping
        for iteration in range(1, max_iterations + 1):
            solved = False
            for r in range(first, last):
                solved = solved or converged[r]
            active = False
            for r in range(first, last):
                if converged[r] or retired[r] or (first_solution_only and solved):
                    continue
                active = True
                damped_step(jacobians[r], errors[r], damping[r], step, step_work)
                for i in range(n_dof):
                    trial[i] = joints[r, i] + step[i]
                project(trial, limits, home, revolute)
                trial_norm, trial_converged = measure(
                    chain, trial, targets[r], settings, trial_jacobian, trial_error, scratch
                )
                if trial_norm < norms[r]:
                    joints[r] = trial
                    jacobians[r] = trial_jacobian
                    errors[r] = trial_error
                    norms[r], converged[r] = trial_norm, trial_converged
                    damping[r] = max(damping[r] * 0.3, 1e-12)
                else:
                    damping[r] = min(damping[r] * 5.0, 1e3)
            if not active:
                break
            if iteration % stall_window:
                continue
            going = False
            for r in range(first, last):
                if norms[r] > stall_ratio * window_start[r] and not converged[r]:
                    retired[r] = True
                going = going or converged[r] or not retired[r]
            if not going:
                for r in range(first, last):
                    if restarts_used[r] >= max_restarts:
                        continue
                    joints[r] = restart_joints[r, restarts_used[r]]
                    restarts_used[r] += 1
                    retired[r] = False
                    damping[r] = initial_damping
                    norms[r], converged[r] = measure(
                        chain, joints[r], targets[r], settings, jacobians[r], errors[r], scratch
                    )
            for r in range(first, last):
                window_start[r] = norms[r]
    return joints, converged, norms


@_compiled
def solve_poses(
    chain: tuple[Array, Array, Array, Array, Array, Array],
    limits: Array,
    home: Array,
    revolute: Array,
    poses: Array,
    seeds: Array,
    restart_joints: Array,
    settings: Array,
    first_solution_only: bool,
    duplicate_tolerance: float,
) -> tuple[Array, Array]:
    """Distinct IK solutions of every pose from its seeds, as
    :func:`viewplan.robots.numerical_ik.numerical_ik_batch` gives them.

    :func:`solve_groups` with one group per pose (``poses`` (n, 4, 4), ``seeds``
    (n, s, dof), ``restart_joints`` (n s, max_restarts, dof) run by run); a converged
    run within ``duplicate_tolerance`` (max-abs) of an earlier converged run of its
    pose is a duplicate. Returns solutions (n, s, dof), valid (n, s): each pose's
    distinct solutions first, nearest ``home`` (Euclidean) first, ties in seed order;
    invalid rows NaN.
    """
    n_poses, n_seeds, n_dof = seeds.shape
    n_runs = n_poses * n_seeds
    targets = np.empty((n_runs, 4, 4))
    for r in range(n_runs):
        targets[r] = poses[r // n_seeds]
    group_starts = np.arange(0, n_runs + 1, n_seeds)
    joints, converged, _ = solve_groups(
        chain,
        limits,
        home,
        revolute,
        targets,
        seeds.reshape(n_runs, n_dof),
        group_starts,
        restart_joints,
        settings,
        first_solution_only,
    )
    solutions = np.full((n_poses, n_seeds, n_dof), np.nan)
    valid = np.zeros((n_poses, n_seeds), dtype=np.bool_)
    distance = np.empty(n_seeds)
    order = np.empty(n_seeds, dtype=np.int64)
    for p in range(n_poses):
        first = p * n_seeds
        for k in range(n_seeds):
            distinct = converged[first + k]
            for m in range(k):
                if not distinct:
                    break
                if converged[first + m]:
                    gap = 0.0
                    for i in range(n_dof):
                        gap = max(gap, abs(joints[first + k, i] - joints[first + m, i]))
                    distinct = gap > duplicate_tolerance
            total = 0.0
            for i in range(n_dof):
                total += (joints[first + k, i] - home[i]) ** 2
            distance[k] = math.sqrt(total) if distinct else np.inf
            # Stable insertion: k goes after every earlier run no farther from home.
            slot = k
            while slot > 0 and distance[order[slot - 1]] > distance[k]:
                order[slot] = order[slot - 1]
                slot -= 1
            order[slot] = k
        for slot in range(n_seeds):
            k = order[slot]
            if distance[k] < np.inf:
                valid[p, slot] = True
                solutions[p, slot] = joints[first + k]
    return solutions, valid
