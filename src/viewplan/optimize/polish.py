"""The local polish of the region searches: a bounded chain of local descents.

A region search refines its structure far more slowly than a local descent walks down
a smooth basin. :class:`Polish` watches the search's best sample and, once it has
stalled, runs a chain of registered local drivers (``bfgs``, ``neldermead``,
``gradient``, each without restarts) from it within a budget. While a polish is active
the region search hands its asks and tells to it; polish samples stay out of the region
structure and the model.
"""

from __future__ import annotations

import math
from typing import Any, cast

import numpy as np

from viewplan.errors import ViewplanValueError
from viewplan.optimize.api import Optimizer, Status, check_positive, get_method

STAGE_OPTIONS = {  # local drivers a polish can run, with their options
    "bfgs": {},
    "neldermead": {"initial_size": 0.02, "xtol": 1e-8},
    "gradient": {"initial_step": 0.02, "min_step": 1e-8},
}
# A stage followed by another hands over once its moves are this short (unit cube), or
# (BFGS) once a line search needs more than 2 halvings: its quadratic model does not fit.
# BFGS's short moves near a smooth minimum are its convergence, not a kink (those fail
# the line search), so it keeps going down to 1e-5.
HANDOVER_OPTIONS = {
    "bfgs": {"min_step": 1e-5, "max_backtracks": 2},
    "gradient": {"min_step": 1e-3},
    "neldermead": {"xtol": 1e-3},
}
STALL_FRACTION = 1e-3  # a record counts as progress when it falls by this * spread


class Polish:
    """A bounded local descent from a global search's stalled record.

    When the record (best sample) of the global search has not fallen by more than
    ``STALL_FRACTION`` of the values' robust spread for ``patience`` samples, or the
    search has converged, and the record is new since the last polish, the chain
    ``method`` starts from it and runs until its last stage converges or it has spent
    ``evals`` samples. Each stage but the last hands over early
    (:data:`HANDOVER_OPTIONS`); a stage is done when its driver's run finishes with
    status ``STAGE_FINISHED``.

    Parameters
    ----------
    bounds : (d, 2) the search box.  rng : the search's Generator (shared).
    method : one of :data:`STAGE_OPTIONS`, or several joined by ``"+"``.
    patience : samples without progress before a polish (default 4 (d + 1)).
    evals : samples per polish (default 30 d).
    """

    def __init__(self, bounds: np.ndarray, rng: np.random.Generator, *,
                 method: str = "bfgs+neldermead", patience: Any = None,
                 evals: Any = None) -> None:  # fmt: skip
        dim = len(bounds)
        if not set(str(method).split("+")) <= set(STAGE_OPTIONS):
            raise ViewplanValueError(
                f"option polish_method must be one of {tuple(STAGE_OPTIONS)}, got {method!r}"
            )
        self.bounds, self.rng, self.method = bounds, rng, str(method)
        self.patience = 4 * (dim + 1) if patience is None else int(
            check_positive("polish_patience", patience)
        )  # fmt: skip
        self.evals = 30 * dim if evals is None else int(check_positive("polish_evals", evals))
        self.count = 0  # polishes started
        self.stage: Optimizer | None = None
        self._stages_left: list[str] = []
        self._spent = 0
        self._record = math.inf  # the global record at the last progress
        self._polished = math.inf  # the global record when the last polish started
        self._stall = 0

    @property
    def active(self) -> bool:
        """A polish is under way: ask and tell go to it."""
        return self.stage is not None

    def observe(
        self,
        count: int,
        record_f: float,
        record_x: np.ndarray | None,
        spread: float,
        converged: bool,
    ) -> None:
        """``count`` new global samples; the global record is ``record_f`` at ``record_x``
        (box); ``spread`` the values' robust spread. Starts a polish when it is due."""
        if record_f < self._record - STALL_FRACTION * spread:
            self._stall = 0
        self._record = min(self._record, record_f)
        self._stall += count
        due = self._stall >= self.patience or converged
        if due and record_f < self._polished and spread > 0.0 and record_x is not None:
            self.count += 1
            self._spent = 0
            self._polished = record_f
            first, *self._stages_left = self.method.split("+")
            self.stage = self._stage(first, np.asarray(record_x, dtype=float), record_f)

    def ask(self, n: int) -> tuple[np.ndarray, list[Any]]:
        """Up to ``n`` points (k, d) of the current stage and their tags (the polish
        must be active). The stage's own ``_ask``: the search's :meth:`Optimizer.ask`
        clips and hands them out, so the stage's public ask would only do it twice."""
        points, tags = cast(tuple[np.ndarray, list[Any]], cast(Optimizer, self.stage)._ask(n))
        return points, tags

    def tell(self, xs: np.ndarray, fs: np.ndarray, tags: list[Any]) -> None:
        """Values ``fs`` (k,) of points ``xs`` (k, d) from :meth:`ask` with their
        ``tags``, as the search's :meth:`Optimizer.tell` hands them on (clipped to the
        box, values checked); recorded in the stage's history and best as its own tell
        would. Ends the stage or the polish when due."""
        stage = cast(Optimizer, self.stage)
        stage._record(xs, fs.tolist())
        stage._tell(xs, fs, tags)
        self._spent += len(fs)
        done = stage.finished is not None and stage.finished[0] is Status.STAGE_FINISHED
        if self._spent >= self.evals or (done and not self._stages_left):
            self.stage = None
        elif done:  # hand the best point on to the next stage
            best_x, best_f = cast(np.ndarray, stage.best_x), stage.best_f
            self.stage = self._stage(self._stages_left.pop(0), best_x, best_f)

    def _stage(self, method: str, start_x: np.ndarray, start_f: float) -> Optimizer:
        """Local driver ``method`` started at ``start_x`` (box units), its value known."""
        handover = HANDOVER_OPTIONS[method] if self._stages_left else {}
        options = STAGE_OPTIONS[method] | handover
        driver = get_method(method)(self.bounds, rng=self.rng, x0=start_x, restart=False,
                                    **options)  # fmt: skip
        driver.tell(driver.ask(1), [start_f])  # every local driver starts at x0, known
        return driver
