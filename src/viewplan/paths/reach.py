"""Path-reachable views: the planned view's IK branches, then the next candidates.

:func:`reachable_view` walks the search's candidates best first (the winner, then the
other evaluated points by their badness) and, for each feasible one, its IK branches
nearest home first, until OMPL finds a collision-free path from the camera robot's
current joints to one of them. Each branch is judged by a full evaluation at exactly
those joints, so the reported badness describes the configuration the path ends in.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from viewplan.errors import SceneError, ViewplanError
from viewplan.paths.checker import PathChecker
from viewplan.paths.planning import DEFAULT_PLANNER, MAX_CHECKS, plan_path
from viewplan.paths.result import JointPath

#: Candidates (the winner included) tried before giving up.
MAX_CANDIDATES = 8
#: Candidates whose camera centres are closer than this (m) to one already tried are
#: skipped: the search's history clusters round its best points.
MIN_SEPARATION = 0.05
#: Joint vectors closer than this (rad) are the same IK branch.
SAME_BRANCH = 1e-6


class NoPathError(ViewplanError):
    """No candidate view has a collision-free path from the current joints."""


@dataclass(frozen=True)
class ReachableView:
    """A view with a path to it.

    evaluation : full evaluation at the path's goal joints.
    path : the joint path from the current joints to ``evaluation.joints``.
    candidate : rank of the view among the candidates tried (0 = the search's winner).
    tried : (candidate rank, branch index, outcome) for every branch tried, in order;
        outcome is ``"path"``, ``"infeasible"`` or ``"no path"``.
    """

    evaluation: object
    path: JointPath
    candidate: int
    tried: tuple[tuple[int, int, str], ...]


def current_joints(scene, robot) -> np.ndarray:
    """(dof,) the camera robot's current joints: its scene ``joints``, else its home."""
    spec = scene.camera_robot()
    return robot.home.copy() if spec.joints is None else np.asarray(spec.joints, dtype=float)


def branches(evaluation, robot) -> list[tuple[int, np.ndarray]]:
    """(branch index, joints) of every valid IK branch of ``evaluation``'s flange pose,
    the evaluator's chosen branch first, then the rest nearest home first."""
    solutions = robot.ik(evaluation.flange2world)
    chosen = evaluation.joints
    indexed = list(enumerate(solutions))
    if chosen is None:
        return indexed
    same = [i for i, q in indexed if np.linalg.norm(q - chosen) < SAME_BRANCH]
    first = same[0] if same else -1
    rest = [(i, q) for i, q in indexed if i != first]
    return [(first, np.asarray(chosen, dtype=float)), *rest]


def path_to(evaluator, evaluation, start, *, rank=0, tried=None, **options):
    """A :class:`ReachableView` for one candidate ``evaluation`` (trying its branches),
    or ``None``; appends to the ``tried`` list if given. ``options`` go to
    :func:`~viewplan.paths.planning.plan_path` (``seed``, ``planner``, ``max_checks``)."""
    workcell = evaluator.workcell
    checker = PathChecker(workcell)
    log = [] if tried is None else tried
    for index, joints in branches(evaluation, workcell.camera_robot):
        at_branch = evaluator.evaluate(joints=joints, full=True)
        if not at_branch.feasible:
            log.append((rank, index, "infeasible"))
            continue
        path = plan_path(checker, start, joints, branch=index, **options)
        if path is None:
            log.append((rank, index, "no path"))
            continue
        log.append((rank, index, "path"))
        return ReachableView(at_branch, path, rank, tuple(log))
    return None


def reachable_view(
    scene,
    evaluator,
    search_space,
    winner,
    history,
    *,
    seed: int = 0,
    planner: str = DEFAULT_PLANNER,
    max_candidates: int = MAX_CANDIDATES,
    max_checks: int = MAX_CHECKS,
) -> ReachableView | None:
    """The best candidate the camera robot has a collision-free path to, or ``None``.

    Parameters
    ----------
    scene : the scene (for the camera robot's current joints).
    evaluator : the search's :class:`~viewplan.evaluation.evaluator.Evaluator`.
    search_space : the space the search ran in (turns history points into candidates).
    winner : the full evaluation of the search's best point.
    history : ``[(params, badness), ...]`` every evaluated point (the driver's history).
    seed : OMPL seed (each query is seeded with it).
    max_candidates : candidates tried, the winner included.
    max_checks : collision-check budget of each path query.

    Raises SceneError if the camera robot's current joints are themselves in collision.
    """
    robot = evaluator.workcell.camera_robot
    start = current_joints(scene, robot)
    if not PathChecker(evaluator.workcell).is_valid(start):
        field = f"robots.{[r.name for r in scene.robots].index(robot.name)}.joints"
        raise SceneError(
            f"the camera robot {robot.name!r} collides at its current joints, so no path "
            "can start there",
            file=None if scene.source is None else str(scene.source),
            field=field,
        )
    tried: list[tuple[int, int, str]] = []
    for rank, evaluation in enumerate(_candidates(evaluator, search_space, winner, history)):
        if rank >= max_candidates:
            break
        options = {"seed": seed, "planner": planner, "max_checks": max_checks}
        found = path_to(evaluator, evaluation, start, rank=rank, tried=tried, **options)
        if found is not None:
            return found
    return None


def _candidates(evaluator, search_space, winner, history):
    """The winner, then the feasible evaluated points by rising badness, each at least
    :data:`MIN_SEPARATION` from the camera centres of those before it."""
    yield winner
    infeasible = evaluator.settings.infeasible
    centres = [np.asarray(winner.cam2world)[:3, 3]]
    order = sorted(
        (float(f), k) for k, (_, f) in enumerate(history) if np.isfinite(f) and f < infeasible
    )
    for _, k in order:
        evaluation = evaluator.evaluate(**search_space.to_candidate(history[k][0]), full=True)
        centre = np.asarray(evaluation.cam2world)[:3, 3]
        near = min(np.linalg.norm(centre - c) for c in centres) < MIN_SEPARATION
        if near or not evaluation.feasible:
            continue
        centres.append(centre)
        yield evaluation


def with_path(plan, scene, evaluator, search_space, history, **options):
    """``plan`` moved to the best view a path reaches, the path attached (``plan.path``).

    ``options`` go to :func:`reachable_view`. Raises NoPathError (one line) when no
    branch of the candidates tried is reachable; SceneError as :func:`reachable_view`.
    """
    found = reachable_view(scene, evaluator, search_space, plan.evaluation, history, **options)
    if found is None:
        count = min(options.get("max_candidates", MAX_CANDIDATES), len(history))
        raise NoPathError(
            f"no collision-free joint path from the camera robot's current joints reaches "
            f"any IK branch of the best {count} candidate view(s) (--require-path)"
        )
    evaluation = found.evaluation
    return replace(
        plan,
        cam2world=np.asarray(evaluation.cam2world, dtype=float),
        joints=np.asarray(evaluation.joints, dtype=float),
        badness=float(evaluation.badness),
        breakdown={name: float(v) for name, v in evaluation.breakdown.items()},
        feasible=bool(evaluation.feasible),
        worst_occluder=evaluation.worst_occluder,
        evaluation=evaluation,
        path=found.path,
    )
