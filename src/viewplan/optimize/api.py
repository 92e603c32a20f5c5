"""The one interface every search driver meets.

A driver minimises a black-box ``fun(x) -> float`` over a box. It knows nothing of
cameras. Drivers subclass :class:`Optimizer`, implement :meth:`Optimizer._ask` and
:meth:`Optimizer._tell`, and are found by name: the built-in ones through
:data:`viewplan.catalogue.BUILTIN_DRIVERS` (imported only when asked for, so listing
names loads no optional back-end), third-party ones with :func:`register`.
"""

from __future__ import annotations

import enum
import importlib
import inspect
import itertools
import math
import numbers
import time
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from viewplan.catalogue import (
    BUILTIN_DRIVERS,
    builtin_drivers,
    driver_available,
    driver_summary,
    first_line,
)
from viewplan.errors import ViewplanValueError
from viewplan.registry import Registry

_DRIVERS: Registry[type[Optimizer]] = Registry("method")


class Status(enum.IntEnum):
    """Why a run stopped (``OptimizeResult.status``); ``status.name.lower()`` is its word.

    RUNNING : an intermediate result (callbacks).  MAX_EVALS : the budget is spent.
    TARGET : a value <= target was found.  TIME_LIMIT : the wall-time limit passed.
    CONVERGED : the driver's own convergence rule (e.g. expected gain <= gain_tol).
    CALLBACK : the callback raised StopIteration.  INTERRUPTED : the caller stopped it
    (e.g. Ctrl-C).  STAGE_FINISHED : a local descent run without restarts converged
    (a stage of a chain is done).  BACKEND_FINISHED : a third-party optimiser ended by
    itself.
    """

    RUNNING = 0
    MAX_EVALS = 1
    TARGET = 2
    TIME_LIMIT = 3
    CONVERGED = 4
    CALLBACK = 5
    INTERRUPTED = 6
    STAGE_FINISHED = 7
    BACKEND_FINISHED = 8


@dataclass
class OptimizeResult:
    """Outcome of a search (scipy's field names).

    x : (d,) float, best point found.  fun : its value.  nfev : evaluations made.
    nit : driver iterations (driver-defined; at least 1 per ask).
    success : a point was evaluated and no error stopped the run.
    status : why the run stopped (:class:`Status`); branch on it, not on ``message``.
    message : why the run stopped, in words.  history : every evaluated ``(x, f)`` in
    order (shared with the driver in intermediate results given to callbacks: read it,
    do not change it).  info : driver-specific diagnostics (e.g. ``"max_gain"``); in
    intermediate results a read-only mapping that asks the driver on first access.
    """

    x: np.ndarray
    fun: float
    nfev: int
    nit: int
    success: bool
    message: str
    history: list[tuple[np.ndarray, float]] = field(default_factory=list, repr=False)
    seconds: float = 0.0
    info: Mapping[str, Any] = field(default_factory=dict)
    status: Status = Status.RUNNING


class LazyInfo(Mapping[str, Any]):
    """A read-only mapping filled by ``diagnostics()`` the first time it is read, so
    a callback that does not look at ``info`` costs the driver nothing."""

    def __init__(self, diagnostics: Callable[[], dict[str, Any]]) -> None:
        self._diagnostics = diagnostics
        self._values: dict[str, Any] | None = None

    def _filled(self) -> dict[str, Any]:
        if self._values is None:
            self._values = self._diagnostics()
        return self._values

    def __getitem__(self, key: str) -> Any:
        return self._filled()[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._filled())

    def __len__(self) -> int:
        return len(self._filled())

    def __repr__(self) -> str:
        return repr(self._filled())


@dataclass(frozen=True)
class Asked:
    """Points handed out by :meth:`Optimizer.ask`: ``x`` (k, d) in the box and their
    ``ids`` (k,) int; :meth:`Optimizer.tell` finds each point by its id. For reading,
    it behaves as the array ``x`` (len, iteration, indexing, ``shape``, numpy functions).
    """

    x: np.ndarray
    ids: np.ndarray

    def __len__(self) -> int:
        return len(self.x)

    def __iter__(self) -> Iterator[Any]:
        return iter(self.x)

    def __getitem__(self, index: Any) -> Any:
        return self.x[index]

    def __array__(self, dtype: Any = None, copy: Any = None) -> np.ndarray:
        return self.x if dtype is None else self.x.astype(dtype)

    @property
    def shape(self) -> tuple[int, ...]:
        return self.x.shape

    @property
    def ndim(self) -> int:
        return self.x.ndim


