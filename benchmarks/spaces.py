"""The upright, pose and joints spaces side by side on the demo and every example scene.

For each scene, space, budget and seed, ``viewplan.plan(scene, space=..., max_evals=...,
seed=...)`` runs the default driver (probabilistic) in this process; reported per scene
and space, the median over the seeds of the final badness, and its ratio to the upright
space's median at the same budget (issue 9's goal: pose and joints within 1 %, ratio
<= 1.01, at 1,000 evaluations, median of 10 seeds).

Every run is appended to a JSON-lines file (``--runs``) as it ends, and runs already in
it are not repeated, so a long measurement can be resumed or grown (more seeds, a second
budget) and the table rebuilt from it alone (``--seeds 0``... read what is there).

    python benchmarks/spaces.py [--scenes demo examples/servoing.yaml ...]
        [--spaces upright pose joints] [--budgets 1000] [--seeds 10]
        [--seed-from 0] [--flat] [--runs benchmarks/results/spaces_runs.jsonl]
        [--out benchmarks/results/spaces.md]

``--flat`` searches the pose and joints spaces in one stage (the whole box, no staged
search) for comparison; its runs are kept apart (``"staged": false``). Pin it to one
core (``taskset -c 1``); badness values do not depend on the machine, CPU times do.

Scenes: the demo and ``examples/*.yaml`` except ``fixed_cameras.yaml`` (a fixed camera
has no robot: only the ``mount`` space applies); ``multi_task.yaml`` is planned as a view
set, so its first task alone is used (``scene.for_task(0)``).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
import viewplan  # noqa: E402
from provenance import provenance  # noqa: E402
from viewplan.planner import plan  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SKIPPED = {"fixed_cameras.yaml": "fixed camera (mount space only)"}
GOAL = 1.01  # within 1 % of the upright space's median


def scene_names() -> list[str]:
    """The demo and every example scene a camera robot searches in (see module doc)."""
    examples = sorted((ROOT / "examples").glob("*.yaml"))
    return ["demo"] + [f"examples/{p.name}" for p in examples if p.name not in SKIPPED]


def load(name: str):
    """The scene ``name`` ("demo" or a path under the repository), one task."""
    scene = viewplan.demo_scene() if name == "demo" else viewplan.load_scene(ROOT / name)
    return scene.for_task(0) if len(scene.task_list()) > 1 else scene


def run_key(scene: str, space: str, budget: int, seed: int, staged: bool) -> str:
    mode = "-" if space == "upright" else "staged" if staged else "flat"
    return f"{scene}|{space}|{budget}|{seed}|{mode}"


def read_runs(path: Path) -> dict[str, dict]:
    if not path.exists():
        return {}
    runs = [json.loads(line) for line in path.read_text().splitlines() if line.strip()]
    return {run["key"]: run for run in runs}


def one_run(scene_name: str, scene, space: str, budget: int, seed: int, staged: bool) -> dict:
    options = {} if space == "upright" else {"staged": staged}
    cpu = time.process_time()
    result = plan(scene, space=space, max_evals=budget, seed=seed, **options)
    return {
        "key": run_key(scene_name, space, budget, seed, staged),
        "scene": scene_name,
        "space": space,
        "budget": budget,
        "seed": seed,
        "staged": staged if space != "upright" else None,
        "badness": result.badness,
        "evaluations": result.evaluations,
        "stop": result.stop,
        "cpu": round(time.process_time() - cpu, 2),
    }


def landscape(scenes, samples: int = 1000) -> list[str]:
    """Markdown rows: per scene and space, the share of ``samples`` uniform points of the
    box (fixed seed) that are feasible (badness < the infeasible level) and that come
    within 2x and 1.1x of the best upright sample; and the median distance
    (unit cube) from a uniform point to the nearest of ``samples`` uniform samples, the
    resolution ``samples`` evaluations can have in 3-D and in 6-D."""
    from scipy.spatial import cKDTree

    from viewplan.evaluation.evaluator import Evaluator
    from viewplan.objective import badness_of
    from viewplan.optimize.api import to_box
    from viewplan.spaces import make_space

    header = ["scene", "space", "d", "feasible", "<= 2x optimum", "<= 1.1x optimum", "NN dist"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for name in scenes:
        scene = load(name)
        evaluator = Evaluator(scene)
        infeasible = scene.evaluator.infeasible
        values = {}
        for space_name in ("upright", "pose", "joints"):
            space = make_space(space_name, scene, evaluator.workcell.camera_robot)
            rng = np.random.default_rng(7)
            units = rng.random((samples, space.dim))
            values[space_name] = badness_of(evaluator, space, to_box(space.bounds, units))
            probes = rng.random((2000, space.dim))
            spacing = float(np.median(cKDTree(units).query(probes)[0]))
            values[space_name + "/nn"] = spacing
            values[space_name + "/d"] = space.dim
        best = float(np.min(values["upright"]))
        for space_name in ("upright", "pose", "joints"):
            v = values[space_name]
            row = [
                name,
                space_name,
                str(values[space_name + "/d"]),
                f"{np.mean(v < infeasible):.1%}",
                f"{np.mean(v <= 2 * best):.1%}",
                f"{np.mean(v <= 1.1 * best):.1%}",
                f"{values[space_name + '/nn']:.3f}",
            ]
            lines.append("| " + " | ".join(row) + " |")
        print("\n".join(lines[-3:]), flush=True)
    return lines


def ratio_cell(value: float | None, reference: float | None) -> str:
    """``value / reference`` to 4 decimals, marked '(over)' beyond the goal; '-' if missing."""
    if value is None or reference is None:
        return "-"
    ratio = value / reference
    return f"{ratio:.4f}" + ("" if ratio <= GOAL else " (over)")


def table(runs: dict[str, dict], scenes, spaces, budgets, staged: bool) -> list[str]:
    """Markdown rows: per scene and budget, each space's median badness (seeds), its ratio
    to the upright median, and to the best upright run of the scene (any seed, budget)."""
    others = [s for s in spaces if s != "upright"]
    header = ["scene", "evals", *[f"{s} (median)" for s in spaces]]
    header += [f"{s} / upright" for s in others] + [f"{s} / best upright" for s in others]
    header += ["seeds", "CPU s/run"]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for scene in scenes:
        upright = [r["badness"] for r in runs.values()
                   if r["scene"] == scene and r["space"] == "upright"]  # fmt: skip
        for budget in budgets:
            medians, counts, cpus = {}, [], []
            for space in spaces:
                mode = True if space == "upright" else staged
                chosen = [
                    r for r in runs.values()
                    if r["scene"] == scene and r["space"] == space and r["budget"] == budget
                    and (r["staged"] is None or r["staged"] == mode)
                ]  # fmt: skip
                if chosen:
                    medians[space] = statistics.median(r["badness"] for r in chosen)
                    counts.append(len(chosen))
                    cpus.append(statistics.median(r["cpu"] for r in chosen))
            if not medians:
                continue
            row = [scene, str(budget)]
            row += [f"{medians[s]:.4g}" if s in medians else "-" for s in spaces]
            references = (medians.get("upright"), min(upright, default=None))
            for reference in references:
                row += [ratio_cell(medians.get(space), reference) for space in others]
            row += ["/".join(map(str, counts)), "/".join(f"{c:.1f}" for c in cpus)]
            lines.append("| " + " | ".join(row) + " |")
    return lines


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenes", nargs="+", default=None)
    parser.add_argument("--spaces", nargs="+", default=["upright", "pose", "joints"])
    parser.add_argument("--budgets", nargs="+", type=int, default=[1000])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--seed-from", type=int, default=0, help="skip the seeds below")
    parser.add_argument("--flat", action="store_true", help="pose/joints in one stage")
    parser.add_argument("--runs", default="benchmarks/results/spaces_runs.jsonl")
    parser.add_argument("--out", default="benchmarks/results/spaces.md")
    parser.add_argument("--landscape", action="store_true", help="uniform-sample census too")
    args = parser.parse_args(argv)
    scenes = args.scenes or scene_names()
    runs_path = ROOT / args.runs
    runs = read_runs(runs_path)
    staged = not args.flat
    for budget in args.budgets:
        for seed in range(args.seed_from, args.seeds):
            for scene_name in scenes:
                scene = None
                for space in args.spaces:
                    key = run_key(scene_name, space, budget, seed, staged)
                    if key in runs:
                        continue
                    scene = scene or load(scene_name)
                    run = one_run(scene_name, scene, space, budget, seed, staged)
                    runs[key] = run
                    with runs_path.open("a") as stream:
                        stream.write(json.dumps(run) + "\n")
                    print(json.dumps(run), flush=True)
    lines = [
        "# Search spaces: upright, pose, joints",
        "",
        *provenance("spaces.py", argv),
        "",
        "Median final badness over the seeds (`seeds`: runs per space); CPU s/run: median",
        "CPU time of one `plan()` (evaluator set-up, probe, search, re-evaluation; a",
        "process's first run also compiles the numba kernels). '(over)': more than 1 %",
        "above the upright median; 'best upright': the lowest badness of all the scene's",
        "upright runs (every seed and budget), the upright space's optimum as far as known.",
        "",
        "## Pose and joints searched in stages (the default)",
        "",
        *table(runs, scenes, args.spaces, args.budgets, staged=True),
    ]
    if any(run["staged"] is False for run in runs.values()):
        lines += [
            "",
            "## Pose and joints searched in one stage (`staged=False`), for comparison",
            "",
            *table(runs, scenes, args.spaces, args.budgets, staged=False),
        ]
    if args.landscape:
        lines += ["", "## Why one stage fails: the boxes sampled uniformly", "", *landscape(scenes)]
    (ROOT / args.out).write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
