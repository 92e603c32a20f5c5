"""Local descent drivers with random restarts: ``gradient`` and ``neldermead``.

They (and ``bfgs``, :mod:`viewplan.optimize.quasi_newton`) work in unit-cube coordinates
(each box side scaled to 1), keep their points in the box by projection, and restart
from a fresh ``rng`` point once they have converged, so a run always uses its whole
budget; with ``restart=False`` a run ends with status ``STAGE_FINISHED`` instead (a
stage of the region searches' polish).
"""

from __future__ import annotations

from collections.abc import Generator
from typing import Any, cast

import numpy as np

from viewplan.errors import ViewplanValueError
from viewplan.optimize import local_kernels
from viewplan.optimize.api import check_positive
from viewplan.optimize.sequential import Search, SequentialOptimizer


class RestartingDescent(SequentialOptimizer):
    """A local descent from ``x0`` (or a uniform ``rng`` point), restarted from a fresh
    uniform point each time it converges (``restart=True``, default) or ended with
    status ``STAGE_FINISHED`` (``restart=False``). Subclasses write :meth:`_descend` and
    set ``self.x0`` (unit cube, or None) in ``_configure``."""

    x0: np.ndarray | None = None
    armijo = 1e-4  # sufficient-decrease constant of the line search
    min_step = 1e-9  # unit-cube move length at which a line search has converged
    max_backtracks: int | None = None  # halvings after which a line search gives up
    fd_step: float  # set by a subclass's _configure where it uses :meth:`_gradient`

    def __init__(
        self, bounds: Any, *, rng: Any = None, restart: bool = True, **options: Any
    ) -> None:
        self.restarts = 0
        self.restart = bool(restart)
        super().__init__(bounds, rng=rng, **options)

    def finished_why(self) -> str:
        return f"{self.name} converged (no restart)"

    def diagnostics(self) -> dict[str, Any]:
        return {"restarts": self.restarts}

    def _descend(self, start: np.ndarray) -> Search:
        """Yield unit-cube batches of one descent from ``start`` (d,); return on convergence."""
        raise NotImplementedError

    def _gradient(
        self, point: np.ndarray, value: float
    ) -> Generator[np.ndarray, np.ndarray, np.ndarray]:
        """Forward-difference gradient at ``point`` (d,) with value ``value``: ``d``
        evaluations, a backward difference where a forward probe would leave the cube
        (needs ``self.fd_step``). Not finite when a probe is infinite."""
        increments = np.where(point + self.fd_step <= 1.0, 1.0, -1.0) * self.fd_step
        probe_values = yield point + np.diag(increments)
        with np.errstate(invalid="ignore"):  # inf - inf: not finite, so the descent ends
            return cast(np.ndarray, (probe_values - value) / increments)

    def _line_search(
        self,
        point: np.ndarray,
        value: float,
        gradient: np.ndarray,
        direction: np.ndarray,
        step: float,
    ) -> Generator[np.ndarray, np.ndarray, tuple[np.ndarray, float, float] | None]:
        """Projected backtracking (Armijo) search from ``point`` (value ``value``,
        gradient ``gradient``) along ``direction``, first trial ``step``, halving.

        Trials are projected onto the cube; one is accepted when its value is at most
        ``value + armijo * gradient . move``. Returns ``(trial, trial_value, step)`` of
        the accepted trial, or None when the projected move is shorter than
        ``min_step`` or more than ``max_backtracks`` halvings were needed (converged).
        """
        backtracks = 0
        while True:
            trial = (point + step * direction).clip(0.0, 1.0)  # np.clip, without its wrapper
            move = trial - point
            if np.sqrt(move.dot(move)) < self.min_step:  # np.linalg.norm's arithmetic
                return None
            if self.max_backtracks is not None and backtracks > self.max_backtracks:
                return None
            (trial_value,) = yield trial[None]
            if trial_value <= value + self.armijo * (gradient @ move):
                return trial, trial_value, step
            step *= 0.5
            backtracks += 1

    def _search(self) -> Search:
        start = self.x0 if self.x0 is not None else self.rng.random(self.dim)
        while True:
            yield from self._descend(start)
            if not self.restart:
                return
            self.restarts += 1
            start = self.rng.random(self.dim)