def register(name: str) -> Callable[[type[Optimizer]], type[Optimizer]]:
    """Class decorator adding a driver to the registry; refuses name collisions."""
    if name in BUILTIN_DRIVERS:
        raise ViewplanValueError(f"method name {name!r} is already registered")
    return _DRIVERS.register(name)


def methods() -> list[str]:
    """Registered driver names (built-in ones whose optional package is installed),
    sorted. Imports no driver module."""
    return sorted({*builtin_drivers(), *_DRIVERS.names()})


def method_summary(name: str) -> str:
    """The first line of driver ``name``'s docstring. A built-in driver's is read from
    its module's source, which is not imported (nor its back-end, e.g. scipy)."""
    if name in _DRIVERS.names() or name not in BUILTIN_DRIVERS:
        return first_line(get_method(name).__doc__)
    return driver_summary(name)


def get_method(name: str) -> type[Optimizer]:
    """The driver class registered as ``name``; ViewplanValueError if unknown."""
    if name in BUILTIN_DRIVERS and name not in _DRIVERS.names() and driver_available(name):
        module, attribute = BUILTIN_DRIVERS[name][0].split(":")
        driver = getattr(importlib.import_module(module), attribute)
        _DRIVERS.register(name)(driver)
    if name not in _DRIVERS.names():
        known = ", ".join(methods())
        raise ViewplanValueError(f"unknown method {name!r}; known: {known}")
    return _DRIVERS.get(name)


# -- validation -----------------------------------------------------------------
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
    if not np.all(np.isfinite(box[:, 1] - box[:, 0])):
        raise ViewplanValueError("every bound's width high - low must be finite")
    return box


def check_max_evals(max_evals: Any) -> int:
    """Validate an evaluation budget and return it as an int >= 1."""
    if isinstance(max_evals, (float, np.floating)) and float(max_evals).is_integer():
        max_evals = int(max_evals)
    if isinstance(max_evals, bool) or not isinstance(max_evals, (int, np.integer)):
        raise ViewplanValueError(f"max_evals must be a positive integer, got {max_evals!r}")
    if max_evals < 1:
        raise ViewplanValueError(f"max_evals must be a positive integer, got {max_evals}")
    return int(max_evals)


def check_positive(name: str, value: Any) -> float:
    """Validate a driver option that must be a finite number > 0; return it as float."""
    try:
        number = math.nan if isinstance(value, (bool, str)) else float(value)
    except (TypeError, ValueError):
        number = math.nan
    if not (math.isfinite(number) and number > 0):
        raise ViewplanValueError(f"option {name} must be a positive number, got {value!r}")
    return number


def check_time_limit(time_limit: Any) -> float | None:
    """Validate a wall-time limit: ``None`` (none) or finite seconds > 0."""
    if time_limit is None:
        return None
    try:
        seconds = math.nan if isinstance(time_limit, (bool, str)) else float(time_limit)
    except (TypeError, ValueError):
        seconds = math.nan
    if not (math.isfinite(seconds) and seconds > 0):
        raise ViewplanValueError(f"time_limit must be positive seconds, got {time_limit!r}")
    return seconds


def check_rng(rng: Any) -> np.random.Generator:
    """A numpy Generator from ``rng``: None, a seed (int >= 0), a SeedSequence, a
    BitGenerator or a Generator (used as it is)."""
    if isinstance(rng, np.random.Generator):
        return rng
    seed_like = (np.random.SeedSequence, np.random.BitGenerator)
    if rng is None or isinstance(rng, seed_like):
        return np.random.default_rng(rng)
    if isinstance(rng, (int, np.integer)) and not isinstance(rng, bool) and rng >= 0:
        return np.random.default_rng(int(rng))
    raise ViewplanValueError(
        f"rng must be None, a seed (an integer >= 0) or a numpy Generator, got {rng!r}"
    )


def check_value(value: Any) -> float:
    """A value returned by the objective as a float: a real number (numpy scalars and
    0-d arrays included), NaN counting as +inf; ViewplanValueError for anything else
    (None, strings, arrays of several numbers, -inf)."""
    if isinstance(value, np.ndarray) and value.shape in ((), (1,)):
        value = value.reshape(()).item()
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise ViewplanValueError(f"the objective must return a real number, got {value!r}")
    number = float(value)
    if number == -math.inf:
        raise ViewplanValueError("the objective returned -inf; values must be finite or +inf")
    return math.inf if math.isnan(number) else number


def check_values(fs: Any) -> np.ndarray:
    """Values (k,) float from a sequence or array of objective values (each as
    :func:`check_value`)."""
    return _checked_values(fs)[0]


