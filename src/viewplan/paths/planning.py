"""Collision-free joint-space paths with OMPL (geometric planners, one query at a time).

The state space is the camera robot's joint box (its joint limits); a state is valid
per :class:`~viewplan.paths.checker.PathChecker`; OMPL's discrete motion validator
checks states at most :data:`CHECK_STEP` apart along every motion. The solution is
simplified (``PathSimplifier.simplifyMax``) and then verified again, segment by
segment, at the finer :data:`VERIFY_STEP`.

Determinism: OMPL's random numbers are seeded from ``seed`` before each query
(``ompl.util.RNG.setSeed``) and the search stops after a budget of collision checks,
not of time, so the same seed gives the same path. ``time_limit`` is only a safety
net; a query it cuts short may differ from machine to machine.
"""

from __future__ import annotations

import time
from contextlib import contextmanager

import numpy as np

from viewplan.errors import ViewplanValueError
from viewplan.paths.checker import PathChecker, default_margin
from viewplan.paths.result import JointPath, path_length

#: OMPL geometric planners offered by name (single-query planners that stop at the
#: first solution, so a check budget makes them deterministic).
PLANNERS = ("RRTConnect", "RRT", "KPIECE1", "BKPIECE1", "LBKPIECE1", "PRM")
DEFAULT_PLANNER = "RRTConnect"
#: Longest joint-space step (rad) between states OMPL checks along a motion: at the
#: demo arm's ~0.9 m reach a step moves the camera by at most about 2 cm.
CHECK_STEP = 0.02
#: Step (rad) of the final verification of the simplified path.
VERIFY_STEP = 0.005
#: Collision checks a query may spend before it gives up (deterministic budget).
MAX_CHECKS = 40_000
#: Wall-time safety net per query (s).
TIME_LIMIT = 30.0


def plan_path(
    checker: PathChecker,
    start,
    goal,
    *,
    seed: int = 0,
    planner: str = DEFAULT_PLANNER,
    margin: float | None = None,
    max_checks: int = MAX_CHECKS,
    time_limit: float = TIME_LIMIT,
    branch: int | None = None,
) -> JointPath | None:
    """A collision-free joint path from ``start`` to ``goal`` (each (dof,)), or ``None``
    if either end is invalid or the planner finds none within its budget.

    Parameters
    ----------
    checker : the collision model; its ``margin`` is set for this query.
    seed : OMPL's random seed (non-negative).
    planner : one of :data:`PLANNERS`.
    margin : clearance (m) to keep; default :func:`~viewplan.paths.checker.default_margin`.
    max_checks : collision-check budget of the search.
    time_limit : wall-time safety net (s).
    branch : recorded in the result (the goal's IK branch index).
    """
    if planner not in PLANNERS:
        raise ViewplanValueError(f"unknown path planner {planner!r}; known: {', '.join(PLANNERS)}")
    started = time.perf_counter()
    start, goal = np.asarray(start, dtype=float), np.asarray(goal, dtype=float)
    checker.margin = default_margin(checker, start, goal) if margin is None else float(margin)
    checker.checks = 0
    if not (checker.is_valid(start) and checker.is_valid(goal)):
        return None
    waypoints = _ompl_solve(checker, start, goal, seed, planner, max_checks, started + time_limit)
    if waypoints is None or checker.first_invalid(waypoints, VERIFY_STEP) is not None:
        return None
    waypoints[0], waypoints[-1] = start, goal  # exactly (OMPL copies through floats)
    return JointPath(
        waypoints=waypoints,
        length=path_length(waypoints),
        seconds=time.perf_counter() - started,
        planner=planner,
        clearance=checker.margin,
        step=CHECK_STEP,
        checks=checker.checks,
        seed=int(seed),
        branch=branch,
    )


def _ompl_solve(checker, start, goal, seed, planner, max_checks, deadline) -> np.ndarray | None:
    """(k, dof) simplified OMPL solution, or ``None`` (no exact solution in budget)."""
    from ompl import base as ob
    from ompl import geometric as og

    robot = checker.robot
    dof = robot.dof
    space = ob.RealVectorStateSpace(dof)
    bounds = ob.RealVectorBounds(dof)
    for index, (low, high) in enumerate(robot.joint_limits):
        bounds.setLow(index, float(low))
        bounds.setHigh(index, float(high))
    space.setBounds(bounds)
    space.setLongestValidSegmentFraction(CHECK_STEP / space.getMaximumExtent())

    def valid(state) -> bool:
        return checker.is_valid([state[i] for i in range(dof)])

    setup = og.SimpleSetup(space)
    setup.setStateValidityChecker(valid)
    setup.setStartAndGoalStates(_state(space, start), _state(space, goal))
    setup.setPlanner(getattr(og, planner)(setup.getSpaceInformation()))
    stop = ob.PlannerTerminationCondition(
        lambda: checker.checks >= max_checks or time.perf_counter() > deadline
    )
    with _quiet_ompl():
        _seed_ompl(seed)
        setup.setup()
        status = setup.solve(stop)
        if not setup.haveExactSolutionPath() or "Exact" not in str(status):
            return None
        path = setup.getSolutionPath()
        setup.getPathSimplifier().simplifyMax(path)
        return np.array(
            [[path.getState(k)[i] for i in range(dof)] for k in range(path.getStateCount())]
        )


def _state(space, joints):
    state = space.allocState()
    for index, value in enumerate(joints):
        state[index] = float(value)
    return state


def _seed_ompl(seed: int) -> None:
    """Reseed OMPL's generator of per-object seeds (it warns that sampling already
    started after the first query; reseeding still restarts the same seed sequence,
    which the determinism test checks)."""
    from ompl import util as ou

    ou.RNG.setSeed(int(seed) + 1)  # OMPL treats seed 0 as "pick one at random"


@contextmanager
def _quiet_ompl():
    """OMPL's console messages off while planning (errors surface as ``None`` paths)."""
    from ompl import util as ou

    level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)
    try:
        yield
    finally:
        ou.setLogLevel(level)
