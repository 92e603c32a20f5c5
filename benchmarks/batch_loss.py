"""Evaluations lost by asking the probabilistic search for batches of n points.

For each batch rule (``batch_rule`` of ``probabilistic``), each function of the Jones set
listed and each seed, the region search alone (``polish=False``) runs with
``run(batch=n)`` (n points asked, then all told) for n = 1, 4, 8; reported: the median
evaluations to reach 1 % of the known minimum, and its ratio to n = 1 (n = 1 does not
depend on the rule: it runs once). With ``--demo``, also ``viewplan.plan`` on the demo
scene (default driver and options, polish included) with ``batch=n``: the median final
badness at each of ``--demo-budgets``.

    taskset -c 1 python benchmarks/batch_loss.py [--seeds 10] [--functions branin ...]
        [--rules best spread believer liar] [--demo] [--demo-budgets 250 1000]
        [--out benchmarks/results/batch_loss.md]
"""

from __future__ import annotations

import argparse
import functools
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from functions import FUNCTIONS  # noqa: E402
from provenance import provenance  # noqa: E402
from viewplan.optimize import get_method  # noqa: E402
from viewplan.optimize.probabilistic import BATCH_RULES  # noqa: E402

BATCHES = (1, 4, 8)
JONES = ["branin", "goldstein-price", "six-hump-camel", "shubert", "hartmann3", "shekel5",
         "shekel7", "shekel10"]  # fmt: skip


def evaluations_to(name: str, batch: int, rule: str, seed: int, *, budget: int) -> float:
    """Evaluations of the region search alone to 1 % of ``name``'s minimum (inf: never)."""
    function = FUNCTIONS[name]
    target = function.f_min + 0.01 * abs(function.f_min)
    driver = get_method("probabilistic")(function.bounds, rng=seed, polish=False, batch_rule=rule)
    result = driver.run(function.fun, max_evals=budget, target=target, batch=batch)
    return float(result.nfev) if result.fun <= target else np.inf


def demo_badness(batch: int, rule: str, seed: int, *, budget: int) -> float:
    """Final badness of ``viewplan.plan`` on the demo scene with ``batch``."""
    import viewplan
    from viewplan.planner import plan

    scene = viewplan.demo_scene()
    options = {"batch_rule": rule}
    result = plan(scene, max_evals=budget, seed=seed, batch=batch, method_options=options)
    return float(result.badness)


def rows_for(
    label: str, measure: Callable[[int, str, int], float], rules: list[str], seeds: int,
    digits: int, ratio_of_counts: bool,
) -> list[str]:  # fmt: skip
    """Table rows of one function or scene: per rule, the median of ``measure(n, rule,
    seed)`` over the seeds for each n, with its ratio to n = 1."""
    single = float(np.median([measure(1, rules[0], s) for s in range(seeds)]))
    rows = []
    for rule in rules:
        medians = [single] + [
            float(np.median([measure(n, rule, s) for s in range(seeds)])) for n in BATCHES[1:]
        ]
        if ratio_of_counts:
            cells = [f"{m:.0f} ({m / single:.2f}x)" if np.isfinite(m / single) else f"{m:.0f}"
                     for m in medians]  # fmt: skip
        else:
            cells = [f"{m:.{digits}f}" for m in medians]
        rows.append(f"| {label} | {rule} | " + " | ".join(cells) + " |")
        print(rows[-1], file=sys.stderr, flush=True)
    return rows


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--functions", nargs="+", default=JONES, choices=list(FUNCTIONS))
    parser.add_argument("--rules", nargs="+", default=list(BATCH_RULES), choices=BATCH_RULES)
    parser.add_argument("--budget", type=int, default=1000)
    parser.add_argument("--demo", action="store_true", help="also the demo scene")
    parser.add_argument("--demo-budgets", nargs="+", type=int, default=[250, 1000])
    parser.add_argument("--out", default=None)
    args = parser.parse_args(argv)
    header = "| {} | rule | n = 1 | n = 4 | n = 8 |\n|---|---|---:|---:|---:|"
    lines = [
        "# Batches: the loss in evaluations with ask(n)",
        "",
        *provenance("batch_loss.py", argv),
        "",
        f"Region search alone (`probabilistic`, `polish=False`), budget {args.budget}: median "
        f"over seeds 0..{args.seeds - 1} of the evaluations to reach 1 % of the known "
        "minimum with `run(batch=n)` (n points asked, then all told); ratio to n = 1 in "
        "brackets ('inf': the median run did not get there). n = 1 is the same for every "
        "rule.",
        "",
        header.format("function"),
    ]
    for name in args.functions:
        lines += rows_for(
            name, functools.partial(evaluations_to, name, budget=args.budget),
            args.rules, args.seeds, 0, True,
        )  # fmt: skip
    for budget in args.demo_budgets if args.demo else []:
        lines += [
            "",
            f"Demo scene, `viewplan.plan(demo_scene(), max_evals={budget}, seed=s, "
            "batch=n, method_options={'batch_rule': rule})` (default driver, polish on): "
            f"median final badness over seeds 0..{args.seeds - 1}.",
            "",
            header.format(f"demo, {budget} evaluations"),
        ]
        lines += rows_for(
            "demo", functools.partial(demo_badness, budget=budget),
            args.rules, args.seeds, 4, False,
        )  # fmt: skip
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        Path(args.out).write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
