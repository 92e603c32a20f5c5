"""The contract every registered driver meets, parametrised over ``methods()``."""

from __future__ import annotations

import math

import numpy as np
import pytest

from viewplan.errors import ViewplanNotImplementedError, ViewplanValueError
from viewplan.optimize import Status, get_method, methods, minimize

BOUNDS = [(-2.0, 2.0), (-1.0, 3.0)]
CENTRE = np.array([0.3, -0.7])  # minimiser of the shifted sphere, off-centre in the box


def sphere(x: np.ndarray) -> float:
    return float(np.sum((x - CENTRE) ** 2))


# Value reached on the shifted sphere in 300 evaluations. Local drivers converge from
# their own starting point to near machine precision; pure samplers only get close
# (uniform sampling: P(no point within r of the centre) = (1 - pi r^2 / 16)^300, which is
# 0.3 % for r^2 = 0.1). Drivers not listed get the default.
TOLERANCE = {
    "gradient": 1e-8,
    "neldermead": 1e-8,
    "cma": 1e-8,
    "scipy-direct": 1e-8,
    "scipy-da": 1e-8,
    "probabilistic": 1e-6,  # region searches finish with a bounded local polish
    "tree": 1e-6,
    "scipy-de": 1e-3,
    "annealing": 5e-2,  # still warm after 300 steps: T = 0.99**300 = 5 % of the spread
    "random": 0.1,
    "sobol": 0.1,
}
DEFAULT_TOLERANCE = 1e-2

ALL = methods()


def counted(fun):
    """Wrap ``fun`` to record every point it is called with."""
    calls = []

    def wrapped(x):
        calls.append(np.array(x, dtype=float))
        return fun(x)

    wrapped.calls = calls
    return wrapped


@pytest.mark.parametrize("method", ALL)
def test_points_stay_inside_bounds(method):
    fun = counted(sphere)
    result = minimize(fun, BOUNDS, method, max_evals=120, rng=0)
    points = np.array([x for x, _ in result.history])
    box = np.array(BOUNDS)
    assert np.all(points >= box[:, 0]) and np.all(points <= box[:, 1])
    assert np.all(np.array(fun.calls) >= box[:, 0]) and np.all(np.array(fun.calls) <= box[:, 1])


@pytest.mark.parametrize("method", [m for m in ALL if get_method(m).asks_in_box])
def test_drivers_that_ask_in_the_box_stay_in_a_box_that_rounding_overshoots(method):
    # 0.3 + 1.0 * (0.9 - 0.3) > 0.9: a unit-cube face mapped to the box without clipping
    # leaves it; ask does not clip these drivers' points again
    bounds = [(0.3, 0.9), (-0.7, 0.3)]
    assert all(low + 1.0 * (high - low) > high for low, high in bounds)
    corner = np.array([0.9, 0.3])  # the minimiser, on the upper faces
    fun = counted(lambda x: float(np.sum((x - corner) ** 2)))
    minimize(fun, bounds, method, max_evals=150, rng=0)
    calls, box = np.array(fun.calls), np.array(bounds)
    assert np.all(calls >= box[:, 0]) and np.all(calls <= box[:, 1])


@pytest.mark.parametrize("method", ALL)
@pytest.mark.parametrize("budget", [1, 2, 7, 40])
def test_budget_never_exceeded(method, budget):
    fun = counted(sphere)
    result = minimize(fun, BOUNDS, method, max_evals=budget, rng=1)
    assert 1 <= result.nfev <= budget
    assert len(fun.calls) == result.nfev == len(result.history)


@pytest.mark.parametrize("method", ALL)
def test_ask_tell_by_hand(method):
    driver = get_method(method)(BOUNDS, rng=8)
    try:
        driver.ask(1)
    except ViewplanNotImplementedError as error:  # drivers that only run to completion
        assert "only through run" in str(error)
        return
    driver = get_method(method)(BOUNDS, rng=8)
    box = np.array(BOUNDS)
    told = 0
    for n in (1, 4, 3, 1, 2, 5):
        xs = driver.ask(n)
        assert xs.ndim == 2 and xs.shape[1] == 2 and 1 <= len(xs) <= n
        assert np.all(xs >= box[:, 0]) and np.all(xs <= box[:, 1])
        driver.tell(xs, [sphere(x) for x in xs])
        told += len(xs)
    assert len(driver.history) == told
    assert driver.best_f == min(f for _, f in driver.history)


@pytest.mark.parametrize("method", ALL)
def test_same_seed_same_history(method):
    first = minimize(sphere, BOUNDS, method, max_evals=60, rng=7)
    second = minimize(sphere, BOUNDS, method, max_evals=60, rng=np.random.default_rng(7))
    assert len(first.history) == len(second.history)
    for (x1, f1), (x2, f2) in zip(first.history, second.history, strict=True):
        np.testing.assert_array_equal(x1, x2)
        assert f1 == f2


@pytest.mark.parametrize("method", ALL)
def test_history_matches_function_and_result_is_its_best(method):
    result = minimize(sphere, BOUNDS, method, max_evals=80, rng=2)
    values = np.array([f for _, f in result.history])
    recomputed = np.array([sphere(x) for x, _ in result.history])
    np.testing.assert_array_equal(values, recomputed)
    assert result.fun == values.min()
    assert sphere(result.x) == result.fun
    assert result.success


