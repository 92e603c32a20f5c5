"""Ask/tell for drivers written as one generator over the unit cube.

Sequential algorithms (line searches, simplex moves, annealing chains, CMA-ES
generations) read most clearly as a loop. A :class:`SequentialOptimizer` writes that
loop as a generator :meth:`~SequentialOptimizer._search` that yields a batch of points in
the unit cube, (k, d), and receives their values, (k,)::

    values = yield points

The base hands the batch out through ``ask`` (in pieces if ``ask(n)`` asks for fewer),
each point tagged with its place in the batch, and resumes the generator once every
point of the batch has been told. Points told that the batch did not ask for are only
recorded in the history.
"""

from __future__ import annotations

from collections.abc import Generator, Sequence
from typing import Any, cast

import numpy as np

from viewplan.errors import ViewplanValueError
from viewplan.optimize import region_kernels
from viewplan.optimize.api import Optimizer, Status, check_positive

Search = Generator[np.ndarray, np.ndarray, None]


class SequentialOptimizer(Optimizer):
    """Base for drivers whose search is a generator on the unit cube [0, 1]^d (its
    points clipped to the cube, mapped to the box and clipped to it, once per batch)."""

    asks_in_box = True  # see Optimizer

    def __init__(self, bounds: Any, *, rng: Any = None, **options: Any) -> None:
        super().__init__(bounds, rng=rng, **options)
        self._steps = self._search()
        self._batch_no = 0
        self._batch = self._next_batch(None)
        self._handed_out = 0
        self._values = np.empty(len(self._batch))  # told values of the batch
        self._told = 0  # how many of them (each point is told once: tell takes it by id)

    # -- what a driver writes -------------------------------------------------
    def _search(self) -> Search:
        """Yield (k, d) unit-cube points, receive their (k,) values; loop forever."""
        raise NotImplementedError

    def finished_why(self) -> str:
        """The message of a search whose generator has returned."""
        return f"{self.name} converged"

    # -- helpers for drivers --------------------------------------------------
    def start_point(self, x0: Sequence[float] | np.ndarray | None) -> np.ndarray | None:
        """Validate a user start point ``x0`` (d,) in the box; return it in unit cube."""
        if x0 is None:
            return None
        start = np.asarray(x0, dtype=float).reshape(-1)
        if start.shape != (self.dim,) or not np.all(np.isfinite(start)):
            raise ViewplanValueError(f"{self.name}: x0 must be {self.dim} finite numbers")
        if np.any(start < self.bounds[:, 0]) or np.any(start > self.bounds[:, 1]):
            raise ViewplanValueError(f"{self.name}: x0 must lie inside the bounds")
        return self.to_unit(start)

    # -- ask/tell plumbing ----------------------------------------------------
    def _next_batch(self, values: np.ndarray | None) -> np.ndarray:
        self._batch_no += 1
        try:
            unit_points = self._steps.send(values)  # type: ignore[arg-type]  # None primes it
        except StopIteration:  # a search that ends (a descent without restarts)
            self.finish(Status.STAGE_FINISHED, self.finished_why())
            return np.empty((0, self.dim))
        units = np.asarray(unit_points, dtype=float)
        return region_kernels.box_points(units if units.ndim == 2 else np.atleast_2d(units),
                                         self.bounds)  # fmt: skip

    def _ask(self, n: int) -> tuple[np.ndarray, list[Any]]:
        start = self._handed_out
        if self.finished is not None:
            raise ViewplanValueError(f"{self.name}: the search has finished ({self.finished[1]})")
        if start == len(self._batch):
            raise ViewplanValueError(f"{self.name}: tell the values of the asked points first")
        self._handed_out = min(start + n, len(self._batch))
        tags = [(self._batch_no, i) for i in range(start, self._handed_out)]
        return self._batch[start : self._handed_out], tags

    def _tell(self, xs: np.ndarray, fs: np.ndarray, tags: list[Any]) -> None:
        for tag, value in zip(tags, fs.tolist(), strict=True):
            if tag is not None and tag[0] == self._batch_no:  # other points: history only
                self._values[tag[1]] = value
                self._told += 1
        if self._told == len(self._values):
            values, self._handed_out, self._told = self._values, 0, 0
            self._batch = self._next_batch(values)
            self._values = np.empty(len(self._batch))