class GradientDescent(RestartingDescent):
    """Projected steepest descent with finite-difference gradients and restarts.

    Each iteration spends ``d`` evaluations on a forward-difference gradient (a backward
    difference on a coordinate whose forward probe would leave the box), then a
    backtracking (Armijo) line search along the negative gradient, projected onto the
    box. The first trial step is the Barzilai–Borwein step ``|s|^2 / (s . y)`` (s, y:
    the last move and the change of gradient; at most 1) when the curvature ``s . y`` is
    positive, else twice the last accepted step; a rejected trial halves it. When the
    projected move falls below ``min_step`` (or the gradient is zero or not finite) the
    descent has converged and restarts from a uniform ``rng`` point.

    Options
    -------
    x0 : (d,) start of the first descent (default: a uniform ``rng`` point).
    fd_step : difference step as a fraction of each box side (default 1e-7).
    initial_step : first trial step length of a descent, unit-cube units (default 0.1).
    min_step : convergence threshold on the move length, unit-cube units (default 1e-9).
    armijo : sufficient-decrease constant in (0, 1) (default 1e-4).
    restart : restart after convergence (default True) or end the run.
    """

    def _configure(  # type: ignore[override]  # a driver's own options
        self,
        *,
        x0: Any = None,
        fd_step: float = 1e-7,
        initial_step: float = 0.1,
        min_step: float = 1e-9,
        armijo: float = 1e-4,
    ) -> None:
        self.x0 = self.start_point(x0)
        self.fd_step = check_positive("fd_step", fd_step)
        self.initial_step = check_positive("initial_step", initial_step)
        self.min_step = check_positive("min_step", min_step)
        if not 0 < armijo < 1:
            raise ViewplanValueError(f"option armijo must lie in (0, 1), got {armijo!r}")
        self.armijo = float(armijo)

    def _descend(self, point: np.ndarray) -> Search:
        (value,) = yield point[None]
        step = self.initial_step
        previous: tuple[np.ndarray, np.ndarray] | None = None  # before the last accepted move
        while True:
            gradient = yield from self._gradient(point, value)
            norm = np.linalg.norm(gradient)
            if not np.isfinite(norm) or norm == 0:
                return
            if previous is not None:
                moved, turned = point - previous[0], gradient - previous[1]
                curvature = moved @ turned
                if curvature > 0:  # Barzilai-Borwein: the move a secant model suggests
                    step = min(norm * (moved @ moved) / curvature, 1.0)
            previous = (point, gradient)
            accepted = yield from self._line_search(point, value, gradient, -gradient / norm, step)
            if accepted is None:
                return
            point, value, step = accepted
            step *= 2.0


class NelderMead(RestartingDescent):
    """Nelder–Mead simplex search with projection onto the box and restarts.

    Uses the dimension-adapted coefficients of Gao & Han (2012): reflection 1,
    expansion 1 + 2/d, contraction 3/4 - 1/(2d), shrink 1 - 1/d (the classic
    1, 2, 1/2, 1/2 in 2D). Trial points are projected onto the box. The initial simplex is
    the start point plus ``initial_size`` along each axis (inwards at the far face). A
    simplex has converged when its vertices lie within ``xtol`` of the best one or its
    values within ``ftol``; the search then restarts from a uniform ``rng`` point.

    Options
    -------
    x0 : (d,) first start point (default: a uniform ``rng`` point).
    initial_size : simplex edge, unit-cube units (default 0.1).
    xtol : vertex spread at convergence, unit-cube units (default 1e-9).
    ftol : value spread at convergence, absolute (default 1e-14).
    restart : restart after convergence (default True) or end the run.
    """

    def _configure(  # type: ignore[override]  # a driver's own options
        self,
        *,
        x0: Any = None,
        initial_size: float = 0.1,
        xtol: float = 1e-9,
        ftol: float = 1e-14,
    ) -> None:
        self.x0 = self.start_point(x0)
        self.initial_size = check_positive("initial_size", initial_size)
        self.xtol = check_positive("xtol", xtol)
        self.ftol = check_positive("ftol", ftol)
        d = self.dim
        self.expand, self.contract, self.shrink = 1 + 2 / d, 0.75 - 0.5 / d, 1 - 1 / d
        if d == 1:
            self.expand, self.contract, self.shrink = 2.0, 0.5, 0.5

    def _descend(self, start: np.ndarray) -> Search:
        edges = np.where(start + self.initial_size <= 1.0, self.initial_size, -self.initial_size)
        simplex = np.vstack([start, (start + np.diag(edges)).clip(0.0, 1.0)])
        values = np.array((yield simplex), dtype=float)  # sorted in place below: our own
        centroid, reflected = np.empty(self.dim), np.empty(self.dim)
        while True:
            # order by value, stop if converged, else the centroid of the best d and the
            # worst reflected through it (local_kernels: numpy's numbers in one call)
            if local_kernels.order_and_reflect(
                simplex, values, self.xtol, self.ftol, centroid, reflected
            ):
                return
            worst = simplex[-1]
            (f_reflected,) = yield reflected[None]
            if f_reflected < values[0]:
                expanded = (centroid + self.expand * (reflected - centroid)).clip(0.0, 1.0)
                (f_expanded,) = yield expanded[None]
                if f_expanded < f_reflected:
                    simplex[-1], values[-1] = expanded, f_expanded
                else:
                    simplex[-1], values[-1] = reflected, f_reflected
                continue
            if f_reflected < values[-2]:
                simplex[-1], values[-1] = reflected, f_reflected
                continue
            outside = f_reflected < values[-1]
            towards = reflected if outside else worst
            contracted = centroid + self.contract * (towards - centroid)
            (f_contracted,) = yield contracted[None]
            if f_contracted < min(f_reflected, values[-1]):
                simplex[-1], values[-1] = contracted, f_contracted
                continue
            simplex[1:] = simplex[0] + self.shrink * (simplex[1:] - simplex[0])
            values[1:] = yield simplex[1:]
