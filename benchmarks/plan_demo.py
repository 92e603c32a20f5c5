"""Planning the built-in demo workcell with every registered driver, side by side.

For each method and seed, ``viewplan.plan(demo_scene(), method=..., seed=...)`` runs with
the same budget in this one process. Reported per method, as the median over the seeds:
the final plan's badness, the wall time of ``plan()`` (evaluator set-up, the space probe,
the search and the full re-evaluation of the winner), the evaluations used, the
evaluations until the run first reached its own final value, and the evaluations until it
first came within 1 % of the best badness any run of any method found ("fail" when the
median run never did within the budget; "(k/n)" counts the seeds that did).

    python benchmarks/plan_demo.py [--seeds 5] [--max-evals 300] [--methods ...]
        [--out benchmarks/results/plan_demo.md]

Pin to one core for the wall times (``taskset -c 0``); evaluation counts do not depend on
the machine.
"""

from __future__ import annotations

import argparse
import datetime
import math
import platform
import shlex
import sys
import time
from pathlib import Path

import numpy as np

import viewplan
from viewplan.optimize import methods
from viewplan.planner import plan
from viewplan.settings import DEFAULT_MAX_EVALS

REFERENCE = "probabilistic"
TOLERANCE = 0.01  # "reached the target": within 1 % of the best badness of any run


def first_reaching(values: np.ndarray, level: float) -> float:
    """1-based evaluation count at which the running minimum of ``values`` <= ``level``."""
    hits = np.flatnonzero(np.minimum.accumulate(values) <= level * (1 + 1e-9) + 1e-12)
    return float(hits[0] + 1) if len(hits) else math.inf


def run(method: str, seeds, max_evals: int, scene) -> list[dict]:
    rows = []
    for seed in seeds:
        start = time.perf_counter()
        result = plan(scene, method=method, max_evals=max_evals, seed=seed)
        seconds = time.perf_counter() - start
        rows.append(
            {
                "badness": result.badness,
                "seconds": seconds,
                "evaluations": result.evaluations,
                "to_own_final": first_reaching(result.history_f, result.history_f.min()),
                "history": result.history_f,
                "feasible": result.feasible,
            }
        )
    return rows


def count_cell(counts: list[float]) -> str:
    reached = sum(math.isfinite(c) for c in counts)
    median = float(np.median(counts))
    text = "fail" if not math.isfinite(median) else f"{median:.0f}"
    return text if reached == len(counts) else f"{text} ({reached}/{len(counts)})"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--max-evals", type=int, default=DEFAULT_MAX_EVALS)
    parser.add_argument("--methods", nargs="+", default=None)
    parser.add_argument("--out", default="benchmarks/results/plan_demo.md")
    args = parser.parse_args(argv)
    names = args.methods or methods()
    if REFERENCE in names:
        names = [REFERENCE] + [n for n in names if n != REFERENCE]
    scene = viewplan.demo_scene()
    seeds = range(args.seeds)
    results = {}
    for name in names:
        results[name] = run(name, seeds, args.max_evals, scene)
        print(f"{name}: done", file=sys.stderr)
    best = min(r["badness"] for rows in results.values() for r in rows)
    target = best * (1 + TOLERANCE)
    lines = [
        "# Planning the demo workcell: every driver, same budget",
        "",
        f"Command: `{' '.join(shlex.quote(a) for a in ['python', *sys.argv])}`  ",
        f"Date: {datetime.date.today()}, Python {platform.python_version()}, "
        f"{platform.machine()}; budget {args.max_evals} evaluations, seeds 0..{args.seeds - 1}, "
        "medians over the seeds.  ",
        f"Target for the last column: within {TOLERANCE:.0%} of the best badness any run "
        f"found ({best:.4g}), i.e. <= {target:.4g}.",
        "",
        "| method | final badness | feasible | wall time (s) | evaluations | "
        "evals to own final | evals to target |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for name, rows in results.items():
        lines.append(
            f"| {name} | {np.median([r['badness'] for r in rows]):.4g} "
            f"| {sum(r['feasible'] for r in rows)}/{len(rows)} "
            f"| {np.median([r['seconds'] for r in rows]):.2f} "
            f"| {np.median([r['evaluations'] for r in rows]):.0f} "
            f"| {np.median([r['to_own_final'] for r in rows]):.0f} "
            f"| {count_cell([first_reaching(r['history'], target) for r in rows])} |"
        )
    text = "\n".join(lines) + "\n"
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
