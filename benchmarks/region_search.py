"""The region search alone against random sampling and DIRECT-L on the camera problem.

For the built-in demo and every example scene (``examples/*.yaml``), in the scene's
search space (``--space`` to override: upright, pose, joints), each method runs once per
seed with ``max(--budgets)`` evaluations; the best badness within each budget is read off
its history (no method's choices depend on the budget). Methods:

``region``        probabilistic, ``polish=False`` (the region search alone)
``paper``         probabilistic, the paper's form: ``transform="cap"``, ``margin=0``,
                  ``polish=False`` (linexp density with f_min)
``hybrid``        probabilistic with its defaults (region search + polish)
``random``        uniform samples
``direct-l``      nlopt ``GN_DIRECT_L`` (deterministic: one run serves every seed)

    taskset -c 1 python benchmarks/region_search.py [--seeds 10] [--budgets 250 1000]
        [--scenes demo examples/monitoring.yaml ...] [--methods region random direct-l]
        [--out benchmarks/results/region_search.md] [--first-seed 0] [--raw runs.json]
    python benchmarks/region_search.py --merge a.json b.json ... [--out ...]

``--raw`` writes every run's best per budget; ``--merge`` builds the table from such
files (runs split over processes by scene or ``--first-seed``) without running anything.

Reported: the median over the seeds of the best badness within each budget, and how many
seeds the region search beats random / DIRECT-L on (strictly lower badness).
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import json
import platform
import shlex
import sys
import time
from pathlib import Path

import numpy as np

import viewplan
from viewplan.optimize import minimize

METHODS = {
    "region": ("probabilistic", {"polish": False}),
    "paper": ("probabilistic", {"polish": False, "transform": "cap", "margin": 0.0}),
    "hybrid": ("probabilistic", {}),
    "random": ("random", {}),
    "tree": ("tree", {"polish": False}),
}
EXAMPLES = sorted(str(p) for p in Path("examples").glob("*.yaml"))


def scene_objective(name: str, space: str | None):
    """(fun, bounds) of a scene's badness over its search space (the planner's wiring).

    A scene of several tasks is planned as a view set; its objective here is the first
    greedy search of :func:`viewplan.plan_views`: the set badness B({v}) of one view
    serving every task, over the space aimed at the tasks' weighted centre.
    """
    from viewplan.settings import resolve_search
    from viewplan.spaces import make_space

    scene = viewplan.demo_scene() if name == "demo" else viewplan.load_scene(name)
    choice = resolve_search(scene, space=space)
    options = dict(choice.space_options)
    if choice.bounds is not None:
        options["bounds"] = choice.bounds
    if len(scene.task_list()) > 1:
        return _view_set_objective(scene, choice.space, options)
    from viewplan.evaluation.evaluator import Evaluator

    evaluator = Evaluator(scene)
    search_space = make_space(choice.space, scene, evaluator.workcell.camera_robot, **options)

    def fun(params: np.ndarray) -> float:
        return float(evaluator.evaluate(**search_space.to_candidate(params)).badness)

    return fun, search_space.bounds


def _view_set_objective(scene, space: str, options: dict):
    """(fun, bounds) of B({v}) for a scene of several tasks (see :func:`scene_objective`)."""
    from viewplan.spaces import make_space
    from viewplan.view_sets import TaskSetEvaluator, _weighted_centre

    evaluator = TaskSetEvaluator(scene)
    robot = evaluator.evaluators[0].workcell.camera_robot
    search_space = make_space(space, evaluator.scenes[0], robot, **options)
    search_space.target = _weighted_centre(evaluator)

    def fun(params: np.ndarray) -> float:
        view = evaluator.view(search_space.to_cam2world(params)[0])
        if not view.feasible:
            return float(view.badness[0])
        scores = evaluator.task_badness([view])
        return float(view.binary + np.dot(evaluator.weights, scores))

    return fun, search_space.bounds


def direct_l(fun, bounds, budget: int) -> np.ndarray:
    """Values in evaluation order of nlopt's DIRECT-L (deterministic)."""
    import nlopt

    values: list[float] = []

    def recorded(x, grad):
        value = fun(np.array(x)) if len(values) < budget else np.inf
        values.append(value)
        return value if np.isfinite(value) else 1e30

    opt = nlopt.opt(nlopt.GN_DIRECT_L, len(bounds))
    opt.set_lower_bounds(bounds[:, 0].tolist())
    opt.set_upper_bounds(bounds[:, 1].tolist())
    opt.set_min_objective(recorded)
    opt.set_maxeval(budget)
    with contextlib.suppress(nlopt.RoundoffLimited, RuntimeError):  # budget spent
        opt.optimize(bounds.mean(axis=1).tolist())
    return np.array(values[:budget])


def history(method: str, fun, bounds, budget: int, seed: int) -> np.ndarray:
    if method == "direct-l":
        return direct_l(fun, bounds, budget)
    name, options = METHODS[method]
    result = minimize(fun, bounds, name, max_evals=budget, rng=seed, **options)
    return np.array([f for _, f in result.history])


