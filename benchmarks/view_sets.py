"""Set planning of K views on the inspection-coverage example, against K independent
single-view plans, side by side in one process.

For each seed: ``plan_views(scene, K, seed=seed)`` (greedy + joint refinement, the
scene's budget per view search) and K single-view ``plan(scene, seed=seed + i)`` runs
(i = 0 .. K-1, the same budget each) whose views are pooled. Reported: the union
coverage of the part's area, the evaluations, and the CPU time (``time.process_time``,
this process only) of each.

    taskset -c 1 python benchmarks/view_sets.py [--views 4] [--seeds 5]
        [--out benchmarks/results/view_sets.md]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

import viewplan
from provenance import provenance
from viewplan.planner import plan
from viewplan.view_sets import TaskSetEvaluator, plan_views

SCENE = Path(__file__).resolve().parents[1] / "examples" / "inspection_coverage.yaml"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--views", type=int, default=4)
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--out", default=None)
    args = parser.parse_args(argv)
    scene = viewplan.load_scene(SCENE)
    evaluator = TaskSetEvaluator(scene)
    rows = []
    for seed in range(args.seeds):
        start = time.process_time()
        together = plan_views(scene, args.views, seed=seed)
        set_cpu = time.process_time() - start
        start = time.process_time()
        singles = [plan(scene, seed=seed + i) for i in range(args.views)]
        single_cpu = time.process_time() - start
        pooled = [evaluator.view(p.cam2world, full=True) for p in singles]
        rows.append(
            (
                seed,
                together.coverage["channel"]["total"],
                together.evaluations,
                set_cpu,
                evaluator.union_fraction(pooled, 0),
                sum(p.evaluations for p in singles),
                single_cpu,
            )
        )
    table = np.array([row[1:] for row in rows])
    lines = [
        f"# Set planning: {args.views} views of examples/inspection_coverage.yaml",
        "",
        *provenance("view_sets.py", argv),
        "",
        "Run pinned to one core (`taskset -c 1`); CPU time is `time.process_time()`. "
        f"Budget per view search: the scene's `search.max_evals` "
        f"({scene.search.max_evals}); refinement searches get half.",
        "",
        "| seed | set: coverage | set: evaluations | set: CPU s | "
        f"{args.views} single plans: coverage | evaluations | CPU s |",
        "|---:|---:|---:|---:|---:|---:|---:|",
    ]
    for seed, *values in rows:
        lines.append(
            f"| {seed} | {values[0]:.3f} | {values[1]} | {values[2]:.1f} | "
            f"{values[3]:.3f} | {values[4]} | {values[5]:.1f} |"
        )
    median = np.median(table, axis=0)
    lines.append(
        f"| median | {median[0]:.3f} | {median[1]:.0f} | {median[2]:.1f} | "
        f"{median[3]:.3f} | {median[4]:.0f} | {median[5]:.1f} |"
    )
    text = "\n".join(lines) + "\n"
    if args.out:
        Path(args.out).write_text(text)
    sys.stdout.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
