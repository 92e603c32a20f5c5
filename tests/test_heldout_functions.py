"""The held-out benchmark functions against the minima and minimisers published for them."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.optimize

_spec = importlib.util.spec_from_file_location(
    "heldout_functions", Path(__file__).parents[1] / "benchmarks" / "heldout_functions.py"
)
heldout = sys.modules["heldout_functions"] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(heldout)
HELDOUT = heldout.HELDOUT

# Published minimum, one published minimiser, and the precision both are printed to
# (Surjanovic & Bingham's Virtual Library of Simulation Experiments; Jamil & Yang 2013;
# De Jong 1975 for the foxholes).
LITERATURE = {
    "beale": (0.0, (3, 0.5), 1e-12),
    "booth": (0.0, (1, 3), 1e-12),
    "matyas": (0.0, (0, 0), 1e-12),
    "easom": (-1.0, (np.pi, np.pi), 1e-12),
    "holder_table": (-19.2085, (8.05502, 9.66459), 1e-4),
    "eggholder": (-959.6407, (512, 404.2319), 1e-4),
    "bukin6": (0.0, (-10, 1), 1e-12),
    "cross_in_tray": (-2.06261, (1.3491, -1.3491), 1e-5),
    "foxholes": (0.998004, (-31.97833, -31.97833), 1e-6),
    "levy13": (0.0, (1, 1), 1e-12),
    "michalewicz2": (-1.8013, (2.20, 1.57), 1e-4),
    "mccormick": (-1.9133, (-0.54719, -1.54719), 1e-4),
    "three_hump_camel": (0.0, (0, 0), 1e-12),
    "rastrigin3": (0.0, (0, 0, 0), 1e-12),
    "ackley3": (0.0, (0, 0, 0), 1e-12),
    "schwefel3": (0.0, (420.9687,) * 3, 1e-3),
    "levy4": (0.0, (1,) * 4, 1e-12),
    "colville": (0.0, (1,) * 4, 1e-12),
    "powell4": (0.0, (0,) * 4, 1e-12),
    "rosenbrock4": (0.0, (1,) * 4, 1e-12),
    "dixon_price4": (0.0, (1, 2**-0.5, 2**-0.75, 2**-0.875), 1e-12),
    "perm4": (0.0, (1, 2, 3, 4), 1e-12),
    "styblinski_tang5": (-39.16599 * 5, (-2.903534,) * 5, 1e-3),
    "michalewicz5": (-4.687658, (2.202906, 1.570796, 1.284992, 1.923058, 1.720470), 1e-6),
    "zakharov5": (0.0, (0,) * 5, 1e-12),
    "griewank5": (0.0, (0,) * 5, 1e-12),
    "trid6": (-50.0, (6, 10, 12, 12, 10, 6), 1e-12),
    "ackley6": (0.0, (0,) * 6, 1e-12),
}


def test_suite_is_twenty_plus_functions_in_2_to_6_d():
    assert set(HELDOUT) == set(LITERATURE)
    assert len(HELDOUT) >= 20
    assert {f.dim for f in HELDOUT.values()} == {2, 3, 4, 5, 6}


@pytest.mark.parametrize("name", sorted(LITERATURE))
def test_minimum_as_published(name):
    function = HELDOUT[name]
    published, point, precision = LITERATURE[name]
    scale = max(1.0, abs(published))
    assert abs(function.f_min - published) <= precision * scale
    # the published minimiser (printed digits) gives the published value
    at_point = float(function.fun(np.array(point, dtype=float)))
    assert abs(at_point - published) <= 10 * precision * scale
    box = np.array(function.bounds)
    for x in np.array(function.argmin, dtype=float):
        assert np.all((box[:, 0] <= x) & (x <= box[:, 1]))
        assert abs(float(function.fun(x)) - function.f_min) <= 1e-9 * scale
        # a local search from the minimiser finds nothing lower: it is a minimum
        local = scipy.optimize.minimize(
            function.fun, x, method="Nelder-Mead", bounds=box,
            options={"xatol": 1e-10, "fatol": 1e-14, "maxfev": 2000},
        )  # fmt: skip
        assert local.fun >= function.f_min - 1e-9 * scale


@pytest.mark.parametrize("name", sorted(LITERATURE))
def test_random_points_not_below_minimum(name):
    function = HELDOUT[name]
    box = np.array(function.bounds)
    rng = np.random.default_rng(0)
    points = box[:, 0] + rng.random((20_000, function.dim)) * (box[:, 1] - box[:, 0])
    values = function.fun(points)
    assert values.shape == (20_000,)
    assert values.min() >= function.f_min - 1e-9 * max(1.0, abs(function.f_min))
    # vectorised and pointwise evaluation agree
    assert np.allclose(values[:5], [float(function.fun(p)) for p in points[:5]], rtol=1e-12)