def best_within(values: np.ndarray, budget: int) -> float:
    return float(np.min(values[:budget])) if len(values) else np.inf


def run_all(args) -> dict[str, dict[str, list[list[float]]]]:
    """Every run's best per budget: ``raw[scene][method]`` (one row per seed, one
    column per budget; DIRECT-L one row)."""
    raw: dict[str, dict[str, list[list[float]]]] = {}
    top = max(args.budgets)
    for scene in args.scenes:
        fun, bounds = scene_objective(scene, args.space)
        for method in args.methods:
            start = time.process_time()
            first = args.first_seed
            seeds = [0] if method == "direct-l" else range(first, first + args.seeds)
            runs = [history(method, fun, bounds, top, seed) for seed in seeds]
            cpu = time.process_time() - start
            best = [[best_within(v, b) for b in args.budgets] for v in runs]
            raw.setdefault(scene, {})[method] = best
            print(scene, method, np.median(best, axis=0), f"{cpu:.0f}s CPU",
                  file=sys.stderr, flush=True)  # fmt: skip
    return raw


def merged(paths: list[str]) -> tuple[list[int], dict[str, dict[str, list[list[float]]]]]:
    """(budgets, raw) of several ``--raw`` files, the seeds of each method concatenated
    in file order (a deterministic method's repeated run is kept once)."""
    budgets: list[int] | None = None
    raw: dict[str, dict[str, list[list[float]]]] = {}
    for path in paths:
        data = json.loads(Path(path).read_text())
        if budgets not in (None, data["budgets"]):
            raise SystemExit(f"{path}: budgets {data['budgets']} differ from {budgets}")
        budgets = data["budgets"]
        for scene, methods in data["runs"].items():
            for method, rows in methods.items():
                kept = raw.setdefault(scene, {}).setdefault(method, [])
                if not (method == "direct-l" and kept):
                    kept.extend(rows)
    return budgets or [], raw


def table(budgets: list[int], raw: dict[str, dict[str, list[list[float]]]]) -> list[str]:
    """The results table: medians per scene, method and budget, and how many seeds the
    region search beats each other method on."""
    methods = list(dict.fromkeys(m for runs in raw.values() for m in runs))
    others = [m for m in methods if m != "region"]
    verdict = "region" in methods
    lines = [
        f"| scene | budget | {' | '.join(methods)} | "
        + " | ".join(f"region beats {m}" for m in others)
        + (" | region vs all |" if verdict else " |"),
        "|---|---:|" + "---:|" * (len(methods) + len(others)) + ("---|" if verdict else ""),
    ]  # fmt: skip
    for scene, runs in raw.items():
        seeds = max(len(rows) for rows in runs.values())
        shape = (seeds, len(budgets))
        best = {m: np.broadcast_to(np.array(rows), shape) for m, rows in runs.items()}
        for j, budget in enumerate(budgets):
            median = {m: float(np.median(best[m][:, j])) for m in best}
            cells = [f"{median[m]:.5f}" if m in best else "" for m in methods]
            if "region" in best:
                cells += [
                    f"{int(np.sum(best['region'][:, j] < best[m][:, j]))}/{seeds}"
                    if m in best else "" for m in others
                ]  # fmt: skip
                lost = [m for m in others if m in best and median[m] <= median["region"]]
                cells.append("loses to " + ", ".join(lost) if lost else "wins")
            lines.append(f"| {scene} | {budget:,} | {' | '.join(cells)} |")
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--budgets", type=int, nargs="+", default=[250, 1000])
    parser.add_argument("--scenes", nargs="+", default=["demo", *EXAMPLES])
    parser.add_argument("--space", default=None)
    parser.add_argument("--methods", nargs="+", default=["region", "random", "direct-l"])
    parser.add_argument("--out", default=None)
    parser.add_argument("--first-seed", type=int, default=0, help="seeds first..first+seeds-1")
    parser.add_argument("--raw", default=None, help="write every run's best per budget (JSON)")
    parser.add_argument(
        "--merge", nargs="+", default=None, help="no runs: the table of these --raw files"
    )
    args = parser.parse_args(argv)
    if args.merge:
        budgets, raw = merged(args.merge)
        seeds = "as merged"
    else:
        budgets, raw = args.budgets, run_all(args)
        seeds = f"{args.first_seed}..{args.first_seed + args.seeds - 1}"
    command = "python " + " ".join(shlex.quote(a) for a in [sys.argv[0], *(argv or sys.argv[1:])])
    text = "\n".join(
        [
            "# Region search alone vs random and DIRECT-L on the camera problem",
            "",
            f"Command: `taskset -c 1 {command}`  ",
            f"Date: {datetime.date.today()}, Python {platform.python_version()}, "
            f"{platform.machine()} (machine shared with other jobs); space: "
            f"{args.space or 'each scenes own'}; median best badness over seeds {seeds} "
            "(DIRECT-L is deterministic: one run).",
            "",
            *table(budgets, raw),
            "",
        ]
    )
    print(text)
    if args.raw:
        Path(args.raw).write_text(json.dumps({"budgets": budgets, "runs": raw}))
    if args.out:
        Path(args.out).write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
