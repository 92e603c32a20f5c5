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
import contextlib
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
import scipy
import scipy.optimize

sys.path.insert(0, str(Path(__file__).parent))
from functions import FUNCTIONS, BenchmarkFunction  # noqa: E402
from provenance import provenance  # noqa: E402
from viewplan.optimize import methods, minimize  # noqa: E402

THRESHOLDS = (1e-2, 1e-4)
# The region searches assume f >= 0 unless told otherwise; these minima are negative.
DRIVER_OPTIONS = {"probabilistic": {"f_min": -math.inf}, "tree": {"f_min": -math.inf}}
DETERMINISTIC = {"scipy-direct", "nlopt ORIG_DIRECT", "scipy direct", "scipy shgo"}


class Done(Exception):
    """Raised by a stopping :class:`Recorder` once the budget or the last threshold is hit."""


class Recorder:
    """Counts calls of a benchmark function; notes the first call meeting each threshold.

    ``stop=True`` makes it raise :class:`Done` instead of evaluating past the budget or
    after the tightest threshold, for peers that cannot be told a budget or target.
    """

    def __init__(self, function: BenchmarkFunction, budget: int, stop: bool = False):
        self.function, self.budget, self.stop = function, budget, stop
        self.count = 0
        self.first: list[int | None] = [None] * len(THRESHOLDS)

    def __call__(self, x) -> float:
        if self.stop and (self.count >= self.budget or self.first[-1] is not None):
            raise Done
        self.count += 1
        value = float(self.function.fun(np.asarray(x, dtype=float)))
        gap = (value - self.function.f_min) / abs(self.function.f_min)
        for i, threshold in enumerate(THRESHOLDS):
            if self.first[i] is None and gap <= threshold and self.count <= self.budget:
                self.first[i] = self.count
        return value


def target(function: BenchmarkFunction) -> float:
    return function.f_min + THRESHOLDS[-1] * abs(function.f_min)


def run_driver(method: str) -> Callable[[Recorder, int], None]:
    def run(recorder: Recorder, seed: int) -> None:
        function = recorder.function
        options = DRIVER_OPTIONS.get(method, {})
        minimize(recorder, function.bounds, method, max_evals=recorder.budget,
                 target=target(function), rng=seed, **options)  # fmt: skip

    return run


def nlopt_orig_direct(recorder: Recorder, seed: int) -> None:
    import nlopt

    function = recorder.function
    box = np.array(function.bounds)
    opt = nlopt.opt(nlopt.GN_ORIG_DIRECT, function.dim)
    opt.set_lower_bounds(box[:, 0])
    opt.set_upper_bounds(box[:, 1])
    opt.set_min_objective(lambda x, grad: recorder(x))
    opt.set_maxeval(recorder.budget)
    opt.set_stopval(target(function))
    opt.optimize(box.mean(axis=1))


def scipy_direct(recorder: Recorder, seed: int) -> None:
    scipy.optimize.direct(recorder, recorder.function.bounds, maxfun=recorder.budget + 1,
                          maxiter=recorder.budget + 1, len_tol=0.0, vol_tol=0.0)  # fmt: skip


def scipy_shgo(recorder: Recorder, seed: int) -> None:
    scipy.optimize.shgo(recorder, recorder.function.bounds)


def scipy_dual_annealing(recorder: Recorder, seed: int) -> None:
    scipy.optimize.dual_annealing(recorder, recorder.function.bounds, rng=seed)


def scipy_differential_evolution(recorder: Recorder, seed: int) -> None:
    scipy.optimize.differential_evolution(recorder, recorder.function.bounds, rng=seed)


def cma_ipop(recorder: Recorder, seed: int) -> None:
    import cma

    box = np.array(recorder.function.bounds)
    rng = np.random.default_rng(seed)
    cma.fmin2(
        lambda u: recorder(box[:, 0] + np.asarray(u) * (box[:, 1] - box[:, 0])),
        lambda: rng.random(len(box)),
        0.3,
        {"bounds": [0, 1], "seed": seed + 1, "verbose": -9, "maxfevals": recorder.budget},
        restarts=9,
        incpopsize=2,
    )


PEERS: dict[str, Callable[[Recorder, int], None]] = {
    "nlopt ORIG_DIRECT": nlopt_orig_direct,
    "scipy direct": scipy_direct,
    "scipy shgo": scipy_shgo,
    "scipy dual_annealing": scipy_dual_annealing,
    "scipy differential_evolution": scipy_differential_evolution,
    "cma fmin2 (IPOP)": cma_ipop,
}


def measure(run, function: BenchmarkFunction, seeds: int, budget: int, stop: bool):
    """Per seed, the first-hit count of each threshold (inf = never) and the evaluations
    spent: (seeds, thresholds + 1) float; and the seconds taken."""
    counts = []
    start = time.perf_counter()
    for seed in range(seeds):
        recorder = Recorder(function, budget, stop=stop)
        with contextlib.suppress(Done):
            run(recorder, seed)
        first = [math.inf if n is None else n for n in recorder.first]
        counts.append([*first, min(recorder.count, budget)])
    return np.array(counts, dtype=float), time.perf_counter() - start


def cell(counts: np.ndarray) -> str:
    """Median count over seeds, "fail" if beyond the budget, successes if not all."""
    median = float(np.median(counts))
    text = "fail" if math.isinf(median) else f"{median:.0f}"
    reached = int(np.isfinite(counts).sum())
    if reached in (0, len(counts)):
        return text
    return f"{text} ({reached}/{len(counts)})"


def table(title: str, rows: dict, function_names: list[str], column: int) -> list[str]:
    lines = [f"### {title}", "", "| method | " + " | ".join(function_names) + " | seconds |"]
    lines.append("|" + "---|" * (len(function_names) + 2))
    for name, results in rows.items():
        cells = [cell(results[f][0][:, column]) for f in function_names]
        seconds = sum(results[f][1] for f in function_names)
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

    runners = {name: run_driver(name) for name in methods()} | PEERS
    chosen = args.methods or list(runners)
    unknown = set(chosen) - set(runners)
    if unknown:
        parser.error(f"unknown methods {sorted(unknown)}; known: {sorted(runners)}")

    rows: dict[str, dict] = {}
    for name in chosen:
        seeds = 1 if name in DETERMINISTIC else args.seeds
        rows[name] = {}
        for f in args.functions:
            counts, seconds = measure(runners[name], FUNCTIONS[f], seeds, args.budget,
                                      stop=name in PEERS)  # fmt: skip
            rows[name][f] = (counts, seconds)
            print(f"{name:30s} {f:16s} {cell(counts[:, 0]):>12s} {cell(counts[:, 1]):>12s}"
                  f" {seconds:7.1f} s", flush=True)  # fmt: skip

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
        "cube with sigma0 0.3 and up to 9 IPOP restarts. seconds: wall time of all runs "
        "of that method on the listed functions (shared machine; indicative only).",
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