def _checked_values(fs: Any) -> tuple[np.ndarray, list[float]]:
    """:func:`check_values`, and the same values as a list of Python floats."""
    if isinstance(fs, np.ndarray):
        numeric = fs.dtype.kind in "fiu"
        items = (fs.astype(float) if numeric else fs).reshape(-1).tolist()
    else:
        items = list(fs)
    if set(map(type, items)) <= {float}:  # the usual case, without check_value's tests
        floats = [math.inf if f != f else f for f in items]  # NaN counts as +inf
        if -math.inf in floats:
            raise ViewplanValueError("the objective returned -inf; values must be finite or +inf")
    else:
        floats = [check_value(f) for f in items]
    return np.array(floats, dtype=float), floats


# -- coordinates ------------------------------------------------------------------
def to_box(bounds: np.ndarray, unit_points: Any) -> np.ndarray:
    """Map (..., d) unit-cube points to the box ``bounds`` (d, 2)."""
    low, high = bounds[:, 0], bounds[:, 1]
    points: np.ndarray = low + np.asarray(unit_points, dtype=float) * (high - low)
    return points


def to_unit(bounds: np.ndarray, points: Any) -> np.ndarray:
    """Map (..., d) points of the box ``bounds`` (d, 2) to the unit cube."""
    low, high = bounds[:, 0], bounds[:, 1]
    units: np.ndarray = (np.asarray(points, dtype=float) - low) / (high - low)
    return units


