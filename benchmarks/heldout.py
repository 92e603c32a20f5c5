"""Held-out suite: evaluations to 1 % and 0.01 % of the minimum, each part of the search apart.

The functions of ``heldout_functions.py`` (never used for tuning) in one process for: the
region search alone (``probabilistic`` with ``polish=False``), the polish alone
(the hybrid's own polish component restarted from successive scrambled Sobol points),
the hybrid (``probabilistic`` defaults), the
``tree`` search, nlopt's DIRECT and DIRECT-L, scipy's shgo with its default
(simplicial) and Sobol sampling, scipy's dual_annealing, cma with IPOP restarts, and
uniform random sampling (the ``random`` driver).

A run counts evaluations until the gap ``(f - f*) / max(|f*|, 1)`` is <= 1 % and <= 0.01 %
(relative to |f*|, or absolute where |f*| < 1: most minima here are 0), and stops at
the 0.01 % target or the budget. Stochastic methods report the median over the seeds
(a run that never gets there counts as infinitely many, so a median beyond the budget
prints "fail"; "(k/n)" says how many seeds succeeded when not all did). Deterministic
methods (DIRECT, DIRECT-L, both shgo) run once. Each run's CPU time (time.process_time,
the function's own cost included) is recorded; the table gives the mean per run.

    python benchmarks/heldout.py [--functions ...] [--methods ...] [--seeds 10]
        [--budget 1000] [--out benchmarks/results/heldout.md]
"""

from __future__ import annotations

import argparse
import math
import pickle
import sys
from pathlib import Path

import numpy as np
from scipy.stats import qmc

sys.path.insert(0, str(Path(__file__).parent))
import harness  # noqa: E402
from harness import (  # noqa: E402
    THRESHOLDS,
    Recorder,
    Runner,
    cell,
    cma_ipop,
    nlopt_direct,
    run_driver,
    scipy_dual_annealing,
    scipy_shgo,
)
from heldout_functions import HELDOUT, HeldoutFunction  # noqa: E402
from provenance import provenance  # noqa: E402
from viewplan.optimize import minimize  # noqa: E402
from viewplan.optimize.polish import Polish  # noqa: E402


def multistart_polish(recorder: Recorder, seed: int) -> None:
    """The hybrid's own polish (:class:`viewplan.optimize.polish.Polish`, defaults: the
    BFGS + Nelder-Mead chain, 30 d evaluations) from successive scrambled Sobol points."""
    box = np.array(recorder.function.bounds)
    sobol = qmc.Sobol(recorder.function.dim, scramble=True, rng=seed)
    rng = np.random.default_rng(seed)
    while True:  # until the recorder raises Done
        start = qmc.scale(sobol.random(1), box[:, 0], box[:, 1])[0]
        polish = Polish(box, rng)
        polish.observe(1, recorder(start), start, spread=1.0, converged=True)
        while polish.active:  # the polish's ask and tell, as a region search calls them
            points, tags = polish.ask(1)
            xs = np.minimum(np.maximum(points, box[:, 0]), box[:, 1])  # the search clips
            polish.tell(xs, np.array([recorder(x) for x in xs]), tags)


METHODS: dict[str, Runner] = {
    "region only (probabilistic, polish=False)": run_driver("probabilistic", polish=False),
    "polish only (multistart polish from Sobol)": multistart_polish,
    "hybrid (probabilistic, defaults)": run_driver("probabilistic"),
    "tree": run_driver("tree"),
    "nlopt GN_DIRECT": nlopt_direct("GN_DIRECT"),
    "nlopt GN_DIRECT_L": nlopt_direct("GN_DIRECT_L"),
    "scipy shgo (simplicial)": scipy_shgo("simplicial"),
    "scipy shgo (sobol)": scipy_shgo("sobol"),
    "scipy dual_annealing": scipy_dual_annealing(tell_budget=True),
    "cma fmin2 (IPOP)": cma_ipop,
    "random": run_driver("random"),
}
SHORT = {  # column labels of the summary
    "region only (probabilistic, polish=False)": "region",
    "polish only (multistart polish from Sobol)": "polish",
    "hybrid (probabilistic, defaults)": "hybrid",
    "tree": "tree",
    "nlopt GN_DIRECT": "DIRECT",
    "nlopt GN_DIRECT_L": "DIRECT-L",
    "scipy shgo (simplicial)": "shgo",
    "scipy shgo (sobol)": "shgo-sobol",
    "scipy dual_annealing": "DA",
    "cma fmin2 (IPOP)": "cma",
    "random": "random",
}
DETERMINISTIC = {"nlopt GN_DIRECT", "nlopt GN_DIRECT_L", "scipy shgo (simplicial)",
                 "scipy shgo (sobol)"}  # fmt: skip


