"""The polish component and the local drivers' finished stages."""

from __future__ import annotations

import numpy as np
import pytest

from viewplan.errors import ViewplanValueError
from viewplan.optimize import Status, get_method, minimize
from viewplan.optimize.polish import HANDOVER_OPTIONS, STAGE_OPTIONS, Polish


def bowl(x: np.ndarray) -> float:
    return float(np.sum((x - 0.3) ** 2))


@pytest.mark.parametrize("method", ["bfgs", "gradient", "neldermead"])
def test_a_descent_without_restarts_ends_as_a_finished_stage(method):
    result = minimize(bowl, [(0, 1)] * 2, method, max_evals=2000, rng=0, restart=False)
    assert result.status is Status.STAGE_FINISHED and result.nfev < 2000
    assert result.fun < 1e-8  # the minimum (0.3, 0.3) of a bowl, to the default tolerances


def test_polish_starts_only_after_the_record_has_stalled_for_its_patience():
    polish = Polish(np.array([[0.0, 1.0]] * 2), np.random.default_rng(0), patience=5)
    for count in range(4):
        polish.observe(1, 1.0, [0.5, 0.5], spread=1.0, converged=False)
        assert not polish.active, count
    polish.observe(1, 1.0, [0.5, 0.5], spread=1.0, converged=False)
    assert polish.active and polish.count == 1


def test_polish_runs_its_chain_within_its_budget_then_hands_back():
    polish = Polish(np.array([[0.0, 1.0]] * 2), np.random.default_rng(0), evals=40)
    polish.observe(1, bowl(np.array([0.9, 0.1])), [0.9, 0.1], spread=1.0, converged=True)
    spent = 0
    while polish.active:
        points, tags = polish.ask(1)
        polish.tell(points, np.array([bowl(x) for x in points]), tags)
        spent += len(points)
    assert spent <= 40
    # the same record is not polished twice; a better one is
    polish.observe(1, bowl(np.array([0.9, 0.1])), [0.9, 0.1], spread=1.0, converged=True)
    assert not polish.active
    polish.observe(1, 0.01, [0.35, 0.3], spread=1.0, converged=True)
    assert polish.active


def test_a_polish_stage_asks_and_records_what_its_public_ask_and_tell_would():
    """The polish hands its stage's points out and their values in by the stage's own
    ``_ask`` / ``_tell`` (the search's ask and tell clip and check them): the stage asks
    the points, and keeps the history and best, of the same driver run by ask / tell."""
    polish = Polish(np.array([[0.0, 1.0]] * 2), np.random.default_rng(0), evals=40)
    start = np.array([0.9, 0.1])
    polish.observe(1, bowl(start), start, spread=1.0, converged=True)
    stage = polish.stage
    twin = get_method("bfgs")(
        [(0.0, 1.0)] * 2, rng=0, x0=start, restart=False, **STAGE_OPTIONS["bfgs"],
        **HANDOVER_OPTIONS["bfgs"],
    )  # fmt: skip
    twin.tell(twin.ask(1), [bowl(start)])
    while polish.stage is stage:
        points, tags = polish.ask(1)
        asked = twin.ask(1)
        np.testing.assert_array_equal(points, asked.x)
        values = np.array([bowl(x) for x in points])
        polish.tell(points, values, tags)
        twin.tell(asked, values)
    assert len(stage.history) == len(twin.history) > 5
    for (x, f), (x_twin, f_twin) in zip(stage.history, twin.history, strict=True):
        np.testing.assert_array_equal(x, x_twin)
        assert f == f_twin
    np.testing.assert_array_equal(stage.best_x, twin.best_x)
    assert stage.best_f == twin.best_f and stage.finished == twin.finished


def test_polish_options_are_checked():
    box = np.array([[0.0, 1.0]])
    with pytest.raises(ViewplanValueError, match="polish_method"):
        Polish(box, None, method="bfgs+newton")
    with pytest.raises(ViewplanValueError, match="polish_evals"):
        Polish(box, None, evals=0)


def test_bfgs_is_a_registered_driver():
    assert get_method("bfgs").__name__ == "QuasiNewton"


def test_the_bfgs_stage_converges_on_a_smooth_bowl_before_handing_over():
    # A smooth quadratic never fails BFGS's line search, so its short final moves are
    # convergence: the polish reaches the minimum 0 at (0.3, 0.3) (to 1e-10) by BFGS
    # samples alone, before the Nelder-Mead stage starts.
    def valley(x: np.ndarray) -> float:
        return float((x[0] - 0.3) ** 2 + 30.0 * (x[1] - 0.3) ** 2)

    polish = Polish(np.array([[0.0, 1.0]] * 2), np.random.default_rng(0))
    polish.observe(1, valley(np.array([0.9, 0.1])), [0.9, 0.1], spread=1.0, converged=True)
    best = np.inf
    while polish.active and best > 1e-10:
        assert type(polish.stage).__name__ == "QuasiNewton"
        points, tags = polish.ask(1)
        values = np.array([valley(x) for x in points])
        polish.tell(points, values, tags)
        best = min(best, *values)
    assert best <= 1e-10


def test_bfgs_takes_a_move_between_1e5_and_1e3_before_handing_over():
    # 1-D parabola (x - 0.3)^2 from x0 = 0.3205: the first BFGS step has length
    # initial_step 0.02 (H0 = 0.02 / |g0|), to x1 = 0.3005; in 1-D the BFGS update is the
    # secant H1 = s / y, so the second trial is x2 = x1 - g1 s / y, a move of ~5e-4
    # (gradients: forward differences with step h = 1e-7). A hand-over at moves < 1e-3
    # would skip it and hand x1 on; at 1e-5 BFGS takes it, and its next move (~h / 2)
    # ends the stage: Nelder-Mead starts from x2.
    def parabola(x: np.ndarray) -> float:
        return float((x[0] - 0.3) ** 2)

    h = 1e-7
    x0 = 0.3205
    x1 = x0 - 0.02

    def slope(x: float) -> float:
        return (parabola(np.array([x + h])) - parabola(np.array([x]))) / h

    x2 = x1 - slope(x1) * (x1 - x0) / (slope(x1) - slope(x0))
    assert 1e-5 < abs(x2 - x1) < 1e-3
    polish = Polish(np.array([[0.0, 1.0]]), np.random.default_rng(0))
    polish.observe(1, parabola(np.array([x0])), [x0], spread=1.0, converged=True)
    asked = []
    while type(polish.stage).__name__ == "QuasiNewton":
        points, tags = polish.ask(1)
        polish.tell(points, np.array([parabola(x) for x in points]), tags)
        asked.append(points[0, 0])
    expected = [x0 + h, x1, x1 + h, x2, x2 + h]
    np.testing.assert_allclose(asked, expected, rtol=0, atol=1e-12)
    assert type(polish.stage).__name__ == "NelderMead"
    np.testing.assert_allclose(polish.stage.x0, [x2], rtol=0, atol=1e-12)
