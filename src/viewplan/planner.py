"""``plan()``: search a space of camera placements for the least-bad view of the task.

Wires the pieces in one direction: scene -> settings (:mod:`viewplan.settings`) ->
evaluator + search space -> feasibility probe (:mod:`viewplan.probing`) -> driver ->
:class:`~viewplan.plan_result.Plan`. The objective is the evaluator's badness (with its
early discard); the winner is re-evaluated with every test run (``full=True``) for the
breakdown.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np

from viewplan.errors import ViewplanValueError
from viewplan.objective import BatchObjective
from viewplan.optimize.api import OptimizeResult, Status, get_method
from viewplan.plan_result import Plan, stop_of
from viewplan.probing import check_space
from viewplan.settings import SearchChoice, check_scene_bounds, resolve_search, scene_file
from viewplan.spaces import SearchSpace, make_space
from viewplan.staging import Stage, StagedRun


def plan(
    scene,
    *,
    method: str | None = None,
    space: str | None = None,
    max_evals: int | None = None,
    time_limit: float | None = None,
    seed: int | None = None,
    target: float | None = None,
    gain_tol: float | None = None,
    staged: bool | None = None,
    callback: Callable[[OptimizeResult], None] | None = None,
    batch: int = 1,
    workers: int = 1,
    bounds=None,
    method_options: dict[str, Any] | None = None,
    space_options: dict[str, Any] | None = None,
    check: bool = True,
    require_path: bool = False,
) -> Plan:
    """Find the least-bad camera placement for ``scene``.

    ``method``, ``space``, ``max_evals``, ``seed``, ``bounds`` and the space options
    left at ``None`` come from the scene's ``search`` section, else the built-in
    defaults (probabilistic, upright, 250, 0; see :func:`resolve_search`).

    Parameters
    ----------
    scene : a validated ``Scene`` (``viewplan.load_scene`` / ``viewplan.demo_scene``).
    method : search driver name (``viewplan.optimize.methods()``).
    space : search space name (``viewplan.spaces.space_names()``).
    max_evals : evaluation budget (positive).
    time_limit : wall-time limit in seconds, or ``None``.
    seed : seeds every random choice (non-negative); same seed, same plan.
    target : stop at the first view of badness <= ``target`` (good enough), or ``None``.
    gain_tol : stop when the largest expected gain <= ``gain_tol`` times the badness
        scale (diminishing returns; the probabilistic and tree drivers), or ``None``.
    staged : search the pose and joints spaces in stages (default True): the upright
        space first with the driver ``method``, then local descents in the space from its
        best views, within the one budget (:mod:`viewplan.staging`; ``Plan.stages``);
        False: the driver searches the whole box.
    callback : called with the driver's intermediate ``OptimizeResult`` after each
        evaluation batch; raise ``StopIteration`` to stop early (in a staged search its
        ``nfev`` and ``fun`` count every stage so far).
    batch : points asked of the driver at a time, evaluated together
        (``Evaluator.evaluate_many``); the plan depends on it.
    workers : processes evaluating each batch; the plan does not depend on it (give
        ``batch >= 4 * workers``: they share chunks of 4 points).
    bounds : (d, 2) box overriding the space's derived bounds.
    method_options, space_options : extra keyword options for the driver / space.
    check : probe the space first and refuse hopeless problems (unreachable
        everywhere, task visible nowhere) with a :class:`SceneError` (see
        :func:`viewplan.probing.check_space`).
    require_path : plan a collision-free joint path (OMPL) from the camera robot's
        current joints to the view and keep only views a path reaches: the winner's
        IK branches, then the next candidates (:func:`viewplan.paths.reach.with_path`);
        ``Plan.path`` holds it. Raises NoPathError when none is reached.

    Raises ViewplanValueError for an unknown method or space, a bad budget, seed, time
    limit, target, gain_tol, bounds or option; SceneError for a bad value in the scene's
    ``search`` section (naming ``search.<key>``) or a hopeless problem.

    ``Plan.stop`` says which stop fired (:data:`viewplan.plan_result.STOPS`). Ctrl-C
    during the search stops it and returns the best plan so far (``stop`` is
    "interrupted"); with nothing evaluated yet it re-raises.
    """
    choice = resolve_search(
        scene,
        method=method,
        space=space,
        max_evals=max_evals,
        seed=seed,
        bounds=bounds,
        space_options=space_options,
        target=target,
        gain_tol=gain_tol,
        staged=staged,
    )
    return run_search(
        scene,
        choice,
        time_limit=time_limit,
        callback=callback,
        batch=batch,
        workers=workers,
        method_options=method_options,
        check=check,
        require_path=require_path,
    )


def run_search(
    scene,
    choice: SearchChoice,
    *,
    time_limit: float | None = None,
    callback: Callable[[OptimizeResult], None] | None = None,
    batch: int = 1,
    workers: int = 1,
    method_options: dict[str, Any] | None = None,
    check: bool = True,
    require_path: bool = False,
) -> Plan:
    """:func:`plan` with its settings already resolved by :func:`resolve_search`.

    For callers that need the resolved settings first (the command line sizes its
    progress line by ``choice.max_evals``); the other parameters are :func:`plan`'s.
    """
    from viewplan.evaluation.evaluator import Evaluator

    if len(scene.task_list()) > 1:
        raise ViewplanValueError(
            "a scene with several tasks is planned as a view set: viewplan.plan_views()"
        )

    if time_limit is not None and not time_limit > 0:
        raise ViewplanValueError(f"time_limit must be positive seconds, got {time_limit}")
    driver_cls = get_method(choice.method)
    evaluator = Evaluator(scene)
    robot = evaluator.workcell.camera_robot
    check_scene_bounds(scene, choice, robot)
    options = dict(choice.space_options)
    if choice.bounds is not None:
        options["bounds"] = choice.bounds
    search_space = make_space(choice.space, scene, robot, **options)
    driver_options = dict(method_options or {})
    if choice.gain_tol is not None:
        driver_options["gain_tol"] = choice.gain_tol
    rng = np.random.default_rng(choice.seed)
    source = search_space.staged_from() if choice.staged else None
    stage_space = (
        search_space if source is None else make_space(source[0], scene, robot, **source[1])
    )
    driver = driver_cls(stage_space.bounds, rng=rng, **driver_options)
    if check:
        check_space(scene, evaluator, search_space)

    def objective_of(space: SearchSpace) -> BatchObjective:
        space_options = options if source is None or space is search_space else source[1]
        spec = (scene, space.name, space_options)
        return BatchObjective(evaluator, space, workers=workers, space_spec=spec)

    limits: dict[str, Any] = {
        "max_evals": choice.max_evals,
        "target": choice.target,
        "time_limit": time_limit,
        "callback": callback,
        "batch": batch,
    }
    if source is not None:
        staged = StagedRun(search_space, stage_space, driver, choice.method, rng, objective_of)
        try:
            result = staged.run(**limits)
        except KeyboardInterrupt:
            if not staged.history:
                raise
            result = staged.interrupted("interrupted by user")
        seconds, stages = staged.seconds, tuple(staged.stages)
    else:
        objective = objective_of(search_space)
        try:
            result = driver.run(objective, vectorized=True, **limits)
        except KeyboardInterrupt:
            if not driver.history:
                raise
            elapsed = time.perf_counter() - objective.start
            result = driver.result("interrupted by user", elapsed, status=Status.INTERRUPTED)
        finally:
            objective.close()
        seconds = objective.seconds
        stages = (Stage(search_space.name, choice.method, result),)
    if not result.history:
        raise ViewplanValueError(f"the search stopped before any evaluation ({result.message})")
    plan = _make_plan(scene, evaluator, search_space, result, choice, seconds, stages)
    if require_path:
        from viewplan.paths.reach import with_path

        points = [(x, f) for x, f in result.history if np.isfinite(x).all()]  # NaN: not here
        plan = with_path(plan, scene, evaluator, search_space, points, seed=choice.seed)
    return plan


def _make_plan(scene, evaluator, search_space, result, choice, seconds, stages) -> Plan:
    evaluation = evaluator.evaluate(**search_space.to_candidate(result.x), full=True)
    joints = None if scene.camera.mount is not None else evaluation.joints  # fixed: none
    return Plan(
        cam2world=np.asarray(evaluation.cam2world, dtype=float),
        joints=None if joints is None else np.asarray(joints, dtype=float),
        badness=float(evaluation.badness),
        breakdown={name: float(v) for name, v in evaluation.breakdown.items()},
        feasible=bool(evaluation.feasible),
        worst_occluder=evaluation.worst_occluder,
        evaluations=result.nfev,
        seconds=float(result.seconds),
        method=choice.method,
        seed=choice.seed,
        space=search_space.name,
        scene_name=scene.name,
        scene_file=scene_file(scene),
        stop=stop_of(result),
        message=result.message,
        history_params=np.array([x for x, _ in result.history]).reshape(result.nfev, -1),
        history_f=np.array([f for _, f in result.history], dtype=float),
        history_seconds=np.array(seconds[: result.nfev]),
        evaluation=evaluation,
        result=result,
        robot=evaluator.workcell.camera_robot,
        robots=evaluator.workcell.robots,
        stages=stages,
    )