def measure(run: Runner, function: HeldoutFunction, seeds: int, budget: int) -> np.ndarray:
    """:func:`harness.measure` with gaps relative to ``max(|f*|, 1)``."""
    scale = max(abs(function.f_min), 1.0)
    return harness.measure(run, lambda: Recorder(function, budget, scale), seeds)


def median(counts: np.ndarray) -> float:
    return float(np.median(counts))


def table(rows: dict, names: list[str], column: int) -> list[str]:
    """Functions down, methods across; the fewest (median) evaluations in bold."""
    methods = list(rows)
    lines = ["| function | d | " + " | ".join(SHORT[m] for m in methods) + " |"]
    lines.append("|---|---|" + "---|" * len(methods))
    for f in names:
        medians = [median(rows[m][f][:, column]) for m in methods]
        best = min(medians)
        cells = [cell(rows[m][f][:, column]) for m in methods]
        cells = [f"**{c}**" if math.isfinite(best) and v == best else c
                 for c, v in zip(cells, medians, strict=True)]  # fmt: skip
        lines.append(f"| {f} | {HELDOUT[f].dim} | " + " | ".join(cells) + " |")
    return lines + [""]


def summary(rows: dict, names: list[str]) -> list[str]:
    """Per method: functions solved (median run) and won (fewest, ties shared) at each
    threshold, and the mean CPU seconds per run."""
    methods = list(rows)
    head = (
        "| method | "
        + " | ".join(f"solved {t:.2%} | fewest {t:.2%}" for t in THRESHOLDS)
        + " | mean CPU s per run |"
    )
    lines = [head, "|---|" + "---|" * (2 * len(THRESHOLDS) + 1)]
    for m in methods:
        cells = []
        for column in range(len(THRESHOLDS)):
            medians = {f: median(rows[m][f][:, column]) for f in names}
            best = {f: min(median(rows[k][f][:, column]) for k in methods) for f in names}
            solved = sum(math.isfinite(v) for v in medians.values())
            won = sum(math.isfinite(v) and v == best[f] for f, v in medians.items())
            cells += [str(solved), str(won)]
        seconds = np.mean(np.concatenate([rows[m][f][:, -1] for f in names]))
        lines.append(f"| {m} | " + " | ".join(cells) + f" | {seconds:.3f} |")
    return lines + [""]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--functions", nargs="+", default=list(HELDOUT), choices=HELDOUT)
    parser.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS)
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--budget", type=int, default=1000)
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results" /
                        "heldout.md")  # fmt: skip
    parser.add_argument("--raw", type=Path, default=None,
                        help="also save the per-run counts here (pickle)")  # fmt: skip
    parser.add_argument("--merge", type=Path, nargs="+", default=None,
                        help="write the table from --raw files of runs on disjoint function "
                        "subsets (same methods, seeds, budget) instead of running")  # fmt: skip
    args = parser.parse_args(argv)
    if args.merge:
        rows, runs, args.seeds, args.budget = merge(args.merge)
        args.functions = [f for f in HELDOUT if f in rows[next(iter(rows))]]
        write_table(rows, args, argv, runs)
        return

    # compile (or load) the triangulation's numba kernels outside the timed runs
    minimize(lambda x: float(np.sum(x**2)), [(0.0, 1.0)] * 3, "probabilistic", max_evals=40)
    rows: dict[str, dict[str, np.ndarray]] = {}
    for name in args.methods:
        seeds = 1 if name in DETERMINISTIC else args.seeds
        rows[name] = {}
        for f in args.functions:
            result = measure(METHODS[name], HELDOUT[f], seeds, args.budget)
            rows[name][f] = result
            cells = f"{cell(result[:, 0]):>12s} {cell(result[:, 1]):>12s}"
            print(f"{SHORT[name]:10s} {f:17s} {cells} {result[:, -1].mean():7.3f} s", flush=True)

    if args.raw:
        saved = {"rows": rows, "argv": argv or sys.argv[1:], "seeds": args.seeds,
                 "budget": args.budget}  # fmt: skip
        args.raw.write_bytes(pickle.dumps(saved))
    write_table(rows, args, argv, [])