class Optimizer:
    """Ask/tell base class.

    Subclasses are registered by name and implement :meth:`_ask` (propose up to ``n``
    points, (k, d), k >= 1, inside the box; optionally with one tag per point, which
    comes back to :meth:`_tell` with its value) and :meth:`_tell`. The base class owns
    bookkeeping: ids of asked points, best point, history, evaluation budget, stopping
    rules and the public :meth:`ask`, :meth:`tell`, :meth:`run`.

    Parameters
    ----------
    bounds : (d, 2) low/high per coordinate.
    rng : numpy Generator, or a seed; every random choice draws from it.
    options : driver-specific keyword options; unknown ones are an error.

    Class attributes
    ----------------
    min_dim, max_dim : the dimensions the driver accepts (a box outside them is refused
        with a ViewplanValueError saying why; ``max_dim`` None: no limit).
    asks_in_box : True for a driver whose :meth:`_ask` returns points inside the box
        (clipped to it), in an array it does not write again: :meth:`ask` hands them
        out without clipping them once more.
    """

    name: ClassVar[str] = "?"
    min_dim: ClassVar[int] = 1
    max_dim: ClassVar[int | None] = None
    dim_reason: ClassVar[str] = ""
    asks_in_box: ClassVar[bool] = False

    def __init__(self, bounds: Any, *, rng: Any = None, **options: Any) -> None:
        self.bounds = check_bounds(bounds)
        self.dim: int = self.bounds.shape[0]
        if self.dim < self.min_dim or (self.max_dim is not None and self.dim > self.max_dim):
            most = "" if self.max_dim is None else f" and at most {self.max_dim}"
            raise ViewplanValueError(
                f"{self.name} needs at least {self.min_dim}{most} dimensions, got {self.dim}"
                + (f" ({self.dim_reason})" if self.dim_reason else "")
            )
        self._low, self._high = self.bounds[:, 0].copy(), self.bounds[:, 1].copy()
        self._span = self._high - self._low  # (d,) box widths, for to_box / to_unit
        self.rng = check_rng(rng)
        self.history: list[tuple[np.ndarray, float]] = []
        self.best_x: np.ndarray | None = None
        self.best_f = math.inf
        self.nit = 0
        self.finished: tuple[Status, str] | None = None  # set by a driver that is done
        self._pending: dict[int, tuple[np.ndarray, Any]] = {}  # id -> (point, tag)
        self._next_id = 0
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
    def _configure(self, **options: Any) -> None:
        """Take the driver's options as keyword parameters; here, none are left."""
        if options:
            raise ViewplanValueError(f"{self.name}: unknown option(s) {', '.join(sorted(options))}")

    def _ask(self, n: int) -> np.ndarray | tuple[np.ndarray, list[Any]]:
        """(k, d) box points, 1 <= k <= n, or ``(points, tags)`` with one tag each."""
        raise NotImplementedError

    def _tell(self, xs: np.ndarray, fs: np.ndarray, tags: list[Any]) -> None:
        """Values ``fs`` (k,) of points ``xs`` (k, d) (NaN already +inf); ``tags`` holds
        each point's tag from :meth:`_ask`, or None for a point the driver did not ask."""
        raise NotImplementedError

    def diagnostics(self) -> dict[str, Any]:
        """Driver-specific numbers for progress displays (e.g. largest expected gain).

        A progress display reads them after every evaluation batch: keep them O(1)
        (counters kept up to date, never a walk over the history or the regions)."""
        return {}

    def finish(self, status: Status, message: str) -> None:
        """Mark the driver as done: no further evaluation starts; ``run`` reports this."""
        self.finished = (status, message)

    # -- coordinates ----------------------------------------------------------
    def to_box(self, unit_points: np.ndarray) -> np.ndarray:
        """Map (..., d) unit-cube points to the box (:func:`to_box`'s arithmetic)."""
        points: np.ndarray = self._low + np.asarray(unit_points, dtype=float) * self._span
        return points

    def to_unit(self, points: np.ndarray) -> np.ndarray:
        """Map (..., d) box points to the unit cube (:func:`to_unit`'s arithmetic)."""
        units: np.ndarray = (np.asarray(points, dtype=float) - self._low) / self._span
        return units

    # -- public ---------------------------------------------------------------
    def ask(self, n: int = 1) -> Asked:
        """Propose up to ``n`` points to evaluate: :class:`Asked` with 1 <= k <= n."""
        n = max(int(n), 1)
        proposal = self._ask(n)
        points, tags = proposal if isinstance(proposal, tuple) else (proposal, None)
        xs = np.asarray(points, dtype=float)
        if xs.ndim != 2:
            xs = np.atleast_2d(xs)
        if len(xs) > n:
            xs = xs[:n]
        if not self.asks_in_box:
            xs = np.maximum(xs, self._low)  # np.clip's numbers, in a new array
            np.minimum(xs, self._high, out=xs)
        self.nit += 1
        first = self._next_id
        self._next_id += len(xs)
        # the caller gets a copy: the rows of xs stay the driver's
        if len(xs) == 1:  # the usual ask, without the zips
            self._pending[first] = (xs[0], None if tags is None else tags[0])
        else:
            if tags is None:
                entries = zip(xs, itertools.repeat(None))
            else:
                entries = zip(xs, list(tags)[: len(xs)], strict=True)
            self._pending.update(zip(range(first, self._next_id), entries, strict=True))
        return Asked(xs.copy(), np.arange(first, self._next_id))

    def tell(self, asked: Asked | np.ndarray, fs: Sequence[float] | np.ndarray) -> None:
        """Report the values ``fs`` (k,) of the points ``asked`` from :meth:`ask` (found
        by their ids), or of any other points (k, d) of the box (only recorded, and
        used by drivers that can use them)."""
        if isinstance(asked, Asked):
            pending = self._pending
            ids = asked.ids.tolist()
            try:
                entries = [pending.pop(i) for i in ids]
            except KeyError:
                for i in ids:  # every known id is consumed, as told
                    pending.pop(i, None)
                raise ViewplanValueError(
                    "tell got an id that was not asked or already told"
                ) from None
            rows = [x for x, _ in entries]
            tags = [tag for _, tag in entries]
            xs = np.array(rows).reshape(len(rows), self.dim)
        else:
            xs = np.atleast_2d(np.asarray(asked, dtype=float))
            if xs.ndim != 2 or xs.shape[1] != self.dim:
                raise ViewplanValueError(f"tell needs (k, {self.dim}) points, got {xs.shape}")
            tags = [None] * len(xs)
            rows = list(xs)
        values, floats = _checked_values(fs)
        if len(floats) != len(rows):
            raise ViewplanValueError(f"tell got {len(rows)} points but {len(floats)} values")
        self._record(rows, floats)
        self._tell(xs, values, tags)

    def _record(self, rows: Iterable[np.ndarray], floats: list[float]) -> None:
        """Append points ``rows`` (each (d,)) with their checked values ``floats`` to the
        history and keep the best (the first of equal values)."""
        history = self.history
        for x, f in zip(rows, floats, strict=True):
            history.append((x.copy(), f))  # its own (d,) array: no view keeps a batch alive
            if f < self.best_f or self.best_x is None:
                self.best_f, self.best_x = f, x.copy()

    def result(
        self, message: str, seconds: float = 0.0, status: Status = Status.RUNNING
    ) -> OptimizeResult:
        """The current state as an :class:`OptimizeResult` (history copied)."""
        return self._result(message, seconds, status, list(self.history), self.diagnostics())

    def _result(
        self,
        message: str,
        seconds: float,
        status: Status,
        history: list[tuple[np.ndarray, float]],
        info: Mapping[str, Any],
    ) -> OptimizeResult:
        x = self.best_x if self.best_x is not None else self.bounds.mean(axis=1)
        return OptimizeResult(
            x=x.copy(),
            fun=self.best_f,
            nfev=len(self.history),
            nit=self.nit,
            success=self.best_x is not None,
            message=message,
            history=history,
            seconds=seconds,
            info=info,
            status=Status(status),
        )

    def run(
        self,
        fun: Callable[[np.ndarray], Any],
        *,
        max_evals: Any,
        target: float | None = None,
        time_limit: Any = None,
        callback: Callable[[OptimizeResult], object] | None = None,
        batch: Any = 1,
        vectorized: bool = False,
    ) -> OptimizeResult:
        """Minimise ``fun`` until budget, target, time limit, convergence or callback stop.

        ``batch`` points are asked at a time; with ``vectorized`` ``fun`` takes them all,
        (k, d), and returns (k,) values, else it is called on each (d,) point.
        """
        max_evals = check_max_evals(max_evals)
        time_limit = check_time_limit(time_limit)
        batch = int(check_positive("batch", batch))
        start = time.perf_counter()
        while (stop := self.stop_before_evaluating(max_evals, time_limit, start)) is None:
            asked = self.ask(min(batch, max_evals - len(self.history)))
            if vectorized:
                values = fun(asked.x.copy())
                if not isinstance(values, np.ndarray) or values.shape != (len(asked),):
                    raise ViewplanValueError(
                        f"a vectorized objective must return ({len(asked)},) values, got {values!r}"
                    )
            else:
                values = [fun(x.copy()) for x in asked.x]
            self.tell(asked, values)
            if (stop := self.stop_after_telling(target, callback, start)) is not None:
                break
        status, message = stop
        return self.result(message, time.perf_counter() - start, status)

    # -- stopping rules, shared by every run loop -------------------------------
    def stop_before_evaluating(
        self, max_evals: int, time_limit: float | None, start: float
    ) -> tuple[Status, str] | None:
        """Why no further evaluation may start (budget, convergence, time), or None."""
        if len(self.history) >= max_evals:
            return Status.MAX_EVALS, f"reached max_evals={max_evals}"
        if self.finished is not None:
            return self.finished
        if time_limit is not None and time.perf_counter() - start >= time_limit:
            return Status.TIME_LIMIT, f"reached time_limit={time_limit} s"
        return None

    def stop_after_telling(
        self,
        target: float | None,
        callback: Callable[[OptimizeResult], object] | None,
        start: float,
    ) -> tuple[Status, str] | None:
        """Why to stop after the latest tell (target reached, callback), or None.

        Calls ``callback`` with the intermediate result, in O(d): its history is the
        driver's own list (shared, not copied) and its ``info`` a :class:`LazyInfo`;
        its StopIteration means stop.
        """
        if target is not None and self.best_f <= target:
            return Status.TARGET, f"reached target={target}"
        if callback is not None:
            seconds = time.perf_counter() - start
            info = LazyInfo(self.diagnostics)
            try:
                callback(self._result("running", seconds, Status.RUNNING, self.history, info))
            except StopIteration:
                return Status.CALLBACK, "stopped by callback"
        return None


