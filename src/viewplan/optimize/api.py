"""The one interface every search driver meets.

A driver minimises a black-box ``fun(x) -> float`` over a box. It knows nothing of
cameras. Drivers subclass :class:`Optimizer`, implement :meth:`Optimizer._ask` and
:meth:`Optimizer._tell`, and register by name with :func:`register`.
"""

from __future__ import annotations

import inspect
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from viewplan.errors import ViewplanValueError
from viewplan.registry import Registry

_DRIVERS: Registry[type[Optimizer]] = Registry("method")


@dataclass
class OptimizeResult:
    """Outcome of a search (scipy's field names).

    x : (d,) float, best point found.  fun : its value.  nfev : evaluations made.
    nit : driver iterations (driver-defined; at least 1 per ask).
    success : a point was evaluated and no error stopped the run.
    message : why the run stopped.  history : every evaluated ``(x, f)`` in order.
    info : driver-specific diagnostics (e.g. ``"max_gain"`` for the probabilistic search).
    """

    x: np.ndarray
    fun: float
    nfev: int
    nit: int
    success: bool
    message: str
    history: list[tuple[np.ndarray, float]] = field(default_factory=list, repr=False)
    seconds: float = 0.0
    info: dict[str, Any] = field(default_factory=dict)


def register(name: str) -> Callable[[type[Optimizer]], type[Optimizer]]:
    """Class decorator adding a driver to the registry; refuses name collisions."""
    return _DRIVERS.register(name)


def methods() -> list[str]:
    """Registered driver names, sorted."""
    _load_builtin_drivers()
    return _DRIVERS.names()


def get_method(name: str) -> type[Optimizer]:
    """The driver class registered as ``name``; ViewplanValueError if unknown."""
    _load_builtin_drivers()
    return _DRIVERS.get(name)


def _load_builtin_drivers() -> None:
    # Importing the modules runs their @register decorators.
    from viewplan.optimize import drivers  # noqa: F401


def check_bounds(bounds: Sequence[Sequence[float]]) -> np.ndarray:
    """Validate ``bounds`` and return them as a (d, 2) float array of (low, high)."""
    try:
        box = np.asarray(bounds, dtype=float)
    except (TypeError, ValueError):
        raise ViewplanValueError("bounds must be a sequence of (low, high) pairs") from None
    if box.ndim != 2 or box.shape[1] != 2 or box.shape[0] == 0:
        raise ViewplanValueError(f"bounds must have shape (d, 2), got {box.shape}")
    if not np.all(np.isfinite(box)):
        raise ViewplanValueError("bounds must be finite")
    if np.any(box[:, 1] <= box[:, 0]):
        raise ViewplanValueError("every bound needs low < high")
    return box


def check_max_evals(max_evals) -> int:
    """Validate an evaluation budget and return it as an int >= 1."""
    if isinstance(max_evals, (float, np.floating)) and float(max_evals).is_integer():
        max_evals = int(max_evals)
    if isinstance(max_evals, bool) or not isinstance(max_evals, (int, np.integer)):
        raise ViewplanValueError(f"max_evals must be a positive integer, got {max_evals!r}")
    if max_evals < 1:
        raise ViewplanValueError(f"max_evals must be a positive integer, got {max_evals}")
    return int(max_evals)


def check_positive(name: str, value) -> float:
    """Validate a driver option that must be a finite number > 0; return it as float."""
    try:
        number = float(value)
    except (TypeError, ValueError):
        number = math.nan
    if not (math.isfinite(number) and number > 0):
        raise ViewplanValueError(f"option {name} must be a positive number, got {value!r}")
    return number


