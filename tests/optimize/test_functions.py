"""The benchmark functions against minimisers and minima from the literature."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.optimize

_spec = importlib.util.spec_from_file_location(
    "benchmark_functions", Path(__file__).parents[2] / "benchmarks" / "functions.py"
)
functions = sys.modules["benchmark_functions"] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(functions)
FUNCTIONS = functions.FUNCTIONS

# Global minimisers and minima as published (Dixon & Szego 1978; Jones et al. 1993;
# Ali, Khompatraporn & Zabinsky 2005), with the precision they are printed to.
LITERATURE = {
    "branin": ([(-np.pi, 12.275), (np.pi, 2.275), (9.42478, 2.475)], 0.397887, 1e-6),
    "goldstein-price": ([(0.0, -1.0)], 3.0, 1e-12),
    "six-hump-camel": ([(0.0898, -0.7126), (-0.0898, 0.7126)], -1.0316, 1e-4),
    "shubert": (
        [(-7.0835, 4.8580), (-7.0835, -7.7083), (-1.4251, -7.0835), (5.4828, 4.8580)],
        -186.7309,
        1e-2,
    ),
    "hartmann3": ([(0.114614, 0.555649, 0.852547)], -3.86278, 1e-5),
    "hartmann6": ([(0.20169, 0.150011, 0.476874, 0.275332, 0.311652, 0.6573)], -3.32237, 1e-5),
    "shekel5": ([(4.00003715, 4.00013327, 4.00003715, 4.00013327)], -10.1532, 1e-4),
    "shekel7": ([(4.00057291, 4.00068936, 3.99948971, 3.99960616)], -10.4029, 1e-4),
    "shekel10": ([(4.00074671, 4.00059326, 3.99966290, 3.99950981)], -10.5364, 1e-4),
}


def test_every_function_has_literature_values():
    assert set(LITERATURE) == set(FUNCTIONS)


@pytest.mark.parametrize("name", sorted(LITERATURE))
def test_value_at_the_published_minimisers(name):
    minimisers, f_min, tol = LITERATURE[name]
    function = FUNCTIONS[name]
    assert function.f_min == pytest.approx(f_min, abs=tol)
    for x in minimisers:
        assert float(function.fun(np.array(x))) == pytest.approx(f_min, abs=tol)


@pytest.mark.parametrize("name", sorted(LITERATURE))
def test_published_minimiser_is_a_local_minimum_of_value_f_min(name):
    # Polishing from the printed minimiser must not find anything lower than f_min.
    minimisers, f_min, tol = LITERATURE[name]
    function = FUNCTIONS[name]
    polished = scipy.optimize.minimize(
        lambda x: float(function.fun(x)), minimisers[0], method="L-BFGS-B", bounds=function.bounds
    )
    assert polished.fun == pytest.approx(function.f_min, abs=max(tol, 1e-6 * abs(f_min)))


@pytest.mark.parametrize("name", sorted(LITERATURE))
def test_no_sample_beats_f_min_and_functions_vectorise(name):
    function = FUNCTIONS[name]
    box = np.array(function.bounds)
    points = np.random.default_rng(0).uniform(box[:, 0], box[:, 1], size=(20000, function.dim))
    values = function.fun(points)
    assert values.shape == (20000,)
    assert values.min() >= function.f_min - 1e-4 * abs(function.f_min)
    np.testing.assert_allclose(values[:5], [float(function.fun(x)) for x in points[:5]])
    assert function.fun(points.reshape(100, 200, -1)).shape == (100, 200)
