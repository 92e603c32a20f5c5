"""What the evaluations-to-target benchmarks share: the counting recorder and the runners.

A *runner* ``run(recorder, seed)`` minimises ``recorder`` (a counted test function) with
one method; :func:`measure` runs it once per seed. ``search_efficiency.py`` (the Jones
set) and ``heldout.py`` (the held-out suite) differ only in their functions, their gap
scale and their table; the function objects need ``fun``, ``f_min``, ``bounds``, ``dim``.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.optimize

from viewplan.optimize import minimize

THRESHOLDS = (1e-2, 1e-4)  # relative gaps to the known minimum


class Done(Exception):
    """Raised by a stopping :class:`Recorder` once the budget or the last threshold is hit."""


class Recorder:
    """Counts calls of a test function; notes the first call meeting each threshold.

    The gap of a value is ``(f - f*) / scale``. ``stop=True`` makes it raise :class:`Done`
    instead of evaluating past the budget or after the tightest threshold, so peers that
    cannot be told a budget or a target stop there too. ``first`` holds the call counts
    (inf: not reached within the budget).
    """

    def __init__(self, function: Any, budget: int, scale: float, stop: bool = True):
        self.function, self.budget, self.scale, self.stop = function, budget, scale, stop
        self.count = 0
        self.first: list[float] = [math.inf] * len(THRESHOLDS)

    def __call__(self, x) -> float:
        if self.stop and (self.count >= self.budget or math.isfinite(self.first[-1])):
            raise Done
        self.count += 1
        value = float(self.function.fun(np.asarray(x, dtype=float)))
        gap = (value - self.function.f_min) / self.scale
        for i, threshold in enumerate(THRESHOLDS):
            if math.isinf(self.first[i]) and gap <= threshold and self.count <= self.budget:
                self.first[i] = self.count
        return value

    @property
    def target(self) -> float:
        """The value meeting the tightest threshold."""
        return self.function.f_min + THRESHOLDS[-1] * self.scale


Runner = Callable[[Recorder, int], None]


def measure(run: Runner, recorder_for: Callable[[], Recorder], seeds: int) -> np.ndarray:
    """(seeds, thresholds + 2) float: per seed the first-hit count of each threshold
    (inf = never), the evaluations spent (at most the budget) and the CPU seconds."""
    rows = []
    for seed in range(seeds):
        recorder = recorder_for()
        start = time.process_time()
        with contextlib.suppress(Done):
            run(recorder, seed)
        spent = min(recorder.count, recorder.budget)
        rows.append([*recorder.first, spent, time.process_time() - start])
    return np.array(rows, dtype=float)


def cell(counts: np.ndarray) -> str:
    """Median count over seeds, "fail" if beyond the budget, successes if not all."""
    median = float(np.median(counts))
    text = "fail" if math.isinf(median) else f"{median:.0f}"
    reached = int(np.isfinite(counts).sum())
    if reached in (0, len(counts)):
        return text
    return f"{text} ({reached}/{len(counts)})"


# -- runners --------------------------------------------------------------------
def run_driver(method: str, **options: Any) -> Runner:
    """A viewplan driver through :func:`viewplan.optimize.minimize`, told the budget and
    the target."""

    def run(recorder: Recorder, seed: int) -> None:
        minimize(recorder, recorder.function.bounds, method, max_evals=recorder.budget,
                 target=recorder.target, rng=seed, **options)  # fmt: skip

    return run


def nlopt_direct(algorithm: str) -> Runner:
    """nlopt's ``algorithm`` (e.g. ``"GN_DIRECT_L"``) from the box centre."""

    def run(recorder: Recorder, seed: int) -> None:
        import nlopt

        box = np.array(recorder.function.bounds)
        opt = nlopt.opt(getattr(nlopt, algorithm), recorder.function.dim)
        opt.set_lower_bounds(box[:, 0])
        opt.set_upper_bounds(box[:, 1])
        opt.set_min_objective(lambda x, grad: recorder(x))
        opt.set_maxeval(recorder.budget)
        opt.set_stopval(recorder.target)
        opt.optimize(box.mean(axis=1))

    return run


def scipy_shgo(sampling: str = "simplicial") -> Runner:
    def run(recorder: Recorder, seed: int) -> None:
        scipy.optimize.shgo(recorder, recorder.function.bounds, sampling_method=sampling)

    return run


def scipy_dual_annealing(tell_budget: bool) -> Runner:
    """scipy's dual_annealing, told the budget (``maxfun``) or left at its default."""

    def run(recorder: Recorder, seed: int) -> None:
        budget = {"maxfun": recorder.budget} if tell_budget else {}
        scipy.optimize.dual_annealing(recorder, recorder.function.bounds, rng=seed, **budget)

    return run


def cma_ipop(recorder: Recorder, seed: int) -> None:
    """cma.fmin2 on the unit cube, sigma0 0.3, up to 9 IPOP restarts."""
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
