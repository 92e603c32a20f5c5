"""Thin adapters for third-party optimisers: scipy's DIRECT, DE, dual annealing; CMA-ES.

scipy.optimize and cma are imported inside the drivers, when a run starts.

scipy's global optimisers call the function themselves, so they cannot be asked and
told. :class:`ScipyAdapter` runs them inside :meth:`~ScipyAdapter.run` against a wrapped
function that records every evaluation in the history and raises an internal exception
when the budget, target, time limit or callback says stop. A subclass declares its
options with their defaults and writes one call. ``cma`` has its own ask/tell; it is listed only
when the optional ``cma`` package is installed and imported only when a run starts.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any, ClassVar, cast

import numpy as np

from viewplan.errors import ViewplanError, ViewplanNotImplementedError, ViewplanValueError
from viewplan.optimize.api import (
    Asked,
    Optimizer,
    OptimizeResult,
    Status,
    check_max_evals,
    check_time_limit,
)
from viewplan.optimize.sequential import Search, SequentialOptimizer


class _Stop(Exception):
    """Raised from inside the wrapped function to end a scipy run."""


class _Failed(Exception):
    """Carries an error of the objective through scipy (which turns ValueErrors of the
    function into its own messages)."""


class ScipyAdapter(Optimizer):
    """Base for drivers that run a scipy optimiser to completion inside :meth:`run`.

    Subclasses set ``defaults`` (every accepted option and its default value) and
    implement :meth:`_solve`. Only :meth:`run` (and so :func:`minimize`) works; ``ask``
    raises :class:`ViewplanValueError`. The stopping rules are the base class's, checked
    around every evaluation. A scipy run that ends by itself before the budget is spent
    ends the driver's run (its message says why). ``nit`` counts evaluations.
    """

    defaults: ClassVar[dict[str, Any]] = {}

    def _configure(self, **options: Any) -> None:
        unknown = set(options) - set(self.defaults)
        if unknown:
            known = ", ".join(sorted(self.defaults)) or "none"
            raise ViewplanValueError(
                f"{self.name}: unknown option(s) {', '.join(sorted(unknown))}; known: {known}"
            )
        self.options = {**self.defaults, **options}

    def _solve(self, objective: Callable[[np.ndarray], float], max_evals: int) -> str:
        """Run the scipy optimiser on ``objective``; return its stop message."""
        raise NotImplementedError

    def ask(self, n: int = 1) -> Asked:
        """Not available: scipy's optimisers call the function themselves."""
        raise ViewplanNotImplementedError(f"{self.name} runs only through run() or minimize()")

    def _tell(self, xs: np.ndarray, fs: np.ndarray, tags: list[Any]) -> None:
        pass  # the history and best point are all the bookkeeping an adapter needs

    def run(
        self,
        fun: Callable[[np.ndarray], Any],
        *,
        max_evals: Any,
        target: float | None = None,
        time_limit: Any = None,
        callback: Callable[[OptimizeResult], object] | None = None,
        batch: Any = 1,
        vectorized: bool = False,
    ) -> OptimizeResult:
        """Minimise ``fun`` with the scipy optimiser; same stopping rules as the base.

        ``batch`` is accepted for interface compatibility and ignored (scipy evaluates
        one point at a time here); with ``vectorized`` ``fun`` gets (1, d) points.
        """
        max_evals = check_max_evals(max_evals)
        time_limit = check_time_limit(time_limit)
        start = time.perf_counter()

        def objective(x: np.ndarray) -> float:
            if (stop := self.stop_before_evaluating(max_evals, time_limit, start)) is not None:
                raise _Stop(*stop)
            x = np.clip(np.asarray(x, dtype=float), self.bounds[:, 0], self.bounds[:, 1])
            self.nit += 1
            value = fun(x[None].copy()) if vectorized else [fun(x.copy())]
            try:
                self.tell(x[None], value)
            except ViewplanError as error:
                raise _Failed(error) from None
            if (stop := self.stop_after_telling(target, callback, start)) is not None:
                raise _Stop(*stop)
            return self.history[-1][1]

        try:
            try:
                message = f"{self.name} finished: {self._solve(objective, max_evals)}"
            except SystemError as error:  # scipy < 1.17's direct wraps what objective raised
                if not isinstance(error.__cause__, (_Stop, _Failed)):
                    raise
                raise error.__cause__ from None
            status = Status.BACKEND_FINISHED
        except _Stop as stop:
            status, message = stop.args
        except _Failed as failed:
            raise failed.args[0] from None
        return self.result(message, time.perf_counter() - start, status)


def _seed(rng: np.random.Generator) -> int:
    return int(rng.integers(2**31 - 1))


class ScipyDirect(ScipyAdapter):
    """``scipy.optimize.direct`` (DIRECT; locally biased DIRECT-L by default).

    ``len_tol`` and ``vol_tol`` are 0 so it runs until the budget is spent.

    Options
    -------
    locally_biased : DIRECT-L (True, default) or the original DIRECT (False).
    eps : minimal improvement for a rectangle to be potentially optimal (default 1e-4).
    """

    defaults: ClassVar[dict[str, Any]] = {"locally_biased": True, "eps": 1e-4}

    def _solve(self, objective: Callable[[np.ndarray], float], max_evals: int) -> str:
        import scipy.optimize

        result = scipy.optimize.direct(
            objective,
            scipy.optimize.Bounds(self.bounds[:, 0], self.bounds[:, 1]),
            maxfun=max_evals + 1,
            maxiter=max_evals + 1,  # every iteration evaluates; scipy allocates per iteration
            len_tol=0.0,
            vol_tol=0.0,
            **self.options,
        )
        return cast(str, result.message)


