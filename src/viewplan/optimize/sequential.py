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
from typing import Any

import numpy as np

from viewplan.errors import ViewplanValueError
from viewplan.optimize.api import Optimizer, Status

Search = Generator[np.ndarray, np.ndarray, None]


class SequentialOptimizer(Optimizer):
    """Base for drivers whose search is a generator on the unit cube [0, 1]^d."""

    def __init__(self, bounds: Any, *, rng: Any = None, **options: Any) -> None:
        super().__init__(bounds, rng=rng, **options)
        self._steps = self._search()
        self._batch_no = 0
        self._batch = self._next_batch(None)
        self._handed_out = 0
        self._values = np.full(len(self._batch), np.nan)  # told values of the batch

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
        return self.to_box(np.clip(np.atleast_2d(unit_points), 0.0, 1.0))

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
        if not np.isnan(self._values).any():
            values, self._handed_out = self._values, 0
            self._batch = self._next_batch(values)
            self._values = np.full(len(self._batch), np.nan)