class Optimizer:
    """Ask/tell base class.

    Subclasses set ``name`` through :func:`register` and implement :meth:`_ask`
    (propose up to ``n`` points, (k, d), k >= 1, inside the box) and :meth:`_tell`
    (receive their values). The base class owns bookkeeping: best point, history,
    evaluation budget and the public :meth:`ask`, :meth:`tell`, :meth:`run`.

    Parameters
    ----------
    bounds : (d, 2) low/high per coordinate.
    rng : numpy Generator, or a seed; every random choice draws from it.
    options : driver-specific keyword options; unknown ones are an error.
    """

    name: ClassVar[str] = "?"

    def __init__(self, bounds, *, rng=None, **options):
        self.bounds = check_bounds(bounds)
        self.dim = self.bounds.shape[0]
        self.rng = np.random.default_rng(rng)
        self.history: list[tuple[np.ndarray, float]] = []
        self.best_x: np.ndarray | None = None
        self.best_f = math.inf
        self.nit = 0
        self.finished_message: str | None = None  # a driver sets this when it has converged
        self._check_option_names(options)
        self._configure(**options)

    def _check_option_names(self, options: dict[str, Any]) -> None:
        # Drivers declare options as keyword parameters of _configure; reject the rest
        # here so that a typo is a ViewplanValueError, not a TypeError. A _configure
        # taking **options checks what it does not use itself (e.g. by passing it on).
        params = inspect.signature(self._configure).parameters.values()
        if any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params):
            return
        unknown = set(options) - {p.name for p in params}
        if unknown:
            known = ", ".join(sorted(p.name for p in params)) or "none"
            raise ViewplanValueError(
                f"{self.name}: unknown option(s) {', '.join(sorted(unknown))}; known: {known}"
            )

    # -- what a driver writes -------------------------------------------------
    def _configure(self, **options) -> None:
        """Take the driver's options as keyword parameters; here, none are left."""
        if options:
            raise ViewplanValueError(f"{self.name}: unknown option(s) {', '.join(sorted(options))}")

    def _ask(self, n: int) -> np.ndarray:
        raise NotImplementedError

    def _tell(self, xs: np.ndarray, fs: np.ndarray) -> None:
        raise NotImplementedError

    def diagnostics(self) -> dict[str, Any]:
        """Driver-specific numbers for progress displays (e.g. largest expected gain)."""
        return {}

    # -- coordinates ----------------------------------------------------------
    def to_box(self, unit_points: np.ndarray) -> np.ndarray:
        """Map (..., d) unit-cube points to the box."""
        low, high = self.bounds[:, 0], self.bounds[:, 1]
        return low + np.asarray(unit_points) * (high - low)

    def to_unit(self, points: np.ndarray) -> np.ndarray:
        """Map (..., d) box points to the unit cube."""
        low, high = self.bounds[:, 0], self.bounds[:, 1]
        return (np.asarray(points, dtype=float) - low) / (high - low)

    # -- public ---------------------------------------------------------------
    def ask(self, n: int = 1) -> np.ndarray:
        """Propose up to ``n`` points to evaluate, (k, d) with 1 <= k <= n."""
        xs = np.atleast_2d(np.asarray(self._ask(n), dtype=float))
        self.nit += 1
        return np.clip(xs, self.bounds[:, 0], self.bounds[:, 1])

    def tell(self, xs: np.ndarray, fs: Sequence[float]) -> None:
        """Report the values ``fs`` (k,) of the points ``xs`` (k, d) from :meth:`ask`."""
        xs = np.atleast_2d(np.asarray(xs, dtype=float))
        fs = np.asarray(fs, dtype=float).reshape(-1)
        if len(fs) != len(xs):
            raise ViewplanValueError(f"tell got {len(xs)} points but {len(fs)} values")
        fs = np.where(np.isnan(fs), np.inf, fs)
        for x, f in zip(xs, fs, strict=True):
            self.history.append((x.copy(), float(f)))
            if f < self.best_f or self.best_x is None:
                self.best_f, self.best_x = float(f), x.copy()
        self._tell(xs, fs)

    def result(self, message: str, seconds: float = 0.0) -> OptimizeResult:
        """The current state as an :class:`OptimizeResult`."""
        x = self.best_x if self.best_x is not None else self.bounds.mean(axis=1)
        return OptimizeResult(
            x=x.copy(),
            fun=self.best_f,
            nfev=len(self.history),
            nit=self.nit,
            success=self.best_x is not None,
            message=message,
            history=list(self.history),
            seconds=seconds,
            info=self.diagnostics(),
        )

    def run(self, fun, *, max_evals, target=None, time_limit=None, callback=None, batch=1):
        """Minimise ``fun`` until budget, target, time limit, convergence or callback stop."""
        max_evals = check_max_evals(max_evals)
        start = time.perf_counter()
        while (message := self.stop_before_evaluating(max_evals, time_limit, start)) is None:
            room = max_evals - len(self.history)
            xs = self.ask(min(batch, room))[:room]
            self.tell(xs, [float(fun(x.copy())) for x in xs])
            if (message := self.stop_after_telling(target, callback, start)) is not None:
                break
        return self.result(message, time.perf_counter() - start)

    # -- stopping rules, shared by every run loop -------------------------------
    def stop_before_evaluating(self, max_evals: int, time_limit, start: float) -> str | None:
        """Why no further evaluation may start (budget, convergence, time), or None."""
        if len(self.history) >= max_evals:
            return f"reached max_evals={max_evals}"
        if self.finished_message is not None:
            return self.finished_message
        if time_limit is not None and time.perf_counter() - start >= time_limit:
            return f"reached time_limit={time_limit} s"
        return None

    def stop_after_telling(self, target, callback, start: float) -> str | None:
        """Why to stop after the latest tell (target reached, callback), or None.

        Calls ``callback`` with the intermediate result; its StopIteration means stop.
        """
        if target is not None and self.best_f <= target:
            return f"reached target={target}"
        if callback is not None:
            try:
                callback(self.result("running", time.perf_counter() - start))
            except StopIteration:
                return "stopped by callback"
        return None


def minimize(
    fun: Callable[[np.ndarray], float],
    bounds: Sequence[Sequence[float]],
    method: str = "probabilistic",
    *,
    max_evals: int = 1000,
    target: float | None = None,
    time_limit: float | None = None,
    rng=None,
    callback: Callable[[OptimizeResult], None] | None = None,
    **options,
) -> OptimizeResult:
    """Minimise ``fun`` over the box ``bounds`` with the driver ``method``.

    Parameters
    ----------
    fun : callable on a (d,) float array returning a float; NaN counts as +inf.
    bounds : d pairs (low, high).
    method : a name from :func:`methods`.
    max_evals : evaluation budget; ``nfev`` never exceeds it.
    target : stop as soon as a value <= target is found.
    time_limit : seconds of wall time, checked between evaluations.
    rng : numpy Generator or seed; same seed, same result.
    callback : called with the intermediate result after each tell; raise
        ``StopIteration`` to stop (the best point so far is returned).
    options : driver options (see each driver's docstring).
    """
    driver = get_method(method)(bounds, rng=rng, **options)
    return driver.run(
        fun, max_evals=max_evals, target=target, time_limit=time_limit, callback=callback
    )