def merge(paths: list[Path]) -> tuple[dict[str, dict[str, np.ndarray]], list[str], int, int]:
    """Rows of several --raw files (disjoint functions), each run's arguments, and the
    (common) seeds and budget."""
    rows: dict[str, dict[str, np.ndarray]] = {}
    runs = []
    for path in paths:
        saved = pickle.loads(path.read_bytes())
        runs.append(" ".join(saved["argv"]))
        for method, per_function in saved["rows"].items():
            rows.setdefault(method, {}).update(per_function)
    return rows, runs, saved["seeds"], saved["budget"]


def write_table(rows: dict, args: argparse.Namespace, argv: list[str] | None, runs: list[str]):
    args.methods = list(rows)
    stochastic = [SHORT[m] for m in args.methods if m not in DETERMINISTIC]
    parts = (
        ["The functions were run in separate processes on disjoint subsets (all methods of a "
         "function in one process), merged from their --raw files; the runs: "
         + "; ".join(f"`python benchmarks/heldout.py {r}`" for r in runs) + ".", ""]
        if runs else []
    )  # fmt: skip
    lines = [
        "# Held-out suite: evaluations to within 1 % and 0.01 % of the minimum",
        "",
        *provenance("heldout.py", argv),
        "",
        *parts,
        f"{len(args.functions)} functions of `benchmarks/heldout_functions.py` (never used "
        f"for tuning). A run stops at the 0.01 % target or after {args.budget} "
        "evaluations; the gap is (f - f\\*)/max(|f\\*|, 1). Cells: median evaluations "
        f"over seeds 0..{args.seeds - 1} for {', '.join(stochastic)}; one run for the "
        'deterministic DIRECT, DIRECT-L and shgo. "fail": the median run did not get '
        'there within the budget; "(k/n)": only k of the n seeds did. Bold: fewest. '
        "Options: viewplan defaults except `polish=False` for region; polish: "
        "`viewplan.optimize.polish.Polish` with its defaults (BFGS then Nelder-Mead, at "
        "most 30 d evaluations) started from each successive scrambled Sobol point; "
        "DIRECT / DIRECT-L: "
        "nlopt `GN_DIRECT` / `GN_DIRECT_L` with maxeval and stopval; shgo and "
        "dual_annealing: scipy defaults (dual_annealing maxfun = budget); cma.fmin2 on "
        "the unit cube, sigma0 0.3, up to 9 IPOP restarts; random: uniform samples. "
        "CPU time: time.process_time per run, function cost included.",
        "",
        "## Summary",
        "",
        "solved: functions whose median run reaches the threshold within the budget; "
        "fewest: functions where the method's median is the lowest (ties count for all).",
        "",
        *summary(rows, args.functions),
    ]
    for column, threshold in enumerate(THRESHOLDS):
        lines += [f"## Evaluations to within {threshold:.2%}", ""]
        lines += table(rows, args.functions, column)
    lines += ["## Evaluations spent (median; below the budget: stopped at the target or "
              "by itself)", ""]  # fmt: skip
    lines += table(rows, args.functions, len(THRESHOLDS))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
