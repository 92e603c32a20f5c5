"""Evaluations each optimiser needs to come within 1 % and 0.01 % of the known minimum.

Every registered viewplan driver runs side by side with the peers (nlopt's original
DIRECT, scipy's direct / shgo / dual_annealing / differential_evolution, and cma's own
IPOP restarts) in one process, on the Jones et al. (1993) test set. A run counts
evaluations until ``(f - f*) / |f*| <= 1 %`` and ``<= 0.01 %``; stochastic methods report
the median over the seeds (a run that never gets there within the budget counts as
infinitely many, so a median beyond the budget prints as "fail"; "(k/n)" says how many
seeds succeeded when not all did). Deterministic methods run once.

    python benchmarks/search_efficiency.py [--functions ...] [--methods ...]
        [--seeds 10] [--budget 2000] [--out benchmarks/results/search_efficiency.md]
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import scipy
import scipy.optimize

sys.path.insert(0, str(Path(__file__).parent))
import harness  # noqa: E402
from functions import FUNCTIONS, BenchmarkFunction  # noqa: E402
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
from provenance import provenance  # noqa: E402
from viewplan.optimize import methods  # noqa: E402

# The region searches assume f >= 0 unless told otherwise; these minima are negative.
DRIVER_OPTIONS = {"probabilistic": {"f_min": -math.inf}, "tree": {"f_min": -math.inf}}
DETERMINISTIC = {"scipy-direct", "nlopt ORIG_DIRECT", "scipy direct", "scipy shgo"}


def scipy_direct(recorder: Recorder, seed: int) -> None:
    scipy.optimize.direct(recorder, recorder.function.bounds, maxfun=recorder.budget + 1,
                          maxiter=recorder.budget + 1, len_tol=0.0, vol_tol=0.0)  # fmt: skip


def scipy_differential_evolution(recorder: Recorder, seed: int) -> None:
    scipy.optimize.differential_evolution(recorder, recorder.function.bounds, rng=seed)


PEERS: dict[str, Runner] = {
    "nlopt ORIG_DIRECT": nlopt_direct("GN_ORIG_DIRECT"),
    "scipy direct": scipy_direct,
    "scipy shgo": scipy_shgo(),
    "scipy dual_annealing": scipy_dual_annealing(tell_budget=False),
    "scipy differential_evolution": scipy_differential_evolution,
    "cma fmin2 (IPOP)": cma_ipop,
}


def measure(run: Runner, function: BenchmarkFunction, seeds: int, budget: int, stop: bool):
    """:func:`harness.measure` with gaps relative to ``|f*|``; ``stop``: see
    :class:`harness.Recorder`."""
    scale = abs(function.f_min)
    return harness.measure(run, lambda: Recorder(function, budget, scale, stop=stop), seeds)


def table(title: str, rows: dict, function_names: list[str], column: int) -> list[str]:
    lines = [f"### {title}", "", "| method | " + " | ".join(function_names) + " | seconds |"]
    lines.append("|" + "---|" * (len(function_names) + 2))
    for name, results in rows.items():
        cells = [cell(results[f][:, column]) for f in function_names]
        seconds = sum(results[f][:, -1].sum() for f in function_names)
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {seconds:.1f} |")
    return lines + [""]


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--functions", nargs="+", default=list(FUNCTIONS), choices=FUNCTIONS)
    parser.add_argument("--methods", nargs="+", default=None,
                        help="registered drivers and/or peers (default: all)")  # fmt: skip
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--budget", type=int, default=2000)
    parser.add_argument("--out", type=Path, default=Path(__file__).parent / "results" /
                        "search_efficiency.md")  # fmt: skip
    args = parser.parse_args(argv)

    runners = {name: run_driver(name, **DRIVER_OPTIONS.get(name, {})) for name in methods()}
    runners |= PEERS
    chosen = args.methods or list(runners)
    unknown = set(chosen) - set(runners)
    if unknown:
        parser.error(f"unknown methods {sorted(unknown)}; known: {sorted(runners)}")

    rows: dict[str, dict] = {}
    for name in chosen:
        seeds = 1 if name in DETERMINISTIC else args.seeds
        rows[name] = {}
        for f in args.functions:
            counts = measure(runners[name], FUNCTIONS[f], seeds, args.budget,
                             stop=name in PEERS)  # fmt: skip
            rows[name][f] = counts
            print(f"{name:30s} {f:16s} {cell(counts[:, 0]):>12s} {cell(counts[:, 1]):>12s}"
                  f" {counts[:, -1].sum():7.1f} s", flush=True)  # fmt: skip

    lines = [
        "# Search efficiency: evaluations to reach the known minimum",
        "",
        *provenance("search_efficiency.py", argv),
        "",
        f"Evaluations until (f - f\\*)/|f\\*| <= 1 % and <= 0.01 %; budget {args.budget} "
        f"per run; median over {args.seeds} seeds (0..{args.seeds - 1}) for stochastic "
        "methods, one run for deterministic ones (scipy-direct, nlopt ORIG_DIRECT, scipy "
        'direct, shgo). "fail": the median run did not get there within the budget; '
        '"(k/n)": only k of the n seeds did. Driver options: defaults, plus '
        f"{DRIVER_OPTIONS} where registered. Peers: scipy defaults (shgo, dual_annealing, "
        "differential_evolution; direct with len_tol = vol_tol = 0), cma.fmin2 on the unit "
        "cube with sigma0 0.3 and up to 9 IPOP restarts. seconds: CPU time (time.process_time) "
        "of all runs of that method on the listed functions (shared machine; indicative "
        "only).",
        "",
    ]
    for column, threshold in enumerate(THRESHOLDS):
        lines += table(f"Evaluations to within {threshold:.2%}", rows, args.functions, column)
    spent = "Evaluations spent (median; below the budget: the method stopped by itself or hit"
    lines += table(f"{spent} the 0.01 % target)", rows, args.functions, len(THRESHOLDS))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text("\n".join(lines))
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
