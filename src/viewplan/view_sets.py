"""View sets: one view serving several tasks, or K views that serve them between them.

Every task of the scene gets its own :class:`~viewplan.evaluation.evaluator.Evaluator`
(the scene with that task alone; the robots are built once and shared). A *view* is one
camera pose, evaluated for every task. The badness of a set V of views is

    B(V) = sum over views v of binary(v)  +  sum over tasks t of w_t b_t(V)

binary(v) is the view's weighted badness in the pass/fail tests (kinematics, workspace,
collision; the same for every task), so each view of the set must be feasible. w_t are
the task weights normalised to sum 1. For a region task (box or vertices) b_t is the
scoring badness (all other tests) of the view serving it best, min over v; for a part's
surface (a ``mesh`` task) b_t is the coverage badness of the union of the faces the
views see well (:mod:`viewplan.evaluation.coverage`), plus :data:`GUIDE` times the
views' mean of s / (1 + s), s a view's scoring badness for that task (its own
coverage, focus, occlusion, ...): the union's coverage is flat (no new face seen) over
most of the space, and this small bounded term breaks its ties toward good views.
With one view and one region task B is the evaluator's badness, so K = 1 is the
ordinary plan; with one view and several tasks it is the weighted view serving all.

Set planning (:func:`plan_views`): greedy, then joint refinement, both with the
scene's search driver over its search space:

1. greedy: view k minimises B(V_{k-1} + v) (:data:`SCREEN` Sobol points of the space,
   then the driver on the rest of the budget) over the space aimed at the worst-served
   task (the largest w_t b_t); the first view of several tasks is aimed at their
   weighted centre, so it is the one view serving all and more views only add;
2. joint refinement: each view in turn is searched again in a box around it
   (:data:`REFINE_SHRINK` of the space's width) with the others held, kept when B falls;
   rounds repeat while B falls (at most ``rounds``).

``coverage=F`` asks for the fewest views whose union covers at least F of the part:
greedy views are added until it does (at most ``max_views``), then refined.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from viewplan.errors import ViewplanValueError
from viewplan.evaluation.coverage import coverage_badness, covered_fraction
from viewplan.optimize.api import minimize
from viewplan.probing import probe_points, visible_fraction
from viewplan.settings import resolve_search, scene_file

#: Refinement box half-width, as a fraction of the space's box width per parameter.
REFINE_SHRINK = 0.15
#: Weight of the guiding term of a mesh task (module docstring): below the coverage
#: badness one more seen face of a few hundred gains, so it only breaks ties.
GUIDE = 0.005
#: Sobol points of the whole space each greedy search screens before its driver runs.
SCREEN = 32
#: Most views ``coverage=`` may add.
MAX_VIEWS = 12
#: A region task counts as served by a feasible view whose scoring badness is at most
#: this (marginal on several tests at once) and that sees it at all.
SERVED_BADNESS = 10.0


@dataclass
class ViewScores:
    """One camera pose evaluated for every task.

    cam2world : (4, 4). joints : (dof,) for a robot-carried camera, else None.
    feasible : every binary test passed. binary : their weighted badness.
    badness : (T,) each task's evaluator badness (full cascade, or up to the discard).
    scoring : (T,) badness minus binary (the task's scoring tests).
    seen : task index -> (F,) bool faces seen well, for mesh tasks.
    guide : task index -> the view's scoring badness, for mesh tasks.
    evaluations : (T,) the ``Evaluation`` of each task.
    """

    cam2world: np.ndarray
    joints: np.ndarray | None
    feasible: bool
    binary: float
    badness: np.ndarray
    scoring: np.ndarray
    seen: dict[int, np.ndarray]
    guide: dict[int, float]
    evaluations: list[Any] = field(repr=False)


class TaskSetEvaluator:
    """Evaluates camera poses for every task of ``scene`` (see the module docstring).

    Attributes
    ----------
    scenes : the one-task scenes, one per task; evaluators : their evaluators.
    names : task names; weights : (T,) normalised weights.
    surfaces : task index -> the coverage test's :class:`Surface`, for mesh tasks.
    """

    def __init__(self, scene):
        from viewplan.evaluation.evaluator import Evaluator
        from viewplan.robots import build_robot

        robots = {spec.name: build_robot(spec, scene) for spec in scene.robots}
        self.scene = scene
        self.scenes = [scene.for_task(i) for i in range(len(scene.task_list()))]
        self.evaluators = [Evaluator(s, robots) for s in self.scenes]
        self.names = scene.task_names()
        weights = np.array([task.weight for task in scene.task_list()], dtype=float)
        self.weights = weights / weights.sum()
        self.coverage = {}
        for index, evaluator in enumerate(self.evaluators):
            test = next((t for t in evaluator.tests if t.name == "coverage"), None)
            if test is not None and test.part is not None:
                self.coverage[index] = test
        self.surfaces = {index: test.part[0] for index, test in self.coverage.items()}
        self.binary_names = [t.name for t in self.evaluators[0].tests if t.binary]
        self.settings = scene.evaluator
        self.fixed = scene.camera.mount is not None
        self.count = 0

    def view(self, cam2world, *, full: bool = False) -> ViewScores:
        """Every task's evaluation of ``cam2world`` (4, 4). A pose the first task's
        cascade discards or finds infeasible is not evaluated further: the binary tests
        are the same for every task, so it is infeasible (or past the cut-off) for all,
        and every task gets that badness."""
        cam2world = np.asarray(cam2world, dtype=float)
        first = self.evaluators[0].evaluate(cam2world, full=full)
        self.count += 1
        evaluations = [first]
        if full or (first.discarded_at is None and first.feasible):
            for evaluator in self.evaluators[1:]:
                evaluations.append(evaluator.evaluate(cam2world, full=full))
        else:
            evaluations += [first] * (len(self.evaluators) - 1)
        binary = sum(first.breakdown.get(name, 0.0) for name in self.binary_names)
        badness = np.array([e.badness for e in evaluations], dtype=float)
        seen, guide = {}, {}
        for index in self.coverage:
            guide[index] = float(badness[index] - binary)
            detail = evaluations[index].details.get("coverage", {})
            mask = detail.get("seen")
            if mask is None or not first.feasible:
                mask = np.zeros(len(self.surfaces[index].areas), dtype=bool)
            seen[index] = np.asarray(mask, dtype=bool)
        joints = None if self.fixed or first.joints is None else np.asarray(first.joints)
        return ViewScores(
            cam2world=cam2world,
            joints=joints,
            feasible=bool(first.feasible),
            binary=float(binary),
            badness=badness,
            scoring=badness - binary,
            seen=seen,
            guide=guide,
            evaluations=evaluations,
        )

    def task_badness(self, views: list[ViewScores]) -> np.ndarray:
        """(T,) b_t of the set ``views`` (module docstring); inf for a region task
        with no view."""
        result = np.full(len(self.names), np.inf)
        for index in range(len(self.names)):
            if index in self.coverage:
                result[index] = coverage_badness(self.union_fraction(views, index))
                if views:
                    scoring = np.array([v.guide[index] for v in views])
                    result[index] += GUIDE * float(np.mean(scoring / (1.0 + scoring)))
            elif views:
                result[index] = min(view.scoring[index] for view in views)
        return result

    def union_fraction(self, views: list[ViewScores], index: int) -> float:
        """Area fraction of mesh task ``index`` seen well by at least one view."""
        surface = self.surfaces[index]
        union = np.zeros(len(surface.areas), dtype=bool)
        for view in views:
            union |= view.seen[index]
        return covered_fraction(surface, union)

    def set_badness(self, views: list[ViewScores]) -> float:
        """B(V) of the module docstring."""
        binary = sum(view.binary for view in views)
        return float(binary + np.dot(self.weights, self.task_badness(views)))


@dataclass
class ViewSet:
    """The outcome of :func:`plan_views`.

    views : the chosen views (:class:`ViewScores`, full evaluations), in greedy order.
    targets : per view, the name of the task its search aimed at ("centre" when at the
        weighted centre of all tasks).
    badness : B of the set. task_badness : (T,) b_t.
    served_by : task name -> index of the view serving it (best scoring badness among
        feasible views seeing it; for mesh tasks the view adding most coverage), or None.
    coverage : task name -> {"per_view": own fraction of each view, "added": fraction
        each view adds in greedy order, "total", "unreached_faces": face indices no view
        sees well}, mesh tasks only.
    evaluations : evaluations run (poses x tasks reached); seconds : wall time.
    """

    scene_name: str
    scene_file: str | None
    task_names: list[str]
    task_weights: list[float]
    views: list[ViewScores]
    targets: list[str]
    badness: float
    task_badness: np.ndarray
    served_by: dict[str, int | None]
    coverage: dict[str, dict[str, Any]]
    evaluations: int
    seconds: float
    method: str
    seed: int
    space: str
    history: list[float] = field(default_factory=list, repr=False)

    @property
    def feasible(self) -> bool:
        return all(view.feasible for view in self.views)

    def task_for_view(self, index: int) -> int:
        """The task view ``index`` is shown for: the first it serves, else the one its
        search aimed at (the first task for the weighted centre)."""
        for t, name in enumerate(self.task_names):
            if self.served_by.get(name) == index:
                return t
        target = self.targets[index]
        return self.task_names.index(target) if target in self.task_names else 0

    def summary(self) -> str:
        """Terminal summary: per view its place and the tasks it serves, per task its
        badness, serving view and coverage."""
        lines = [
            f"scene {self.scene_name!r}: {len(self.views)} view(s), {self.method} search "
            f"in the {self.space} space, seed {self.seed}",
            f"{self.evaluations} evaluations in {self.seconds:.2f} s; set badness "
            f"{self.badness:.4g}, feasible {'yes' if self.feasible else 'NO'}",
        ]
        for index, view in enumerate(self.views):
            served = [n for n in self.task_names if self.served_by.get(n) == index]
            where = ", ".join(f"{v:+.3f}" for v in view.cam2world[:3, 3])
            joints = (
                "fixed"
                if view.joints is None
                else "joints " + ", ".join(f"{q:+.3f}" for q in view.joints)
            )
            state = "" if view.feasible else "  INFEASIBLE"
            lines.append(
                f"  view {index + 1}: camera ({where}) m, {joints}; serves "
                f"{', '.join(served) or 'nothing on its own'}{state}"
            )
        lines.append("  task           weight  badness  served by  coverage")
        for t, name in enumerate(self.task_names):
            by = self.served_by[name]
            cover = self.coverage.get(name)
            text = (
                ""
                if cover is None
                else (
                    f"{100 * cover['total']:.1f} % ("
                    + " + ".join(f"{100 * a:.1f}" for a in cover["added"])
                    + f"); {len(cover['unreached_faces'])} of {cover['faces']} faces unseen"
                )
            )
            lines.append(
                f"  {name:<14} {self.task_weights[t]:>6.2f} {self.task_badness[t]:>8.3g}  "
                f"{'-' if by is None else f'view {by + 1}':<9}  {text}"
            )
        return "\n".join(lines)

    def to_dict(self) -> dict[str, Any]:
        """The ``result.json`` mapping of a view set (plain JSON types)."""
        views = []
        for index, view in enumerate(self.views):
            tasks = {}
            for t, name in enumerate(self.task_names):
                entry = {
                    "badness": _json_float(view.badness[t]),
                    "breakdown": {
                        k: _json_float(v) for k, v in view.evaluations[t].breakdown.items()
                    },
                    "serves": self.served_by.get(name) == index,
                }
                if t in view.seen:
                    entry["covered_fraction"] = float(self.coverage[name]["per_view"][index])
                tasks[name] = entry
            views.append(
                {
                    "camera_to_world": view.cam2world.tolist(),
                    "joints": None if view.joints is None else [float(q) for q in view.joints],
                    "feasible": view.feasible,
                    "aimed_at": self.targets[index],
                    "tasks": tasks,
                }
            )
        return {
            "views": views,
            "tasks": {
                name: {
                    "weight": float(weight),
                    "badness": _json_float(self.task_badness[t]),
                    "served_by": self.served_by[name],
                    **({"coverage": self.coverage[name]} if name in self.coverage else {}),
                }
                for t, (name, weight) in enumerate(
                    zip(self.task_names, self.task_weights, strict=True)
                )
            },
            "badness": _json_float(self.badness),
            "feasible": self.feasible,
            "evaluations": int(self.evaluations),
            "seconds": float(self.seconds),
            "method": self.method,
            "seed": int(self.seed),
            "space": self.space,
            "scene": {"name": self.scene_name, "file": self.scene_file},
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2, allow_nan=False)


def _json_float(value) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


class _SetSearch:
    """The searches of :func:`plan_views` over one evaluator and space family."""

    def __init__(self, evaluator: TaskSetEvaluator, choice, space_for, rng, time_limit):
        self.evaluator = evaluator
        self.choice = choice
        self.space_for = space_for  # target index (or None: centre) -> SearchSpace
        self.rng = rng
        self.deadline = None if time_limit is None else time.perf_counter() + time_limit
        self.history: list[float] = []

    def best_view(self, others: list[ViewScores], target, bounds=None, max_evals=None):
        """The view minimising B(others + view) over the target's space (or ``bounds``
        of it); returns (params, ViewScores, B)."""
        space = self.space_for(target)
        box = space.bounds if bounds is None else bounds
        evaluator = self.evaluator
        other_binary = sum(v.binary for v in others)

        def objective(params):
            view = evaluator.view(space.to_cam2world(params)[0])
            value = (
                other_binary
                + view.binary
                + float(np.dot(evaluator.weights, evaluator.task_badness([*others, view])))
                if view.feasible
                else view.badness[0] + other_binary
            )
            self.history.append(value)
            return value

        budget = max_evals or self.choice.max_evals
        best_x, best_f = None, np.inf
        if bounds is None and budget > 2 * SCREEN:
            # Screening: a fixed Sobol set over the whole space, then the driver; the
            # better of the two wins (a driver alone often misses narrow good regions).
            for x in probe_points(space, SCREEN):
                value = objective(x)
                if value < best_f:
                    best_x, best_f = x, value
            budget -= SCREEN
        remaining = None
        if self.deadline is not None:
            remaining = max(self.deadline - time.perf_counter(), 1e-3)
        result = minimize(
            objective,
            box,
            self.choice.method,
            max_evals=budget,
            time_limit=remaining,
            rng=self.rng,
        )
        if result.fun < best_f:
            best_x = result.x
        view = evaluator.view(space.to_cam2world(best_x)[0], full=True)
        return np.asarray(best_x, dtype=float), view, evaluator.set_badness([*others, view])


def plan_views(
    scene,
    views: int | None = None,
    *,
    coverage: float | None = None,
    method: str | None = None,
    space: str | None = None,
    max_evals: int | None = None,
    seed: int | None = None,
    time_limit: float | None = None,
    rounds: int = 2,
    max_views: int = MAX_VIEWS,
) -> ViewSet:
    """Plan a set of views of ``scene`` (see the module docstring).

    Parameters
    ----------
    scene : a validated Scene (one or several tasks; robot-carried or mounted camera).
    views : K, the number of views (default 1, or as many as ``coverage`` needs).
    coverage : a fraction in (0, 1]: add views until the union of the views covers this
        much of every mesh task (at most ``max_views``); needs a mesh task.
    method, space, max_evals, seed : as for :func:`viewplan.planner.plan`; ``max_evals``
        is the budget of each greedy view search (each refinement search gets half).
    time_limit : wall-time limit (s) for the whole set, or None.
    rounds : joint-refinement rounds at most (0: greedy only).

    Raises ViewplanValueError for a bad ``views``/``coverage``/``rounds`` or an unknown
    method or space; SceneError for a bad ``search`` section.
    """
    from viewplan.spaces import make_space

    start = time.perf_counter()
    if views is not None and (isinstance(views, bool) or not isinstance(views, int) or views < 1):
        raise ViewplanValueError(f"views must be a positive integer, got {views!r}")
    if coverage is not None and not 0.0 < coverage <= 1.0:
        raise ViewplanValueError(f"coverage must be a fraction in (0, 1], got {coverage!r}")
    if isinstance(rounds, bool) or not isinstance(rounds, int) or rounds < 0:
        raise ViewplanValueError(f"rounds must be a non-negative integer, got {rounds!r}")
    evaluator = TaskSetEvaluator(scene)
    if coverage is not None and not evaluator.coverage:
        raise ViewplanValueError("coverage needs a task given as a mesh (task: {mesh: ...})")
    choice = resolve_search(scene, method=method, space=space, max_evals=max_evals, seed=seed)
    robot = evaluator.evaluators[0].workcell.camera_robot
    options = dict(choice.space_options)
    if choice.bounds is not None:
        options["bounds"] = choice.bounds
    spaces: dict[Any, Any] = {}
    centre = _weighted_centre(evaluator)

    def space_for(target):
        if target not in spaces:
            index = 0 if target is None else target
            made = make_space(choice.space, evaluator.scenes[index], robot, **options)
            if not hasattr(made, "to_cam2world") or made.name == "joints":
                raise ViewplanValueError("view sets search spaces of camera poses, not joints")
            if target is None:
                made.target = centre
            spaces[target] = made
        return spaces[target]

    search = _SetSearch(
        evaluator, choice, space_for, np.random.default_rng(choice.seed), time_limit
    )
    several_tasks = len(evaluator.names) > 1
    wanted = views if views is not None else (max_views if coverage is not None else 1)
    chosen: list[ViewScores] = []
    params: list[np.ndarray] = []
    targets: list[Any] = []
    while len(chosen) < wanted:
        first_of_several = len(chosen) == 0 and several_tasks
        target = None if first_of_several else _worst_task(evaluator, chosen)
        x, view, _ = search.best_view(chosen, target)
        chosen.append(view)
        params.append(x)
        targets.append(target)
        if coverage is not None and views is None and _covered(evaluator, chosen) >= coverage:
            break
        if search.deadline is not None and time.perf_counter() > search.deadline:
            break

    badness = evaluator.set_badness(chosen)
    for _ in range(rounds):
        improved = False
        for index in range(len(chosen)):
            if search.deadline is not None and time.perf_counter() > search.deadline:
                break
            others = chosen[:index] + chosen[index + 1 :]
            space_box = space_for(targets[index]).bounds
            half = REFINE_SHRINK * (space_box[:, 1] - space_box[:, 0])
            low = np.maximum(params[index] - half, space_box[:, 0])
            high = np.minimum(params[index] + half, space_box[:, 1])
            box = np.stack([low, np.maximum(high, low + 1e-9)], axis=1)
            budget = max(choice.max_evals // 2, 8)
            x, view, value = search.best_view(others, targets[index], box, budget)
            if value < badness - 1e-12:
                chosen[index], params[index], badness, improved = view, x, value, True
        if not improved:
            break

    return _make_view_set(scene, evaluator, chosen, targets, choice, search, start, scene_file)


def _covered(evaluator: TaskSetEvaluator, views: list[ViewScores]) -> float:
    """The smallest union coverage over the mesh tasks."""
    return min(evaluator.union_fraction(views, index) for index in evaluator.coverage)


def _weighted_centre(evaluator: TaskSetEvaluator) -> np.ndarray:
    """(3,) weighted mean of the task origins (m, world)."""
    origins = np.array([s.task.frame.matrix()[:3, 3] for s in evaluator.scenes])
    return evaluator.weights @ origins


def _worst_task(evaluator: TaskSetEvaluator, views: list[ViewScores]) -> int:
    """Index of the task with the largest weighted badness w_t b_t given ``views``
    (with no views yet: the heaviest task, the first on ties)."""
    if not views:
        return int(np.argmax(evaluator.weights))
    weighted = evaluator.weights * evaluator.task_badness(views)
    return int(np.argmax(weighted))


def _make_view_set(scene, evaluator, chosen, targets, choice, search, start, scene_file):
    names = evaluator.names
    served_by: dict[str, int | None] = {}
    coverage: dict[str, dict[str, Any]] = {}
    for t, name in enumerate(names):
        if t in evaluator.coverage:
            surface = evaluator.surfaces[t]
            per_view = [covered_fraction(surface, view.seen[t]) for view in chosen]
            added, union = [], np.zeros(len(surface.areas), dtype=bool)
            for view in chosen:
                before = covered_fraction(surface, union)
                union |= view.seen[t]
                added.append(covered_fraction(surface, union) - before)
            coverage[name] = {
                "per_view": per_view,
                "added": added,
                "total": covered_fraction(surface, union),
                "unreached_faces": np.flatnonzero(~union & (surface.areas > 0)).tolist(),
                "faces": len(surface.areas),
            }
            served_by[name] = int(np.argmax(added)) if added and max(added) > 0 else None
        else:
            candidates = [
                (view.scoring[t], i)
                for i, view in enumerate(chosen)
                if view.feasible and view.scoring[t] <= SERVED_BADNESS and _sees(view, t)
            ]
            served_by[name] = min(candidates)[1] if candidates else None
    return ViewSet(
        scene_name=scene.name,
        scene_file=scene_file(scene),
        task_names=names,
        task_weights=evaluator.weights.tolist(),
        views=chosen,
        targets=["centre" if target is None else names[target] for target in targets],
        badness=evaluator.set_badness(chosen),
        task_badness=evaluator.task_badness(chosen),
        served_by=served_by,
        coverage=coverage,
        evaluations=evaluator.count,
        seconds=time.perf_counter() - start,
        method=choice.method,
        seed=choice.seed,
        space=choice.space,
        history=search.history,
    )


def _sees(view: ViewScores, task: int) -> bool:
    """Whether the view sees some of region task ``task`` (inside the image, unhidden)."""
    return visible_fraction(view.evaluations[task]) > 0.0