@pytest.mark.parametrize("method", ALL)
def test_target_stops_at_first_point_reaching_it(method):
    # 1.0 is a tenth of the largest value on the box, reached quickly by everyone.
    result = minimize(sphere, BOUNDS, method, max_evals=500, target=1.0, rng=3)
    values = np.array([f for _, f in result.history])
    assert result.fun <= 1.0
    assert np.flatnonzero(values <= 1.0)[0] == result.nfev - 1
    assert "target" in result.message


@pytest.mark.parametrize("method", ALL)
def test_callback_stop_iteration_returns_best_so_far(method):
    seen = []

    def stop_after_five(intermediate):
        seen.append(intermediate.nfev)
        if intermediate.nfev >= 5:
            raise StopIteration

    result = minimize(sphere, BOUNDS, method, max_evals=100, rng=4, callback=stop_after_five)
    assert result.nfev == 5
    assert seen == [1, 2, 3, 4, 5]
    assert result.fun == min(f for _, f in result.history)
    assert "callback" in result.message


@pytest.mark.parametrize("method", ALL)
def test_nan_counts_as_infinity(method):
    def half_nan(x):
        return math.nan if x[0] > 1.0 else sphere(x)

    result = minimize(half_nan, BOUNDS, method, max_evals=100, rng=5)
    for x, f in result.history:
        assert f == (math.inf if x[0] > 1.0 else sphere(x))
    assert math.isfinite(result.fun) and result.x[0] <= 1.0


@pytest.mark.parametrize("method", ALL)
@pytest.mark.parametrize(
    "bounds",
    [[], [(1.0, 0.0)], [(0.0, 0.0)], [(0.0, 1.0, 2.0)], [(0.0, math.inf)], [(0.0, math.nan)]],
)
def test_bad_bounds_raise(method, bounds):
    with pytest.raises(ViewplanValueError):
        minimize(sphere, bounds, method, max_evals=10, rng=0)


@pytest.mark.parametrize("method", ALL)
def test_unknown_option_raises(method):
    with pytest.raises(ViewplanValueError, match="no_such_option"):
        minimize(sphere, BOUNDS, method, max_evals=10, rng=0, no_such_option=1)


def test_unknown_method_raises():
    with pytest.raises(ViewplanValueError, match="no-such-method"):
        minimize(sphere, BOUNDS, "no-such-method", max_evals=10)


@pytest.mark.parametrize("method", ALL)
def test_finds_minimum_of_shifted_sphere(method):
    result = minimize(sphere, BOUNDS, method, max_evals=300, rng=6)
    assert result.fun <= TOLERANCE.get(method, DEFAULT_TOLERANCE)


@pytest.mark.parametrize("method", ALL)
def test_every_result_says_why_it_stopped_by_its_status(method):
    assert minimize(sphere, BOUNDS, method, max_evals=30, rng=0).status is Status.MAX_EVALS
    reached = minimize(sphere, BOUNDS, method, max_evals=500, target=1.0, rng=3)
    assert reached.status is Status.TARGET

    def stop(intermediate):
        assert intermediate.status is Status.RUNNING
        raise StopIteration

    assert minimize(sphere, BOUNDS, method, max_evals=9, rng=0, callback=stop).status is (
        Status.CALLBACK
    )


@pytest.mark.parametrize("method", ALL)
def test_a_one_dimensional_box_works_or_is_refused_clearly(method):
    def parabola(x):
        return float((x[0] - 0.3) ** 2)

    try:
        result = minimize(parabola, [(-1.0, 2.0)], method, max_evals=100, rng=0)
    except ViewplanValueError as error:
        assert "dimensions, got 1" in str(error)
        return
    assert result.nfev == 100 and result.fun < 1e-2  # 100 samples of a 3-wide interval


@pytest.mark.parametrize("method", ALL)
@pytest.mark.parametrize("value", [None, "1.0", np.array([1.0, 2.0]), [0.5], -math.inf])
def test_a_value_that_is_not_a_real_number_is_named(method, value):
    with pytest.raises(ViewplanValueError, match="objective") as error:
        minimize(lambda x: value, BOUNDS, method, max_evals=10, rng=0)
    assert repr(value) in str(error.value) or "-inf" in str(error.value)


@pytest.mark.parametrize("method", ALL)
@pytest.mark.parametrize("rng", [-1, "abc", 1.5, True])
def test_a_bad_rng_is_refused(method, rng):
    with pytest.raises(ViewplanValueError, match="rng must be"):
        minimize(sphere, BOUNDS, method, max_evals=5, rng=rng)


@pytest.mark.parametrize("method", ALL)
def test_a_dimension_above_the_drivers_limit_is_refused_before_any_work(method):
    driver = get_method(method)
    if driver.max_dim is None:
        pytest.skip(f"{method} takes any dimension")
    with pytest.raises(ViewplanValueError, match=f"at most {driver.max_dim} dimensions"):
        minimize(sphere, [(0.0, 1.0)] * (driver.max_dim + 1), method, max_evals=5)
