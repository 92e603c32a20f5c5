"""The compiled Nelder–Mead step against the numpy steps it replaces."""

from __future__ import annotations

import math

import numpy as np

from viewplan.optimize import local_kernels


def numpy_step(
    simplex: np.ndarray, values: np.ndarray, xtol: float, ftol: float
) -> tuple[np.ndarray, np.ndarray, bool, np.ndarray | None, np.ndarray | None]:
    """Order, convergence test, centroid and reflection, as numpy computed them."""
    order = values.argsort(kind="stable")
    simplex, values = simplex[order], values[order]
    converged = not math.isfinite(values[0]) or bool(
        np.abs(simplex[1:] - simplex[0]).max() <= xtol or values[-1] - values[0] <= ftol
    )
    if converged:
        return simplex, values, True, None, None
    centroid = simplex[:-1].sum(axis=0) / (len(simplex) - 1)
    return simplex, values, False, centroid, (2 * centroid - simplex[-1]).clip(0.0, 1.0)


def test_order_and_reflect_is_the_numpy_step_bit_for_bit():
    rng = np.random.default_rng(2)
    outcomes = set()
    for trial in range(3000):
        d = int(rng.integers(1, 7))
        simplex = rng.uniform(-0.3, 1.3, (d + 1, d)).clip(0.0, 1.0)
        if trial % 5 == 0:  # a nearly converged simplex
            simplex = simplex[0] + 1e-9 * rng.standard_normal((d + 1, d))
        values = np.round(rng.standard_normal(d + 1), int(rng.integers(0, 3)))  # ties
        values[rng.random(d + 1) < 0.1] = np.inf
        xtol, ftol = 1e-8, float(rng.choice([1e-14, 0.5]))
        want = numpy_step(simplex, values, xtol, ftol)
        centroid, reflected = np.full(d, np.nan), np.full(d, np.nan)
        converged = local_kernels.order_and_reflect(
            simplex, values, xtol, ftol, centroid, reflected
        )
        np.testing.assert_array_equal(simplex, want[0])
        np.testing.assert_array_equal(values, want[1])
        assert converged == want[2]
        if not converged:
            np.testing.assert_array_equal(centroid.view(np.int64), want[3].view(np.int64))
            np.testing.assert_array_equal(reflected.view(np.int64), want[4].view(np.int64))
        outcomes.add(converged)
    assert outcomes == {True, False}
