"""Numerical inverse kinematics: damped least squares (Levenberg-Marquardt).

Works for any :class:`~viewplan.robots.base.RobotModel` (it needs only
``joint_axes``/``jacobian``), vectorised over a batch of (target, seed) pairs: every
iteration is one batched forward-kinematics call. The step is

    dq = J^T (J J^T + lambda^2 I)^-1 e,     e = (p* - p, log(R* R^T)),

with the geometric Jacobian J from the link frames; lambda shrinks after a step that
lowers |e| and grows after one that does not (the step is then rejected). Revolute
joints are wrapped by 2*pi into their limits where possible, then every joint is
clamped to its limits.

A robot that gives its chain as arrays (:meth:`~viewplan.robots.base.RobotModel.joint_chain`,
URDF arms) runs the same algorithm compiled (:mod:`viewplan.robots.chain_kernels`,
numba), pose group after pose group, and :func:`numerical_ik_batch` also drops the
duplicates and sorts the solutions in that one compiled call; any other robot runs
the numpy loop here, one batched forward-kinematics call per iteration.
"""

from __future__ import annotations

import functools
import types
from dataclasses import dataclass
from typing import cast

import numpy as np
from scipy.spatial.transform import Rotation

from viewplan.robots.base import JointChain, RobotModel, wrap_into_limits


@dataclass(frozen=True)
class DlsSettings:
    """Damped-least-squares settings.

    Parameters
    ----------
    position_tolerance : converged when the flange origin is within this (m) ...
    rotation_tolerance : ... and the rotation error angle is within this (rad).
    max_iterations : iterations per seed, restarts included.
    damping : initial lambda (m or rad, same units as the error).
    duplicate_tolerance : solutions closer than this (max-abs, joint units) are one.
    stall_window : every this many iterations, a run whose error norm has not fallen
        below ``stall_ratio`` times its value at the window start is stalled (stuck
        in a local minimum, often against a limit) and retired; when every run of a
        pose is retired unconverged, they restart (see :func:`damped_least_squares`).
    stall_ratio : see ``stall_window``.
    max_restarts : restarts allowed per run (3: a pose none of whose seeds reached
        it gets up to three more rounds from as many random configurations; on 1,000
        reachable Panda poses 1 restart solved 976, 3 solved 992, at no cost for the
        solved ones, see benchmarks/results/ik_speed.md).
    rotation_weight : weight (m per rad) of the rotation error against the position
        error; 0 solves for the flange position only (the rotation is then ignored).
    first_solution_only : stop a pose's other runs as soon as one converges (for
        "is it reachable" or residual questions rather than all solutions).
    """

    position_tolerance: float = 1e-6
    rotation_tolerance: float = 1e-6
    max_iterations: int = 200
    damping: float = 1e-2
    duplicate_tolerance: float = 1e-4
    stall_window: int = 10
    stall_ratio: float = 0.5
    max_restarts: int = 3
    rotation_weight: float = 1.0
    first_solution_only: bool = False


DEFAULT_DLS_SETTINGS = DlsSettings()
IDENTITY_6 = np.eye(6)
SKEW_PLUS, SKEW_MINUS = [7, 2, 3], [5, 6, 1]
"""Flat (row-major 3x3) indices of the skew-part entries of a rotation matrix."""


