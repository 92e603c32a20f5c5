"""Behaviour specific to the conventional drivers and the third-party adapters."""

from __future__ import annotations

import numpy as np
import pytest

from viewplan.errors import ViewplanNotImplementedError, ViewplanValueError
from viewplan.optimize import get_method, minimize
from viewplan.optimize.baselines import _reflect_into_unit


def rosenbrock(x):
    return float(100.0 * (x[1] - x[0] ** 2) ** 2 + (1.0 - x[0]) ** 2)


def test_gradient_starts_at_x0_and_probes_forward_by_the_relative_step():
    result = minimize(rosenbrock, [(-2, 2), (-1, 3)], "gradient", max_evals=3, x0=[0.5, 1.0])
    points = np.array([x for x, _ in result.history])
    # fd_step 1e-7 of the sides (4 and 4): probes 4e-7 along each axis.
    np.testing.assert_allclose(points, [[0.5, 1.0], [0.5 + 4e-7, 1.0], [0.5, 1.0 + 4e-7]])


def test_gradient_probes_backwards_on_the_upper_face():
    result = minimize(rosenbrock, [(0, 1), (0, 1)], "gradient", max_evals=3, x0=[1.0, 0.5])
    np.testing.assert_allclose(result.history[1][0], [1.0 - 1e-7, 0.5])


def test_gradient_converges_to_the_box_corner_when_the_minimum_is_outside():
    def bowl_outside(x):
        return float(np.sum((x - 3.0) ** 2))

    result = minimize(bowl_outside, [(0, 1), (0, 1)], "gradient", max_evals=200, rng=0)
    np.testing.assert_allclose(result.x, [1.0, 1.0])
    assert result.info["restarts"] >= 1  # converged at the corner, then restarted


def test_gradient_solves_a_quadratic_to_precision():
    def ellipse(x):
        return float((x[0] - 0.2) ** 2 + 10.0 * (x[1] + 0.4) ** 2)

    result = minimize(ellipse, [(-1, 1), (-1, 1)], "gradient", max_evals=400, x0=[0.9, 0.9])
    np.testing.assert_allclose(result.x, [0.2, -0.4], atol=1e-5)


def test_neldermead_first_simplex_is_x0_plus_a_tenth_of_each_side():
    result = minimize(rosenbrock, [(-2, 2), (-1, 3)], "neldermead", max_evals=3, x0=[0.0, 2.9])
    points = np.array([x for x, _ in result.history])
    # Second axis: 2.9 + 0.4 would leave the box, so that edge points inwards.
    np.testing.assert_allclose(points, [[0.0, 2.9], [0.4, 2.9], [0.0, 2.5]])


def test_neldermead_solves_rosenbrock_from_the_classic_start():
    result = minimize(rosenbrock, [(-2, 2), (-2, 2)], "neldermead", max_evals=400, x0=[-1.2, 1])
    np.testing.assert_allclose(result.x, [1.0, 1.0], atol=1e-4)


def test_neldermead_restarts_after_converging():
    def bowl(x):
        return float(np.sum(x**2))

    result = minimize(bowl, [(-1, 1)] * 3, "neldermead", max_evals=1500, rng=0)
    assert result.info["restarts"] >= 1 and result.fun < 1e-14


def test_sequential_driver_hands_out_a_batch_in_pieces():
    whole = get_method("gradient")([(0, 1)] * 3, rng=1)
    pieces = get_method("gradient")([(0, 1)] * 3, rng=1)
    start = whole.ask(1)
    np.testing.assert_array_equal(pieces.ask(5), start)  # the first batch is one point
    whole.tell(start, [1.0])
    pieces.tell(start, [1.0])
    probes = whole.ask(3)
    assert probes.shape == (3, 3)
    np.testing.assert_array_equal(np.vstack([pieces.ask(2).x, pieces.ask(2).x]), probes)
    with pytest.raises(ViewplanValueError, match="tell the values"):
        pieces.ask(1)


