"""Projected BFGS with finite-difference gradients (driver ``"bfgs"``).

Works in unit-cube coordinates like the drivers of :mod:`viewplan.optimize.local`, but
keeps a BFGS inverse-Hessian estimate, so it walks narrow curved valleys (Hartmann's)
in a few steps where steepest descent zigzags. The first stage of the region searches'
default polish (:mod:`viewplan.optimize.polish`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from viewplan.optimize.api import check_positive
from viewplan.optimize.local import RestartingDescent
from viewplan.optimize.sequential import Search


class QuasiNewton(RestartingDescent):
    """Projected BFGS descent from ``x0``, with restarts from uniform ``rng`` points.

    Each iteration spends ``d`` evaluations on a forward-difference gradient (backward
    on a coordinate whose forward probe would leave the box), then a backtracking
    (Armijo) search along ``-H g`` projected onto the box, ``H`` the BFGS inverse-Hessian
    estimate (initially ``initial_step / |g|`` times the identity, so the first trial
    step has length ``initial_step``). ``H`` is updated with the projected move ``s``
    and the change of gradient ``y`` when the curvature ``s . y`` is positive. The descent
    has converged when a projected move is shorter than ``min_step`` (or the gradient is
    zero or not finite), or when one line search needed more than ``max_backtracks``
    halvings (the quadratic model does not fit: a kink or plateau, where a direct search
    does better); it then restarts from a uniform ``rng`` point (``restarts`` counts
    them).

    Options
    -------
    x0 : (d,) start of the first descent (default: a uniform ``rng`` point).
    fd_step : difference step as a fraction of each box side (default 1e-7).
    initial_step : length of the first trial step, unit-cube units (default 0.02).
    min_step : convergence threshold on the move length, unit-cube units (default 1e-8).
    max_backtracks : end the descent after a line search with more halvings than this
        (default None: no limit).
    restart : restart after convergence (default True) or end the run.
    """

    def _configure(  # type: ignore[override]  # a driver's own options
        self,
        *,
        x0: Any = None,
        fd_step: float = 1e-7,
        initial_step: float = 0.02,
        min_step: float = 1e-8,
        max_backtracks: Any = None,
    ) -> None:
        self.x0 = self.start_point(x0)
        self.fd_step = check_positive("fd_step", fd_step)
        self.initial_step = check_positive("initial_step", initial_step)
        self.min_step = check_positive("min_step", min_step)
        self.max_backtracks = (
            None
            if max_backtracks is None
            else int(check_positive("max_backtracks", max_backtracks))
        )

    def _descend(self, point: np.ndarray) -> Search:
        (value,) = yield point[None]
        gradient = yield from self._gradient(point, value)
        norm = np.linalg.norm(gradient)
        if not np.isfinite(norm) or norm == 0:
            return
        inverse_hessian = np.eye(self.dim) * (self.initial_step / norm)
        while True:
            direction = -inverse_hessian @ gradient
            if gradient @ direction >= 0:  # lost descent (box projection): reset H
                inverse_hessian = np.eye(self.dim) * (self.initial_step / norm)
                direction = -inverse_hessian @ gradient
            accepted = yield from self._line_search(point, value, gradient, direction, 1.0)
            if accepted is None:
                return
            trial, trial_value, _ = accepted
            move = trial - point
            new_gradient = yield from self._gradient(trial, trial_value)
            norm = np.linalg.norm(new_gradient)
            if not np.isfinite(norm) or norm == 0:
                return
            turned = new_gradient - gradient
            curvature = move @ turned
            if curvature > 1e-12 * np.linalg.norm(move) * np.linalg.norm(turned):
                rho = 1.0 / curvature
                left = np.eye(self.dim) - rho * np.outer(move, turned)
                inverse_hessian = left @ inverse_hessian @ left.T + rho * np.outer(move, move)
            point, value, gradient = trial, trial_value, new_gradient
