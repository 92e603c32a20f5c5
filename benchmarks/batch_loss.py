"""Evaluations lost by asking the probabilistic search for batches of n points.

For each function of the Jones set listed and each seed, ``probabilistic`` runs with
``run(batch=n)`` (n points asked, then all told) for n = 1, 4, 8; reported: the median
evaluations to reach 1 % of the known minimum, and its ratio to n = 1.

    taskset -c 1 python benchmarks/batch_loss.py [--seeds 5] [--functions branin ...]
        [--polish] [--spread] [--out benchmarks/results/batch_loss.md]
"""

from __future__ import annotations

import argparse
import datetime
import platform
import shlex
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from functions import FUNCTIONS  # noqa: E402
from viewplan.optimize import get_method  # noqa: E402

BATCHES = (1, 4, 8)


def evaluations_to(
    function, batch: int, seed: int, polish: bool, budget: int, spread: bool = False
) -> float:
    target = function.f_min + 0.01 * abs(function.f_min)
    driver = get_method("probabilistic")(function.bounds, rng=seed, polish=polish, spread=spread)
    result = driver.run(function.fun, max_evals=budget, target=target, batch=batch)
    return float(result.nfev) if result.fun <= target else np.inf


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--functions", nargs="+", default=["branin", "hartmann3", "shekel5"])
    parser.add_argument("--polish", action="store_true")
    parser.add_argument("--spread", action="store_true", help="spread batches apart")
    parser.add_argument("--budget", type=int, default=1000)
    parser.add_argument("--out", default=None)
    args = parser.parse_args(argv)
    rows = []
    for name in args.functions:
        counts = {
            n: [evaluations_to(FUNCTIONS[name], n, s, args.polish, args.budget, args.spread)
                for s in range(args.seeds)]
            for n in BATCHES
        }  # fmt: skip
        medians = {n: float(np.median(c)) for n, c in counts.items()}
        cells = [f"{medians[n]:.0f} ({medians[n] / medians[1]:.2f}x)" for n in BATCHES]
        rows.append(f"| {name} | " + " | ".join(cells) + " |")
        print(rows[-1], file=sys.stderr, flush=True)
    command = "python " + " ".join(shlex.quote(a) for a in [sys.argv[0], *(argv or sys.argv[1:])])
    text = "\n".join([
        "# Batches: evaluations to 1 % of the minimum with ask(n)",
        "",
        f"Command: `taskset -c 1 {command}`  ",
        f"Date: {datetime.date.today()}, Python {platform.python_version()} (machine shared); "
        f"probabilistic, polish={'on' if args.polish else 'off'}, spread={args.spread}, "
        f"budget {args.budget}, "
        f"median over seeds 0..{args.seeds - 1}; ratio to n = 1 in brackets.",
        "",
        "| function | n = 1 | n = 4 | n = 8 |",
        "|---|---:|---:|---:|",
        *rows,
        "",
    ])  # fmt: skip
    print(text)
    if args.out:
        Path(args.out).write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