def minimize(
    fun: Callable[[np.ndarray], float],
    bounds: Sequence[Sequence[float]],
    method: str = "probabilistic",
    *,
    max_evals: int = 1000,
    target: float | None = None,
    time_limit: float | None = None,
    rng: Any = None,
    callback: Callable[[OptimizeResult], None] | None = None,
    **options: Any,
) -> OptimizeResult:
    """Minimise ``fun`` over the box ``bounds`` with the driver ``method``.

    Parameters
    ----------
    fun : callable on a (d,) float array returning a real number (NaN counts as +inf;
        anything else, e.g. None, a string or an array, is a ViewplanValueError).
    bounds : d pairs (low, high).
    method : a name from :func:`methods`.
    max_evals : evaluation budget; ``nfev`` never exceeds it.
    target : stop as soon as a value <= target is found.
    time_limit : seconds of wall time (finite, > 0), checked between evaluations.
    rng : numpy Generator or seed (an integer >= 0); same seed, same result.
    callback : called with the intermediate result after each tell; raise
        ``StopIteration`` to stop (the best point so far is returned).
    options : driver options (see each driver's docstring).
    """
    if target is not None and not isinstance(target, numbers.Real):
        raise ViewplanValueError(f"target must be a number, got {target!r}")
    max_evals = check_max_evals(max_evals)
    time_limit = check_time_limit(time_limit)
    driver = get_method(method)(bounds, rng=rng, **options)
    return driver.run(
        fun, max_evals=max_evals, target=target, time_limit=time_limit, callback=callback
    )
