"""The shared optimizer base: registry, validation, ask/tell bookkeeping, run loop."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest

from viewplan.errors import ViewplanValueError
from viewplan.optimize import api
from viewplan.optimize.api import Optimizer, check_bounds, methods, minimize, register
from viewplan.spaces import get_space, space_names


class Scripted(Optimizer):
    """Proposes a fixed list of points in turn (test double)."""

    def _configure(self, *, points=((0.0, 0.0),)):
        self.points = np.asarray(points, dtype=float)
        self.told: list[float] = []

    def _ask(self, n):
        start = (self.nit * n) % len(self.points)
        return np.take(self.points, range(start, start + n), axis=0, mode="wrap")

    def _tell(self, xs, fs, tags):
        self.told.extend(fs.tolist())


@pytest.fixture
def registry(monkeypatch):
    """A private copy of the registry, so test drivers do not leak into methods()."""
    methods()  # load the built-in drivers first
    monkeypatch.setattr(api._DRIVERS, "_classes", dict(api._DRIVERS._classes))
    return api._DRIVERS


def test_methods_lists_the_conventional_drivers_sorted():
    names = methods()
    assert names == sorted(names)
    expected = {"gradient", "neldermead", "annealing", "random", "sobol", "scipy-direct"}
    assert expected | {"scipy-de", "scipy-da"} <= set(names)


def test_register_refuses_a_name_twice(registry):
    register("scripted")(Scripted)
    assert "scripted" in methods() and api.get_method("scripted") is Scripted
    with pytest.raises(ViewplanValueError, match="already registered"):
        register("scripted")(type("Other", (Scripted,), {}))


def test_unknown_method_lists_known_ones():
    with pytest.raises(ViewplanValueError, match="known: .*gradient"):
        api.get_method("gradiant")


def test_option_names_are_checked_against_configure():
    with pytest.raises(ViewplanValueError, match="unknown option.*pionts; known: points"):
        Scripted([(0, 1)], pionts=[(0.5,)])


@pytest.mark.parametrize("budget", [0, -3, 2.5, "10", None, True])
def test_bad_budgets_raise(budget):
    with pytest.raises(ViewplanValueError, match="max_evals"):
        Scripted([(0, 1)]).run(lambda x: 0.0, max_evals=budget)


def test_integral_float_budget_is_accepted():
    assert Scripted([(0, 1)], points=[(0.5,)]).run(lambda x: 0.0, max_evals=3.0).nfev == 3


def test_check_bounds_returns_low_high_array():
    box = check_bounds([(0, 1), (-2.5, 3)])
    assert box.dtype == float and box.tolist() == [[0.0, 1.0], [-2.5, 3.0]]


def test_ask_clips_into_the_box_and_tell_tracks_the_best():
    driver = Scripted([(0, 1), (0, 1)], points=[(2.0, -1.0), (0.5, 0.5), (0.25, 0.75)])
    xs = driver.ask(3)
    np.testing.assert_array_equal(xs, [[1.0, 0.0], [0.5, 0.5], [0.25, 0.75]])
    driver.tell(xs, [3.0, math.nan, 1.0])
    assert driver.told == [3.0, math.inf, 1.0]
    assert driver.best_f == 1.0 and driver.best_x.tolist() == [0.25, 0.75]
    assert [f for _, f in driver.history] == [3.0, math.inf, 1.0]


@pytest.mark.parametrize(
    "values",
    [
        [3.0, math.nan, 1.0],
        np.array([3.0, math.nan, 1.0]),
        [3, np.float32(math.nan), np.array(1.0)],
    ],
)
def test_values_of_any_real_type_are_floats_with_nan_as_inf(values):
    driver = Scripted([(0, 1)], points=[(0.1,), (0.2,), (0.3,)])
    driver.tell(driver.ask(3), values)
    told = [f for _, f in driver.history]
    assert told == [3.0, math.inf, 1.0] and all(type(f) is float for f in told)


@pytest.mark.parametrize("values", [[1.0, -math.inf], np.array([1.0, -math.inf]), [1, -np.inf]])
def test_minus_infinity_is_refused(values):
    driver = Scripted([(0, 1)], points=[(0.1,), (0.2,)])
    with pytest.raises(ViewplanValueError, match="-inf"):
        driver.tell(driver.ask(2), values)


def test_changing_what_ask_returned_changes_no_recorded_point():
    driver = Scripted([(0, 1)], points=[(0.25,), (0.5,)])
    asked = driver.ask(2)
    asked.x[:] = 9.0
    driver.tell(asked, [2.0, 1.0])
    assert [x.tolist() for x, _ in driver.history] == [[0.25], [0.5]]
    assert driver.best_x.tolist() == [0.5]


def test_tell_refuses_mismatched_lengths():
    driver = Scripted([(0, 1)])
    with pytest.raises(ViewplanValueError, match="2 points but 1 values"):
        driver.tell(np.zeros((2, 1)), [1.0])


def test_all_infinite_values_still_give_a_point():
    result = Scripted([(0, 1)], points=[(0.5,)]).run(lambda x: math.nan, max_evals=2)
    assert result.fun == math.inf and result.x.tolist() == [0.5] and result.success


def test_batched_run_stops_exactly_at_the_budget():
    driver = Scripted([(0, 1)], points=[(0.1,), (0.2,), (0.3,)])
    result = driver.run(lambda x: float(x[0]), max_evals=7, batch=3)
    assert result.nfev == 7 and result.nit == 3
    assert result.fun == 0.1


@pytest.mark.parametrize("time_limit", [0.0, -1.0, math.nan, math.inf, "1", True])
def test_time_limits_that_are_not_positive_seconds_are_refused(time_limit):
    with pytest.raises(ViewplanValueError, match="time_limit"):
        Scripted([(0, 1)]).run(lambda x: 0.0, max_evals=5, time_limit=time_limit)
    with pytest.raises(ViewplanValueError, match="time_limit"):
        minimize(lambda x: 0.0, [(0, 1)], "random", max_evals=5, time_limit=time_limit)


def test_fun_gets_a_copy_it_may_modify():
    def vandal(x):
        value = float(x[0])
        x[0] = 99.0
        return value

    result = Scripted([(0, 1)], points=[(0.5,)]).run(vandal, max_evals=1)
    assert result.history[0][0].tolist() == [0.5]


def test_minimize_passes_options_to_the_driver():
    result = minimize(lambda x: float(x[0]), [(0, 4)], "gradient", max_evals=1, x0=[3.0])
    assert result.history[0][0].tolist() == [3.0]


def test_listing_methods_imports_no_driver_module_nor_optional_back_end():
    code = (
        "import sys, viewplan.optimize as o; o.methods(); "
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('cma', 'scipy') "
        "or m.startswith('viewplan.optimize.')))"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert out.stdout.strip() == "['viewplan.optimize.api']", out.stderr


def test_viewplan_methods_lists_summaries_without_importing_numpy_or_drivers():
    code = (
        "import sys; from viewplan.cli import main; main(['methods']); "
        "print(sorted(m for m in sys.modules if m.split('.')[0] in ('cma', 'scipy', 'numba', "
        "'numpy') or m.startswith(('viewplan.optimize', 'viewplan.spaces'))), file=sys.stderr)"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env)
    assert out.stderr.strip() == "[]"
    # each summary is the first docstring line of the class, read here by importing it
    for name in methods():
        first = api.get_method(name).__doc__.strip().splitlines()[0].strip()
        assert api.method_summary(name) == first
        assert f"  {name:<16} {first}" in out.stdout.splitlines()
    for name in space_names():
        first = get_space(name).__doc__.strip().splitlines()[0].strip()
        assert f"  {name:<16} {first}" in out.stdout.splitlines()


def test_method_summary_of_a_registered_driver_is_its_docstring(registry):
    @register("scripted-summary")
    class Summarised(Scripted):
        """One line here.

        More text."""

    assert api.method_summary("scripted-summary") == "One line here."
    with pytest.raises(ViewplanValueError, match="unknown method"):
        api.method_summary("no-such-driver")


def test_tell_finds_asked_points_by_id_not_by_coordinates():
    driver = Scripted([(0, 1)], points=[(0.2,), (0.7,)])
    first, second = driver.ask(1), driver.ask(1)
    assert first.ids.tolist() == [0] and second.ids.tolist() == [1]
    driver.tell(second, [5.0])  # out of order
    driver.tell(first, [3.0])
    assert [x.tolist() for x, _ in driver.history] == [[0.7], [0.2]]
    with pytest.raises(ViewplanValueError, match="not asked or already told"):
        driver.tell(first, [3.0])


def test_vectorized_objective_gets_the_whole_batch():
    calls = []

    def batch_fun(xs):
        calls.append(xs.shape)
        return xs[:, 0] ** 2

    driver = Scripted([(0, 1)], points=[(0.1,), (0.2,), (0.3,)])
    result = driver.run(batch_fun, max_evals=7, batch=3, vectorized=True)
    assert calls == [(3, 1), (3, 1), (1, 1)] and result.nfev == 7
    with pytest.raises(ViewplanValueError, match=r"must return \(3,\) values"):
        Scripted([(0, 1)]).run(lambda xs: 1.0, max_evals=3, batch=3, vectorized=True)


def test_callbacks_share_the_history_instead_of_copying_it():
    driver = Scripted([(0, 1)], points=[(0.5,)])
    seen = []
    driver.run(lambda x: 0.0, max_evals=3, callback=lambda r: seen.append(r.history))
    assert all(history is driver.history for history in seen)


def test_a_callback_costs_no_work_that_grows_with_the_run(monkeypatch):
    """20,000 random-search evaluations with a callback: every intermediate result
    shares the driver's history list (no copy) and asks the driver for diagnostics
    only when a callback reads ``info`` (once per read result, never per sample)."""
    driver = api.get_method("random")([(0, 1), (0, 1)], rng=0)
    asked_diagnostics = []
    monkeypatch.setattr(driver, "diagnostics", lambda: asked_diagnostics.append(1) or {"n": 1})
    shared, sizes = [], []

    def callback(result):
        shared.append(result.history is driver.history)
        sizes.append(result.nfev)
        if result.nfev % 5000 == 0:
            assert result.info["n"] == 1 and dict(result.info) == {"n": 1}

    result = driver.run(lambda x: float(x @ x), max_evals=20_000, callback=callback, batch=1)
    assert result.nfev == 20_000 and all(shared) and sizes == list(range(1, 20_001))
    assert len(asked_diagnostics) == 4 + 1  # the four read results and the final one
    assert result.history is not driver.history  # the final result is a copy


def test_lazy_info_reads_diagnostics_once():
    calls = []
    info = api.LazyInfo(lambda: calls.append(1) or {"a": 1, "b": 2})
    assert calls == []
    assert info["a"] == 1 and info.get("c") is None and sorted(info) == ["a", "b"]
    assert len(info) == 2 and "b" in info
    assert calls == [1]


def test_recorded_points_own_their_memory():
    # a view would keep its whole asked batch alive beside the history (memory per sample)
    driver = Scripted([(0, 1)], points=[(0.25,), (0.5,), (0.75,)])
    driver.tell(driver.ask(3), [3.0, 2.0, 1.0])
    driver.tell(np.array([[0.1], [0.2]]), [5.0, 4.0])
    assert all(x.base is None for x, _ in driver.history)