class MultiStart(SequentialOptimizer):
    """Local descents from given start points, best first: the local stage of a staged
    search (:mod:`viewplan.staging`).

    The starts whose values are unknown are evaluated first, in one batch; then, in
    order of value, each start begins a descent of the local driver chain ``method``
    (``"neldermead"``, ``"bfgs"``, ``"gradient"`` or several joined by ``"+"``, each
    run without restarts and handing its best point to the next). Once every start is
    spent, descents restart from the best point found with the first step halved each
    time, so a run uses its whole budget.

    Options
    -------
    starts : (k, d) start points in the box (required).
    start_values : (k,) their values where known (NaN: evaluate it); default all NaN.
    method : the local driver chain (default ``"neldermead"``).
    initial_size : first step (Nelder-Mead simplex edge, line-search trial), unit-cube
        units (default 0.05).
    xtol : a descent has converged when its moves are this short, unit-cube units
        (default 1e-5).
    """

    name = "multistart"

    def _configure(  # type: ignore[override]  # a driver's own options
        self,
        *,
        starts: Any = None,
        start_values: Any = None,
        method: str = "neldermead",
        initial_size: float = 0.05,
        xtol: float = 1e-5,
    ) -> None:
        if starts is None:
            raise ViewplanValueError(f"{self.name}: option starts is required")
        points = np.asarray(starts, dtype=float)
        if points.ndim != 2 or points.shape[1] != self.dim or len(points) == 0:
            raise ViewplanValueError(f"{self.name}: starts must be (k, {self.dim}) points")
        self.starts = np.array([cast(np.ndarray, self.start_point(p)) for p in points])
        values = np.full(len(points), np.nan) if start_values is None else start_values
        self.start_values = np.asarray(values, dtype=float).reshape(-1)
        if self.start_values.shape != (len(points),):
            raise ViewplanValueError(f"{self.name}: start_values must have one value per start")
        self.chain = str(method).split("+")
        if not set(self.chain) <= {"neldermead", "bfgs", "gradient"}:
            raise ViewplanValueError(f"{self.name}: method must chain neldermead, bfgs, gradient")
        self.initial_size = check_positive("initial_size", initial_size)
        self.xtol = check_positive("xtol", xtol)
        self.descents = 0

    def diagnostics(self) -> dict[str, Any]:
        return {"descents": self.descents}

    def _search(self) -> Search:
        values = self.start_values.copy()
        unknown = np.flatnonzero(np.isnan(values))
        if unknown.size:
            values[unknown] = yield self.starts[unknown]
        order = np.argsort(values, kind="stable")
        starts = [(self.starts[i], float(values[i])) for i in order if np.isfinite(values[i])]
        record = starts[0] if starts else (self.starts[order[0]], float(values[order[0]]))
        size = self.initial_size
        while True:
            for start in starts or [record]:
                end = yield from self._descend(*start, size)
                record = min(record, end, key=lambda pair: pair[1])
            starts, size = [record], 0.5 * size

    def _descend(self, start: np.ndarray, value: float, size: float) -> Generator[
        np.ndarray, np.ndarray, tuple[np.ndarray, float]
    ]:  # fmt: skip
        """One descent of the chain from ``start`` (unit cube), value known; returns
        its best (point, value) in unit-cube coordinates."""
        from viewplan.optimize.api import get_method

        self.descents += 1
        point = start
        for method in self.chain:
            steps = {"neldermead": {"initial_size": size, "xtol": self.xtol}}
            options = steps.get(method, {"initial_step": size, "min_step": self.xtol})
            driver = get_method(method)(
                self.bounds, rng=self.rng, x0=self.to_box(point), restart=False, **options
            )
            driver.tell(driver.ask(1), [value])  # every local driver starts at x0, known
            while driver.finished is None:
                asked = driver.ask(len(self.starts) + self.dim + 1)
                driver.tell(asked, (yield self.to_unit(asked.x)))
            point, value = self.to_unit(cast(np.ndarray, driver.best_x)), driver.best_f
        return point, value
