"""The BFGS polish: curved valleys, minima on the box face, restarts."""

from __future__ import annotations

import numpy as np

from viewplan.optimize.quasi_newton import QuasiNewton


def run(driver: QuasiNewton, fun, evals: int) -> tuple[np.ndarray, float]:
    best_x, best_f = None, np.inf
    for _ in range(evals):
        x = driver.ask(1)
        value = fun(x[0])
        driver.tell(x, [value])
        if value < best_f:
            best_x, best_f = x[0], value
    return best_x, best_f


def test_ill_conditioned_quadratic_in_few_evaluations():
    # condition number 1e4: steepest descent zigzags, BFGS learns the curvature
    minimiser = np.array([0.3, 0.6, 0.45])
    weights = np.array([1.0, 100.0, 1e4])

    def valley(x):
        return float(np.sum(weights * (x - minimiser) ** 2))

    driver = QuasiNewton([(0, 1)] * 3, rng=0, x0=[0.9, 0.1, 0.5])
    best_x, best_f = run(driver, valley, 150)
    np.testing.assert_allclose(best_x, minimiser, atol=1e-5)
    assert best_f < 1e-8


def test_minimum_outside_the_box_ends_on_its_face():
    # unconstrained minimiser (-0.5, 0.3) in unit coordinates; in the box: (0, 0.3)
    def tilted(x):
        return float((x[0] + 0.5) ** 2 + (x[1] - 0.3) ** 2)

    driver = QuasiNewton([(0, 1)] * 2, rng=0, x0=[0.7, 0.8])
    best_x, _ = run(driver, tilted, 80)
    np.testing.assert_allclose(best_x, [0.0, 0.3], atol=1e-6)


def test_converged_descent_restarts_from_a_random_point():
    def bowl(x):
        return float(np.sum((x - 0.5) ** 2))

    driver = QuasiNewton([(0, 2), (0, 2)], rng=1, x0=[1.5, 0.4])
    run(driver, lambda x: bowl(x / 2.0), 200)
    assert driver.diagnostics()["restarts"] >= 1


def evaluations_to_first_restart(driver: QuasiNewton, fun, cap: int = 1000) -> int:
    count = 0
    while driver.diagnostics()["restarts"] == 0 and count < cap:
        x = driver.ask(1)
        driver.tell(x, [fun(x[0])])
        count += 1
    return count


def test_a_kink_ends_the_descent_when_backtracking_is_limited():
    # |x - 0.3| summed: the gradient jumps at the minimiser, so line searches keep
    # halving near it; with a limit the descent gives up early (counted as a restart),
    # without one it creeps on down to min_step.
    def kinked(x):
        return float(np.sum(np.abs(x - 0.3)))

    start = [0.8, 0.6]
    limited = QuasiNewton([(0, 1)] * 2, rng=0, x0=start, max_backtracks=2)
    unlimited = QuasiNewton([(0, 1)] * 2, rng=0, x0=start)
    assert evaluations_to_first_restart(limited, kinked) < 40
    assert evaluations_to_first_restart(unlimited, kinked) > 80
    assert limited.best_f < kinked(np.array(start))
