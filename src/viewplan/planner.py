"""``plan()``: search a space of camera placements for the least-bad view of the task.

Wires the pieces in one direction: scene -> evaluator + search space -> driver ->
:class:`Plan`. The objective is the evaluator's badness (with its early discard);
the winner is re-evaluated with every test run (``full=True``) for the breakdown.
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy.stats import qmc

from viewplan.errors import SceneError, ViewplanValueError
from viewplan.optimize.api import OptimizeResult, check_max_evals, get_method
from viewplan.spaces import SearchSpace, get_space, make_space, space_names

#: Built-in search defaults, used when neither the caller nor the scene's ``search``
#: section sets a value.
DEFAULT_METHOD = "probabilistic"
DEFAULT_SPACE = "upright"
DEFAULT_SEED = 0
#: Default evaluation budget, chosen by measurement on the demo (benchmarks/plan_demo.py):
#: the probabilistic search reaches its final plan after a median 113 evaluations (5
#: seeds) and 250 evaluations take ~1.2 s on one core.
DEFAULT_MAX_EVALS = 250
#: Sobol samples of the space probed before searching, to refuse hopeless problems.
PROBE_SAMPLES = 2048
#: Reachable probe samples given a full evaluation to check the task can be seen at all.
VISIBILITY_PROBES = 48
#: Visible fraction of the task silhouette below which it counts as not seen (round-off).
VISIBLE_AT_ALL = 1e-6

RESULT_KEYS = (
    "camera_to_world",
    "joints",
    "badness",
    "breakdown",
    "feasible",
    "worst_occluder",
    "evaluations",
    "seconds",
    "method",
    "seed",
    "space",
    "scene",
)


@dataclass
class Plan:
    """The outcome of :func:`plan`.

    cam2world : (4, 4) camera-to-world pose of the best candidate (metres).
    joints : (dof,) camera robot joints reaching it, or ``None`` if unreachable.
    badness : its total weighted badness (0 ideal, > 1 marginal).
    breakdown : test name -> weighted badness, every test run (``full=True``).
    feasible : reachable and collision free.
    worst_occluder : name of the object hiding most of the task, or ``None``.
    evaluations : evaluations the driver was told of (its ``nfev``).
    seconds : wall time of the search (s).
    history_params : (n, d) every evaluated point in order; history_f : (n,) values
    (NaN as inf), both from the driver's ``result.history``;
    history_seconds : (n,) time since the search start at each evaluation (s).
    evaluation : the winner's full ``Evaluation``; result : the driver's ``OptimizeResult``.
    """

    cam2world: np.ndarray
    joints: np.ndarray | None
    badness: float
    breakdown: dict[str, float]
    feasible: bool
    worst_occluder: str | None
    evaluations: int
    seconds: float
    method: str
    seed: int
    space: str
    scene_name: str
    scene_file: str | None
    message: str
    history_params: np.ndarray
    history_f: np.ndarray
    history_seconds: np.ndarray
    evaluation: Any = field(repr=False)
    result: OptimizeResult = field(repr=False)

    @property
    def interrupted(self) -> bool:
        return self.message.startswith("interrupted")

    def to_dict(self) -> dict[str, Any]:
        """The ``result.json`` mapping (plain JSON types, exactly :data:`RESULT_KEYS`)."""
        return {
            "camera_to_world": np.asarray(self.cam2world, dtype=float).tolist(),
            "joints": None if self.joints is None else [float(q) for q in self.joints],
            "badness": _json_float(self.badness),
            "breakdown": {name: _json_float(v) for name, v in self.breakdown.items()},
            "feasible": bool(self.feasible),
            "worst_occluder": self.worst_occluder,
            "evaluations": int(self.evaluations),
            "seconds": float(self.seconds),
            "method": self.method,
            "seed": int(self.seed),
            "space": self.space,
            "scene": {"name": self.scene_name, "file": self.scene_file},
        }

    def to_json(self) -> str:
        """``result.json`` text (see :meth:`to_dict`)."""
        return json.dumps(self.to_dict(), indent=2, allow_nan=False)


def _json_float(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


@dataclass(frozen=True)
class SearchChoice:
    """The search :func:`plan` runs, each setting resolved by :func:`resolve_search`.

    bounds : (d, 2) box overriding the space's derived one, or ``None``.
    space_options : keyword options for the space (``distance_margin``, ...).
    from_scene : the settings taken from the scene's ``search`` section.
    """

    method: str
    space: str
    max_evals: int
    seed: int
    bounds: np.ndarray | None
    space_options: dict[str, Any]
    from_scene: frozenset[str]


def resolve_search(
    scene,
    *,
    method: str | None = None,
    space: str | None = None,
    max_evals: int | None = None,
    seed: int | None = None,
    bounds=None,
    space_options: dict[str, Any] | None = None,
) -> SearchChoice:
    """Each search setting from the caller (not ``None``), else from ``scene.search``,
    else the built-in default (:data:`DEFAULT_METHOD`, :data:`DEFAULT_SPACE`,
    :data:`DEFAULT_MAX_EVALS`, :data:`DEFAULT_SEED`, the space's own defaults).

    The scene's ``bounds`` are in the coordinates of its own space (``search.space``,
    else ``upright``) and apply only when that space is searched. Its
    ``distance_margin`` and ``max_rotation`` apply when the space searched takes them
    (keys of ``space_options`` win); a key the space does not take is an error unless
    the caller chose the space, when it is ignored.

    Raises
    ------
    SceneError
        (naming ``search.<key>``) for an unknown method or space name, or an option the
        space does not take, coming from the scene.
    ViewplanValueError
        for an unknown method or space name, a bad budget or seed given by the caller.
    """
    section = scene.search
    taken: set[str] = set()

    def pick(key: str, given, default):
        if given is not None:
            return given
        value = getattr(section, key)
        if value is None:
            return default
        taken.add(key)
        return value

    method = pick("method", method, DEFAULT_METHOD)
    space_chosen = space is not None
    space = pick("space", space, DEFAULT_SPACE)
    max_evals = check_max_evals(pick("max_evals", max_evals, DEFAULT_MAX_EVALS))
    seed = _check_seed(pick("seed", seed, DEFAULT_SEED))
    for key, name, lookup in (("method", method, get_method), ("space", space, get_space)):
        try:
            lookup(name)
        except ViewplanValueError as error:
            if key not in taken:
                raise
            raise SceneError(str(error), file=scene_file(scene), field=f"search.{key}") from None

    if bounds is None and section.bounds is not None and space == (section.space or DEFAULT_SPACE):
        bounds = np.asarray(section.bounds, dtype=float)
        taken.add("bounds")
    options = dict(space_options or {})
    takes = get_space(space).option_names()
    for key in ("distance_margin", "max_rotation"):
        value = getattr(section, key)
        if value is None or key in options:
            continue
        if key in takes:
            options[key] = value
            taken.add(key)
        elif not space_chosen:
            which = [name for name in space_names() if key in get_space(name).option_names()]
            raise SceneError(
                f"the {space} space takes no {key} (it applies to the {' and '.join(which)} "
                f"space{'s' if len(which) > 1 else ''}; set search.space)",
                file=scene_file(scene),
                field=f"search.{key}",
            )
    return SearchChoice(method, space, max_evals, seed, bounds, options, frozenset(taken))


def _check_seed(seed) -> int:
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ViewplanValueError(f"seed must be a non-negative integer, got {seed!r}")
    return int(seed)


def _check_scene_bounds(scene, choice: SearchChoice, robot) -> None:
    """The scene's ``search.bounds`` must have one ``[low, high]`` per space parameter."""
    names = get_space(choice.space).parameter_names(robot)
    if "bounds" in choice.from_scene and len(choice.bounds) != len(names):
        raise SceneError(
            f"has {len(choice.bounds)} [low, high] pair(s) but the {choice.space} space "
            f"has {len(names)} parameters ({', '.join(names)})",
            file=scene_file(scene),
            field="search.bounds",
        )