def rotation_vectors(rotations: np.ndarray) -> np.ndarray:
    """Axis * angle (n, 3), angle in [0, pi], of rotation matrices (n, 3, 3).

    Uses angle = atan2(|v| / 2, (trace - 1) / 2) with v the skew part, accurate near
    0; within 1e-4 rad of pi (axis ill-defined from v) scipy's quaternion route.
    """
    flat = rotations.reshape(-1, 9)
    skew = flat[:, SKEW_PLUS] - flat[:, SKEW_MINUS]  # (R21 - R12, R02 - R20, R10 - R01)
    skew_norm = np.sqrt(np.einsum("ni,ni->n", skew, skew))
    cos_angle = 0.5 * (flat[:, ::4].sum(axis=1) - 1.0)
    angle = np.arctan2(0.5 * skew_norm, cos_angle)
    scale = np.where(skew_norm > 1e-12, angle / np.maximum(skew_norm, 1e-12), 0.5)
    rotvec = skew * scale[:, None]
    near_pi = angle > np.pi - 1e-4
    if near_pi.any():
        rotvec[near_pi] = Rotation.from_matrix(rotations[near_pi]).as_rotvec()
    return rotvec


def pose_error(target2world: np.ndarray, flange2world: np.ndarray) -> np.ndarray:
    """(n, 6) error twist: (target - flange position, rotation vector of R* R^T)."""
    error = np.empty((len(flange2world), 6))
    error[:, :3] = target2world[:, :3, 3] - flange2world[:, :3, 3]
    rotation = target2world[:, :3, :3] @ np.swapaxes(flange2world[:, :3, :3], 1, 2)
    error[:, 3:] = rotation_vectors(rotation)
    return error


def project_into_limits(
    robot: RobotModel, joints: np.ndarray, joint_limits: np.ndarray | None = None
) -> np.ndarray:
    """Wrap revolute joints into their limits (nearest home), then clamp all joints;
    ``joint_limits`` (dof, 2) replaces the robot's."""
    limits = robot.joint_limits if joint_limits is None else joint_limits
    wrapped, _ = wrap_into_limits(joints, limits, robot.home)
    if robot.prismatic.any():
        wrapped = np.where(robot.prismatic, joints, wrapped)
    return np.minimum(np.maximum(wrapped, limits[:, 0]), limits[:, 1])