def test_reflection_folds_points_into_the_unit_interval():
    folded = _reflect_into_unit(np.array([0.3, 1.2, -0.3, 2.5, -1.75, 1.0]))
    np.testing.assert_allclose(folded, [0.3, 0.8, 0.3, 0.5, 0.25, 1.0])


@pytest.mark.parametrize("proposal", ["gaussian", "cauchy"])
def test_annealing_gets_near_the_minimum_of_a_bowl(proposal):
    def bowl(x):
        return float(np.sum((x - 0.6) ** 2))

    result = minimize(bowl, [(0, 1)] * 2, "annealing", max_evals=1500, rng=3, proposal=proposal)
    assert result.fun < 1e-4


@pytest.mark.parametrize(
    "options", [{"proposal": "uniform"}, {"cooling": 1.0}, {"step": 0}, {"x0": [2.0, 0.0]}]
)
def test_annealing_rejects_bad_option_values(options):
    with pytest.raises(ViewplanValueError):
        get_method("annealing")([(0, 1)] * 2, **options)


def test_sobol_points_stratify_every_axis():
    # A scrambled Sobol' sequence puts its first 2^m points one per interval of
    # width 2^-m along every axis.
    result = minimize(lambda x: 0.0, [(0, 1)] * 3, "sobol", max_evals=64, rng=5)
    points = np.array([x for x, _ in result.history])
    cells = np.floor(points * 64).astype(int)
    for axis in range(3):
        assert sorted(cells[:, axis]) == list(range(64))


def test_random_is_uniform_in_the_box():
    result = minimize(lambda x: 0.0, [(2, 4), (-1, 0)], "random", max_evals=4000, rng=5)
    points = np.array([x for x, _ in result.history])
    # The mean of 4000 uniforms has standard error side / sqrt(12 * 4000).
    np.testing.assert_allclose(points.mean(axis=0), [3.0, -0.5], atol=4 * 2 / np.sqrt(48000))


def test_random_draws_the_numbers_of_numpy_uniform():
    bounds = [(2.0, 4.0), (-1.0, 0.0), (-1e3, 7.5)]
    driver = get_method("random")(bounds, rng=3)
    asked = np.vstack([driver.ask(n).x for n in (1, 4, 2)])
    low, high = np.array(bounds).T
    expected = np.random.default_rng(3).uniform(low, high, size=(7, 3))
    np.testing.assert_array_equal(asked, expected)


@pytest.mark.parametrize("method", ["scipy-direct", "scipy-de", "scipy-da"])
def test_scipy_adapters_cannot_be_asked(method):
    with pytest.raises(ViewplanNotImplementedError, match="only through run"):
        get_method(method)([(0, 1)]).ask()


def test_scipy_direct_ignores_the_seed_and_spends_the_whole_budget():
    def bowl(x):
        return float(np.sum((x - 0.3) ** 2))

    first = minimize(bowl, [(0, 1)] * 2, "scipy-direct", max_evals=500, rng=1)
    second = minimize(bowl, [(0, 1)] * 2, "scipy-direct", max_evals=500, rng=2)
    assert first.nfev == 500 and first.history[0][0].tolist() == [0.5, 0.5]  # box centre
    assert [f for _, f in first.history] == [f for _, f in second.history]


def test_scipy_adapter_options_reach_scipy():
    plain = minimize(rosenbrock, [(-2, 2)] * 2, "scipy-direct", max_evals=50)
    original = minimize(
        rosenbrock, [(-2, 2)] * 2, "scipy-direct", max_evals=50, locally_biased=False
    )
    assert [x.tolist() for x, _ in plain.history] != [x.tolist() for x, _ in original.history]


def test_cma_restarts_with_a_doubled_population():
    pytest.importorskip("cma")

    def bowl(x):
        return float(np.sum(x**2))

    result = minimize(bowl, [(-1, 1)] * 2, "cma", max_evals=3000, rng=0)
    assert result.info["restarts"] >= 1 and result.fun < 1e-12
    # Default population in 2D: 4 + floor(3 ln 2) = 6, doubled at every restart.
    assert result.info["popsize"] == 6 * 2 ** result.info["restarts"]
