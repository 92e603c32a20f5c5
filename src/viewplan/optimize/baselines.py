"""Conventional global baselines: ``random``, ``sobol`` and ``annealing``."""

from __future__ import annotations

import math
from typing import Any, cast

import numpy as np

from viewplan.errors import ViewplanValueError
from viewplan.optimize.api import Optimizer, check_positive
from viewplan.optimize.local import RestartingDescent
from viewplan.optimize.sequential import Search


class RandomSearch(Optimizer):
    """Independent uniform samples in the box (no options)."""

    def _configure(self) -> None:  # type: ignore[override]  # no options
        self._width = self._high - self._low

    def _ask(self, n: int) -> np.ndarray:
        # rng.uniform(low, high)'s numbers (low + (high - low) * u, u = rng.random()),
        # without its per-call argument checks
        points: np.ndarray = self._low + self._width * self.rng.random((n, self.dim))
        return points

    def _tell(self, xs: np.ndarray, fs: np.ndarray, tags: list[Any]) -> None:
        pass


class SobolSearch(Optimizer):
    """Scrambled Sobol' points (``scipy.stats.qmc.Sobol``, scrambling seeded from ``rng``).

    Points come in sequence order, drawn in blocks that end at a power-of-two count so
    the sequence keeps its balance properties there (no options).
    """

    def _configure(self) -> None:  # type: ignore[override]  # no options
        from scipy.stats import qmc  # scipy.stats is slow to import: only when used

        self.sequence = qmc.Sobol(self.dim, scramble=True, rng=self.rng)
        self.block = np.empty((0, self.dim))

    def _ask(self, n: int) -> np.ndarray:
        if len(self.block) < n:
            drawn = self.sequence.num_generated
            total = 2 ** math.ceil(math.log2(drawn + n - len(self.block)))
            self.block = np.vstack([self.block, self.sequence.random(total - drawn)])
        unit_points, self.block = self.block[:n], self.block[n:]
        return self.to_box(unit_points)

    def _tell(self, xs: np.ndarray, fs: np.ndarray, tags: list[Any]) -> None:
        pass


def _reflect_into_unit(points: np.ndarray) -> np.ndarray:
    """Fold (..., d) points into [0, 1]^d by mirror reflection at the faces."""
    folded = np.abs(points) % 2.0
    return cast(np.ndarray, np.where(folded > 1.0, 2.0 - folded, folded))


class SimulatedAnnealing(RestartingDescent):
    """Simulated annealing with a value-spread temperature and a self-tuned step.

    One chain in unit-cube coordinates. A proposal adds ``scale`` times a Gaussian (or
    Cauchy) vector to the current point and folds it back into the box by reflection. It
    is accepted with the Metropolis rule at temperature
    ``T_k = temperature * s * cooling**k``, where ``s`` is the standard deviation of every
    finite value seen so far (so the schedule is independent of the function's units) and
    ``k`` counts proposals since the last restart. ``scale`` follows the 1/5 success rule
    (x1.2 after an acceptance, x1.2**-0.25 after a rejection, capped at 0.5); once it
    falls below ``min_scale`` the chain has frozen and restarts, reheated, from a uniform
    ``rng`` point.

    Options
    -------
    x0 : (d,) start of the first chain (default: a uniform ``rng`` point).
    proposal : ``"gaussian"`` (default) or ``"cauchy"``.
    step : initial proposal scale, unit-cube units (default 0.1).
    temperature : initial temperature in units of the value spread (default 1.0).
    cooling : temperature factor per proposal, in (0, 1) (default 0.99).
    min_scale : proposal scale at which the chain restarts (default 1e-9).
    """

    def _configure(  # type: ignore[override]  # a driver's own options
        self,
        *,
        x0: Any = None,
        proposal: str = "gaussian",
        step: float = 0.1,
        temperature: float = 1.0,
        cooling: float = 0.99,
        min_scale: float = 1e-9,
    ) -> None:
        self.x0 = self.start_point(x0)
        if proposal not in ("gaussian", "cauchy"):
            raise ViewplanValueError(f"option proposal must be gaussian or cauchy: {proposal!r}")
        self.proposal = proposal
        self.step = check_positive("step", step)
        self.temperature = check_positive("temperature", temperature)
        if not 0 < cooling < 1:
            raise ViewplanValueError(f"option cooling must lie in (0, 1), got {cooling!r}")
        self.cooling = float(cooling)
        self.min_scale = check_positive("min_scale", min_scale)
        self._value_count, self._value_mean, self._value_m2 = 0, 0.0, 0.0

    def _observe(self, value: float) -> None:
        # Welford's running mean and variance of the finite values seen.
        if math.isfinite(value):
            self._value_count += 1
            delta = value - self._value_mean
            self._value_mean += delta / self._value_count
            self._value_m2 += delta * (value - self._value_mean)

    def _value_spread(self) -> float:
        return math.sqrt(self._value_m2 / self._value_count) if self._value_count > 1 else 0.0

    def _descend(self, point: np.ndarray) -> Search:
        """One annealing chain from ``point`` until its proposal scale freezes."""
        (value,) = yield point[None]
        self._observe(value)
        scale, heat = self.step, self.temperature
        while scale >= self.min_scale:
            if self.proposal == "gaussian":
                noise = self.rng.standard_normal(self.dim)
            else:
                noise = self.rng.standard_cauchy(self.dim)
            trial = _reflect_into_unit(point + scale * noise)
            (trial_value,) = yield trial[None]
            self._observe(trial_value)
            temperature = heat * self._value_spread()
            rise = trial_value - value if math.isfinite(value) else -math.inf
            accept = rise <= 0 or (
                temperature > 0 and self.rng.random() < math.exp(-rise / temperature)
            )
            if accept:
                point, value = trial, trial_value
                scale = min(1.2 * scale, 0.5)
            else:
                scale *= 1.2**-0.25
            heat *= self.cooling