def damped_least_squares(
    robot: RobotModel,
    target2world: np.ndarray,
    seeds: np.ndarray,
    settings: DlsSettings = DEFAULT_DLS_SETTINGS,
    rng: np.random.Generator | None = None,
    groups: np.ndarray | None = None,
    joint_limits: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Run DLS from each seed toward its target.

    A run that stalls (see :class:`DlsSettings`) is retired (left unconverged). When
    every run of a group is retired and none converged (the pose looks unreachable
    from these seeds), the runs with restarts left (``settings.max_restarts``) start
    again from random configurations, if ``rng`` is given. The result depends only on
    the inputs and the state of ``rng``.

    Parameters
    ----------
    robot : the robot.
    target2world : (b, 4, 4) desired flange poses.
    seeds : (b, dof) starting joints.
    settings : tolerances, iteration budget, stall and restart rule.
    rng : draws restart configurations (uniform within the limits); None: no restarts.
    groups : (b,) int, runs with the same value solve the same pose (default: each
        run its own group).
    joint_limits : (dof, 2) the limits runs are kept within and restarts drawn from
        (default the robot's).

    Returns
    -------
    joints : (b, dof) final joints, within limits.
    converged : (b,) bool, True where both tolerances were met.
    residual : (b,) norm of the final (weighted) error twist (m; with
        ``rotation_weight`` 0 the flange position error).
    """
    limits = robot.joint_limits if joint_limits is None else np.asarray(joint_limits, float)
    chain = robot.joint_chain()
    if chain is not None:
        return compiled_least_squares(
            robot, chain, target2world, seeds, settings, rng, groups, limits
        )
    joints = project_into_limits(robot, np.array(seeds, dtype=float), limits)
    groups = np.arange(len(joints)) if groups is None else np.unique(groups, return_inverse=True)[1]
    n_groups = int(groups.max()) + 1 if len(groups) else 0
    damping = np.full(len(joints), settings.damping)
    flange2world, jacobian = weighted_jacobian(robot, joints, settings)
    error = weighted_error(target2world, flange2world, settings)
    norm = row_norms(error)
    window_start = norm.copy()
    retired = np.zeros(len(joints), dtype=bool)
    restarts_left = np.full(len(joints), settings.max_restarts if rng is not None else 0)
    low, high = limits[:, 0], limits[:, 1]
    for iteration in range(1, settings.max_iterations + 1):
        converged = within_tolerance(error, settings)
        going = ~converged & ~retired
        if settings.first_solution_only:
            going &= ~(np.bincount(groups, weights=converged, minlength=n_groups) > 0)[groups]
        active = np.flatnonzero(going)
        if len(active) == 0:
            break
        jac = jacobian[active]
        jac_t = np.swapaxes(jac, 1, 2)
        normal = jac @ jac_t + (damping[active] ** 2)[:, None, None] * IDENTITY_6
        step = (jac_t @ np.linalg.solve(normal, error[active][..., None]))[..., 0]
        trial = project_into_limits(robot, joints[active] + step, limits)
        trial_flange2world, trial_jacobian = weighted_jacobian(robot, trial, settings)
        trial_error = weighted_error(target2world[active], trial_flange2world, settings)
        trial_norm = row_norms(trial_error)
        better = trial_norm < norm[active]
        accepted = active[better]
        joints[accepted] = trial[better]
        jacobian[accepted] = trial_jacobian[better]
        error[accepted] = trial_error[better]
        norm[accepted] = trial_norm[better]
        shrunk = np.where(better, damping[active] * 0.3, damping[active] * 5.0)
        damping[active] = np.minimum(np.maximum(shrunk, 1e-12), 1e3)
        if iteration % settings.stall_window:
            continue
        converged = within_tolerance(error, settings)
        retired |= (norm > settings.stall_ratio * window_start) & ~converged
        # A group none of whose runs converged or is still making progress failed:
        # its runs with restarts left start again from random configurations.
        group_going = np.bincount(groups, weights=converged | ~retired, minlength=n_groups) > 0
        restart = retired & ~group_going[groups] & (restarts_left > 0)
        retired[restart] = False
        again = np.flatnonzero(restart)
        if len(again):
            # Restarts are left only when rng was given.
            draw = cast(np.random.Generator, rng)
            restarts_left[again] -= 1
            joints[again] = draw.uniform(low, high, size=(len(again), robot.dof))
            damping[again] = settings.damping
            flange2world, jacobian[again] = weighted_jacobian(robot, joints[again], settings)
            error[again] = weighted_error(target2world[again], flange2world, settings)
            norm[again] = row_norms(error[again])
        window_start = norm.copy()
    return joints, within_tolerance(error, settings), norm


@functools.cache
def _kernels() -> types.ModuleType:
    """The compiled kernels, imported on first use (numba loads in ~0.3 s; the first
    call compiles them or loads them from numba's on-disk cache)."""
    from viewplan.robots import chain_kernels

    return chain_kernels


def compiled_least_squares(
    robot: RobotModel,
    chain: JointChain,
    target2world: np.ndarray,
    seeds: np.ndarray,
    settings: DlsSettings = DEFAULT_DLS_SETTINGS,
    rng: np.random.Generator | None = None,
    groups: np.ndarray | None = None,
    joint_limits: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`damped_least_squares` compiled, for a robot with a :class:`JointChain`.

    The restart configurations (``settings.max_restarts`` per run, uniform within
    the limits) are drawn from ``rng`` before the solve, run by run.
    """
    n_runs = len(seeds)
    groups = np.arange(n_runs) if groups is None else np.asarray(groups)
    order = np.argsort(groups, kind="stable")
    ordered = groups[order]
    boundaries = np.flatnonzero(ordered[1:] != ordered[:-1]) + 1
    group_starts = np.concatenate([[0], boundaries, [n_runs]]).astype(np.int64)
    chain_args, limits, home, revolute = kernel_chain(robot, chain, joint_limits)
    restart_joints = restart_draws(n_runs, robot.dof, limits, settings, rng)
    ordered_joints, ordered_converged, ordered_residual = _kernels().solve_groups(
        chain_args,
        limits,
        home,
        revolute,
        np.ascontiguousarray(target2world, dtype=float)[order],
        np.asarray(seeds, dtype=float)[order],
        group_starts,
        restart_joints[order],
        kernel_settings(settings),
        settings.first_solution_only,
    )
    joints = np.empty_like(ordered_joints)
    converged = np.empty_like(ordered_converged)
    residual = np.empty_like(ordered_residual)
    joints[order], converged[order], residual[order] = (
        ordered_joints,
        ordered_converged,
        ordered_residual,
    )
    return joints, converged, residual


def kernel_chain(
    robot: RobotModel, chain: JointChain, joint_limits: np.ndarray | None = None
) -> tuple[tuple[np.ndarray, ...], np.ndarray, np.ndarray, np.ndarray]:
    """The chain arguments of :func:`~viewplan.robots.chain_kernels.forward` and the
    contiguous (dof, 2) limits (default the robot's), (dof,) home and revolute flags."""
    limits = robot.joint_limits if joint_limits is None else joint_limits
    arrays = (chain.origin_rotations, chain.origin_shifts, chain.kinds, chain.axes)
    base2world = np.ascontiguousarray(robot.base2world, dtype=float)
    return (
        (*arrays, chain.columns, base2world),
        np.ascontiguousarray(limits, dtype=float),
        np.ascontiguousarray(robot.home, dtype=float),
        ~np.asarray(robot.prismatic, dtype=bool),
    )


def restart_draws(
    n_runs: int,
    dof: int,
    limits: np.ndarray,
    settings: DlsSettings,
    rng: np.random.Generator | None,
) -> np.ndarray:
    """(n_runs, max_restarts, dof) restart configurations, uniform within ``limits``
    (drawn run by run; none without ``rng``)."""
    n_restarts = settings.max_restarts if rng is not None else 0
    restart_joints = np.empty((n_runs, n_restarts, dof))
    if n_restarts:
        draw = cast(np.random.Generator, rng)
        restart_joints[:] = draw.uniform(limits[:, 0], limits[:, 1], restart_joints.shape)
    return restart_joints


@functools.lru_cache(maxsize=16)
def kernel_settings(settings: DlsSettings) -> np.ndarray:
    """The settings array of :func:`~viewplan.robots.chain_kernels.solve_groups`."""
    values = np.array(
        [
            settings.position_tolerance,
            settings.rotation_tolerance,
            settings.max_iterations,
            settings.damping,
            settings.stall_window,
            settings.stall_ratio,
            settings.rotation_weight,
        ],
        dtype=float,
    )
    return values


def row_norms(vectors: np.ndarray) -> np.ndarray:
    """(n,) Euclidean norms of the rows of (n, k) ``vectors``."""
    return np.sqrt(np.einsum("ni,ni->n", vectors, vectors))


def weighted_jacobian(
    robot: RobotModel, joints: np.ndarray, settings: DlsSettings
) -> tuple[np.ndarray, np.ndarray]:
    """``robot.jacobian`` with the angular rows scaled by ``settings.rotation_weight``."""
    flange2world, jacobian = robot.jacobian(joints)
    if settings.rotation_weight != 1.0:
        jacobian[:, 3:] *= settings.rotation_weight
    return flange2world, jacobian


def weighted_error(target2world, flange2world, settings: DlsSettings) -> np.ndarray:
    """:func:`pose_error` with the rotation part scaled by ``settings.rotation_weight``."""
    if settings.rotation_weight == 0.0:
        error = np.zeros((len(flange2world), 6))
        error[:, :3] = target2world[:, :3, 3] - flange2world[:, :3, 3]
        return error
    error = pose_error(target2world, flange2world)
    if settings.rotation_weight != 1.0:
        error[:, 3:] *= settings.rotation_weight
    return error


def within_tolerance(error: np.ndarray, settings: DlsSettings) -> np.ndarray:
    """(n,) bool: the (n, 6) (weighted) error twists meet both tolerances."""
    square = error * error
    rotation_tolerance = settings.rotation_weight * settings.rotation_tolerance
    position_ok = square[:, :3].sum(axis=1) <= settings.position_tolerance**2
    return position_ok & (square[:, 3:].sum(axis=1) <= rotation_tolerance**2)


def numerical_ik_batch(
    robot: RobotModel,
    flange2world: np.ndarray,
    seeds: np.ndarray,
    settings: DlsSettings = DEFAULT_DLS_SETTINGS,
    rng: np.random.Generator | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Distinct numerical IK solutions for many poses, from a shared set of seeds.

    Parameters
    ----------
    robot : the robot.
    flange2world : (n, 4, 4) desired flange poses.
    seeds : (s, dof) starting joints, tried for every pose; or (n, s, dof) per pose.
    settings : tolerances, iteration budget and restart rule.
    rng : for restarts of stalled runs (see :func:`damped_least_squares`).

    Returns
    -------
    solutions : (n, s, dof), valid first and nearest ``home`` first; invalid NaN.
    valid : (n, s) bool: converged, within limits and not a duplicate of a
        solution from an earlier seed.
    """
    n = len(flange2world)
    seeds = np.broadcast_to(seeds, (n,) + np.shape(seeds)[-2:])
    n_seeds = seeds.shape[1]
    chain = robot.joint_chain()
    if chain is not None:
        chain_args, limits, home, revolute = kernel_chain(robot, chain)
        return _kernels().solve_poses(
            chain_args,
            limits,
            home,
            revolute,
            np.ascontiguousarray(flange2world, dtype=float),
            np.ascontiguousarray(seeds, dtype=float),
            restart_draws(n * n_seeds, robot.dof, limits, settings, rng),
            kernel_settings(settings),
            settings.first_solution_only,
            settings.duplicate_tolerance,
        )
    targets = np.repeat(flange2world, n_seeds, axis=0)
    groups = np.repeat(np.arange(n), n_seeds)
    joints, converged, _ = damped_least_squares(
        robot, targets, seeds.reshape(n * n_seeds, -1), settings, rng, groups
    )
    return distinct_solutions(
        robot, joints.reshape(n, n_seeds, -1), converged.reshape(n, n_seeds), settings
    )


def distinct_solutions(
    robot: RobotModel, joints: np.ndarray, converged: np.ndarray, settings: DlsSettings
) -> tuple[np.ndarray, np.ndarray]:
    """(n, s, dof) solutions and (n, s) valid of :func:`numerical_ik_batch` from the
    runs' (n, s, dof) joints and (n, s) converged flags: a converged run within
    ``settings.duplicate_tolerance`` (max-abs) of an earlier converged run of its
    pose is dropped, the rest sorted by ``robot.sort_solutions``."""
    n_seeds = joints.shape[1]
    gap = np.abs(joints[:, :, None, :] - joints[:, None, :, :]).max(axis=-1)
    earlier = np.tril(np.ones((n_seeds, n_seeds), dtype=bool), k=-1)
    duplicate = np.any(
        (gap <= settings.duplicate_tolerance) & earlier & converged[:, None, :], axis=2
    )
    return robot.sort_solutions(joints, converged & ~duplicate)


def draw_seeds(robot: RobotModel, n_seeds: int, rng: np.random.Generator) -> np.ndarray:
    """(n_seeds, dof) seeds: ``home`` first, the rest uniform within the limits."""
    low, high = robot.joint_limits[:, 0], robot.joint_limits[:, 1]
    random = rng.uniform(low, high, size=(n_seeds - 1, robot.dof))
    return np.concatenate([robot.home[None], random], axis=0)