class _TimedObjective:
    """badness(params) through the evaluator, timing every call.

    Only the times are kept here: the driver's ``OptimizeResult.history`` is the one
    record of what was evaluated; ``seconds[i]`` belongs to its ``i``-th entry (the
    driver tells values in the order it evaluates them).
    """

    def __init__(self, evaluator, space: SearchSpace):
        self.evaluator = evaluator
        self.space = space
        self.seconds: list[float] = []
        self.start = time.perf_counter()

    def __call__(self, params: np.ndarray) -> float:
        evaluation = self.evaluator.evaluate(**self.space.to_candidate(params))
        self.seconds.append(time.perf_counter() - self.start)
        return float(evaluation.badness)


def plan(
    scene,
    *,
    method: str | None = None,
    space: str | None = None,
    max_evals: int | None = None,
    time_limit: float | None = None,
    seed: int | None = None,
    callback: Callable[[OptimizeResult], None] | None = None,
    batch: int = 1,
    bounds=None,
    method_options: dict[str, Any] | None = None,
    space_options: dict[str, Any] | None = None,
    check: bool = True,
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
    callback : called with the driver's intermediate ``OptimizeResult`` after each
        evaluation batch; raise ``StopIteration`` to stop early.
    batch : points asked of the driver at a time.
    bounds : (d, 2) box overriding the space's derived bounds.
    method_options, space_options : extra keyword options for the driver / space.
    check : probe the space first and refuse hopeless problems (unreachable
        everywhere, task visible nowhere) with a :class:`SceneError` (see
        :func:`check_space`).

    Raises ViewplanValueError for an unknown method or space, a bad budget, seed, time
    limit, bounds or option; SceneError for a bad value in the scene's ``search``
    section (naming ``search.<key>``) or a hopeless problem.

    Ctrl-C during the search stops it and returns the best plan so far (its
    ``message`` starts with "interrupted"); with nothing evaluated yet it re-raises.
    """
    choice = resolve_search(
        scene,
        method=method,
        space=space,
        max_evals=max_evals,
        seed=seed,
        bounds=bounds,
        space_options=space_options,
    )
    return run_search(
        scene,
        choice,
        time_limit=time_limit,
        callback=callback,
        batch=batch,
        method_options=method_options,
        check=check,
    )


def run_search(
    scene,
    choice: SearchChoice,
    *,
    time_limit: float | None = None,
    callback: Callable[[OptimizeResult], None] | None = None,
    batch: int = 1,
    method_options: dict[str, Any] | None = None,
    check: bool = True,
) -> Plan:
    """:func:`plan` with its settings already resolved by :func:`resolve_search`.

    For callers that need the resolved settings first (the command line sizes its
    progress line by ``choice.max_evals``); the other parameters are :func:`plan`'s.
    """
    from viewplan.evaluation.evaluator import Evaluator

    if time_limit is not None and not time_limit > 0:
        raise ViewplanValueError(f"time_limit must be positive seconds, got {time_limit}")
    driver_cls = get_method(choice.method)
    evaluator = Evaluator(scene)
    robot = evaluator.workcell.camera_robot
    _check_scene_bounds(scene, choice, robot)
    options = dict(choice.space_options)
    if choice.bounds is not None:
        options["bounds"] = choice.bounds
    search_space = make_space(choice.space, scene, robot, **options)
    if check:
        check_space(scene, evaluator, search_space)

    rng = np.random.default_rng(choice.seed)
    driver = driver_cls(search_space.bounds, rng=rng, **(method_options or {}))
    objective = _TimedObjective(evaluator, search_space)
    try:
        result = driver.run(
            objective,
            max_evals=choice.max_evals,
            time_limit=time_limit,
            callback=callback,
            batch=batch,
        )
    except KeyboardInterrupt:
        if not driver.history:
            raise
        result = driver.result("interrupted by user", time.perf_counter() - objective.start)
    if not result.history:
        raise ViewplanValueError(f"the search stopped before any evaluation ({result.message})")
    return _make_plan(scene, evaluator, search_space, objective, result, choice)


def _make_plan(scene, evaluator, search_space, objective, result, choice) -> Plan:
    evaluation = evaluator.evaluate(**search_space.to_candidate(result.x), full=True)
    joints = evaluation.joints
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
        message=result.message,
        history_params=np.array([x for x, _ in result.history]).reshape(result.nfev, -1),
        history_f=np.array([f for _, f in result.history], dtype=float),
        history_seconds=np.array(objective.seconds[: result.nfev]),
        evaluation=evaluation,
        result=result,
    )


def scene_file(scene) -> str | None:
    """The file a scene was loaded from, or ``None`` for one built in memory."""
    return None if scene.source is None else str(scene.source)


def probe_points(search_space: SearchSpace, n: int = PROBE_SAMPLES) -> np.ndarray:
    """(n, d) scrambled-Sobol points of the space's box (fixed seed: reproducible)."""
    sobol = qmc.Sobol(search_space.dim, scramble=True, rng=np.random.default_rng(12345))
    unit = sobol.random(n)
    low, high = search_space.bounds[:, 0], search_space.bounds[:, 1]
    return low + unit * (high - low)


def check_space(scene, evaluator, search_space: SearchSpace) -> None:
    """Refuse problems no search can solve, with one clear line.

    Probes :data:`PROBE_SAMPLES` Sobol points of the space in chunks through the
    vectorised cheap tests, stopping at the first chunk with a reachable point; then
    gives reachable points full evaluations until one sees some of the task (at most
    :data:`VISIBILITY_PROBES`). A solvable problem usually costs one chunk and one
    full evaluation.

    Raises SceneError (naming the scene file and ``camera.robot`` or ``task``) if no
    probe point is reachable by the camera robot inside the workspace, or if none of
    the reachable ones sees any of the task.
    """
    file = scene_file(scene)
    points = probe_points(search_space)
    reachable = _reachable_probes(scene, evaluator, search_space, points)
    if len(reachable) == 0:
        raise SceneError(
            f"camera robot {scene.camera.robot!r} can reach none of {len(points)} "
            f"probe poses of the {search_space.name} space inside the workspace "
            f"(box {np.round(search_space.bounds, 3).tolist()})",
            file=file,
            field="camera.robot",
        )
    step = max(1, len(reachable) // VISIBILITY_PROBES)
    tried = reachable[::step][:VISIBILITY_PROBES]
    for params in tried:
        evaluation = evaluator.evaluate(**search_space.to_candidate(params), full=True)
        if visible_fraction(evaluation) > VISIBLE_AT_ALL:
            return
    raise SceneError(
        f"the task is visible from none of {len(tried)} reachable probe poses of the "
        f"{search_space.name} space (is it enclosed by an obstacle?)",
        file=file,
        field="task",
    )


def _reachable_probes(scene, evaluator, search_space, points, chunk: int = 128) -> np.ndarray:
    """The first chunk of ``points`` (k, d) holding reachable ones, or (0, d)."""
    if search_space.name == "joints":
        return points[:chunk]
    for start in range(0, len(points), chunk):
        block = points[start : start + chunk]
        cheap = evaluator.evaluate_batch(search_space.to_cam2world(block))
        if np.any(cheap < scene.evaluator.infeasible):
            return block[cheap < scene.evaluator.infeasible]
    return points[:0]


def visible_fraction(evaluation) -> float:
    """Fraction (0..1) of the task silhouette inside the image and unoccluded."""
    details = evaluation.details
    clipped = details.get("visibility", {}).get("clipped_fraction", 1.0)
    hidden = details.get("occlusion", {}).get("occluded_fraction", 0.0)
    return (1.0 - float(clipped)) * (1.0 - float(hidden))