class ScipyDifferentialEvolution(ScipyAdapter):
    """``scipy.optimize.differential_evolution`` seeded from ``rng``.

    Options
    -------
    strategy : scipy's strategy name (default ``"best1bin"``).
    popsize : population size per dimension (default 15).
    mutation : scale or (low, high) dithering range (default (0.5, 1)).
    recombination : crossover probability (default 0.7).
    tol : relative convergence tolerance on the population values (default 0.01).
    polish : finish with L-BFGS-B (default True).
    """

    defaults: ClassVar[dict[str, Any]] = {
        "strategy": "best1bin",
        "popsize": 15,
        "mutation": (0.5, 1),
        "recombination": 0.7,
        "tol": 0.01,
        "polish": True,
    }

    def _solve(self, objective: Callable[[np.ndarray], float], max_evals: int) -> str:
        import scipy.optimize

        result = scipy.optimize.differential_evolution(
            objective, self.bounds, maxiter=10**9, rng=self.rng, **self.options
        )
        return cast(str, result.message)


class ScipyDualAnnealing(ScipyAdapter):
    """``scipy.optimize.dual_annealing`` seeded from ``rng``.

    Options
    -------
    initial_temp : initial temperature (default 5230).
    visit : visiting distribution parameter (default 2.62).
    accept : acceptance distribution parameter (default -5).
    restart_temp_ratio : reannealing threshold (default 2e-5).
    no_local_search : plain generalised annealing without local search (default False).
    """

    defaults: ClassVar[dict[str, Any]] = {
        "initial_temp": 5230.0,
        "visit": 2.62,
        "accept": -5.0,
        "restart_temp_ratio": 2e-5,
        "no_local_search": False,
    }

    def _solve(self, objective: Callable[[np.ndarray], float], max_evals: int) -> str:
        import scipy.optimize

        result = scipy.optimize.dual_annealing(
            objective, self.bounds, maxiter=10**9, maxfun=max_evals + 1, rng=self.rng,
            **self.options,
        )  # fmt: skip
        return cast(str, result.message[0] if isinstance(result.message, list) else result.message)


class CMAES(SequentialOptimizer):
    """CMA-ES through ``cma``'s own ask/tell, in unit-cube coordinates, with restarts.

    Each run starts at a uniform ``rng`` point (or ``x0``) with step ``sigma``; when
    ``cma`` reports a stop condition the search restarts from a new point, doubling
    the population each time if ``ipop`` (IPOP-CMA-ES). ``cma`` draws from numpy's
    global generator, which it seeds from ``rng``. Infinite values are told as a
    value worse than any finite one in the generation.

    Options
    -------
    x0 : (d,) first start point (default: a uniform ``rng`` point).
    sigma : initial step size, unit-cube units (default 0.3).
    popsize : initial population (default ``cma``'s 4 + 3 ln d).
    ipop : double the population at each restart (default True).
    """

    min_dim = 2
    dim_reason = "cma does not run one-dimensional problems"

    def _configure(  # type: ignore[override]  # a driver's own options
        self, *, x0: Any = None, sigma: float = 0.3, popsize: Any = None, ipop: bool = True
    ) -> None:
        self.x0 = self.start_point(x0)
        self.sigma = float(sigma)
        if not 0 < self.sigma <= 1:
            raise ViewplanValueError(f"option sigma must lie in (0, 1], got {sigma!r}")
        self.popsize = None if popsize is None else int(popsize)
        if self.popsize is not None and self.popsize < 2:
            raise ViewplanValueError(f"option popsize must be >= 2, got {popsize!r}")
        self.ipop = bool(ipop)
        self.restarts = 0
        self.current_popsize = 0

    def diagnostics(self) -> dict[str, Any]:
        return {"restarts": self.restarts, "popsize": self.current_popsize}

    def _search(self) -> Search:
        import cma  # optional extra: imported when a CMA-ES run starts

        start = self.x0 if self.x0 is not None else self.rng.random(self.dim)
        popsize = self.popsize
        while True:
            options = {"bounds": [0.0, 1.0], "seed": _seed(self.rng), "verbose": -9}
            if popsize is not None:
                options["popsize"] = popsize
            strategy = cma.CMAEvolutionStrategy(start, self.sigma, options)
            self.current_popsize = strategy.popsize
            while not strategy.stop():
                population = np.array(strategy.ask())
                values = yield population
                finite = values[np.isfinite(values)]
                worst = finite.max() + abs(finite.max()) + 1.0 if finite.size else 1.0
                strategy.tell(list(population), np.where(np.isfinite(values), values, worst))
            self.restarts += 1
            popsize = 2 * strategy.popsize if self.ipop else popsize
            start = self.rng.random(self.dim)
