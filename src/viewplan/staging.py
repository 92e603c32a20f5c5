"""Staged search of the pose and joints spaces: the upright space first, then locally.

Searched in one stage, the 6-D pose box and the joint box lose to the 3-D upright space
(benchmarks/results/spaces.md): a Delaunay triangulation of 1,000 points in 6-D still has
huge simplices, most of the pose box turns the camera off the task (the look-at
orientation is the one that sees it), and a random joint vector sees the task about one
time in 100 (probing.py). But the upright views are a slice of the pose space (rotation
offset 0) and each maps to joint vectors by IK, so a space with
:attr:`~viewplan.spaces.SearchSpace.staged_from` is searched in two stages:

1. **global**: the chosen driver searches the upright space (the target's position box)
   with :data:`GLOBAL_SHARE` of the budget;
2. **local**: the :data:`STARTS` best distinct upright views are lifted into the target
   space (:meth:`~viewplan.spaces.SearchSpace.lift`: pose, offset 0, their values known;
   joints, every IK branch, evaluated) and
   :class:`~viewplan.optimize.sequential.MultiStart` descends from them, best first,
   with the rest of the budget.

Every evaluation of both stages counts in the one budget, the one ``rng`` seeds both
(same seed, same plan), and the result's history holds both stages in order, in the
target space's coordinates (:meth:`~viewplan.spaces.SearchSpace.embed`: NaN rows for
upright views in joint space); :class:`Stage` records each stage's own run.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from viewplan.objective import BatchObjective
from viewplan.optimize.api import Optimizer, OptimizeResult, Status
from viewplan.optimize.sequential import MultiStart
from viewplan.spaces import SearchSpace

#: Share of the budget the global (upright) stage spends.
GLOBAL_SHARE = 0.6
#: Upright views lifted into the target space to start the local descents.
STARTS = 4
#: Lifted views lie at least this far apart (upright unit cube): distinct basins.
MIN_SEPARATION = 0.05
#: Ends of the global stage after which the local stage runs; the others (target, time
#: limit, callback, interruption, gain_tol convergence) are the caller's and end the search.
GOES_ON = (Status.MAX_EVALS, Status.STAGE_FINISHED, Status.BACKEND_FINISHED)


@dataclass(frozen=True)
class Stage:
    """One stage of a staged search: its space, driver and own run (``result``, in the
    stage's coordinates)."""

    space: str
    method: str
    result: OptimizeResult

    @property
    def evaluations(self) -> int:
        return self.result.nfev


def distinct_best(
    history: list[tuple[np.ndarray, float]], bounds: np.ndarray, k: int
) -> np.ndarray:
    """Up to ``k`` points (m, d0) of ``history`` with the lowest finite values, each at
    least :data:`MIN_SEPARATION` (unit cube of ``bounds``) from the ones before."""
    values = np.array([f for _, f in history])
    points = np.array([x for x, _ in history]).reshape(len(history), -1)
    units = (points - bounds[:, 0]) / (bounds[:, 1] - bounds[:, 0])
    chosen: list[int] = []
    for i in np.argsort(values, kind="stable"):
        if not np.isfinite(values[i]) or len(chosen) == k:
            break
        if all(np.linalg.norm(units[i] - units[j]) >= MIN_SEPARATION for j in chosen):
            chosen.append(int(i))
    return points[chosen]


class StagedRun:
    """The two stages of a staged search of ``space`` within one budget (module doc).

    Parameters
    ----------
    space : the target space (``staged_from`` set).
    source : the space of the global stage (upright, the target's position box).
    driver : the global stage's driver, built on ``source.bounds``; ``method`` its name.
    rng : the Generator the driver uses (it seeds the local stage too).
    objectives : ``objectives(space)`` the :class:`BatchObjective` of a stage's space.
    """

    def __init__(
        self,
        space: SearchSpace,
        source: SearchSpace,
        driver: Optimizer,
        method: str,
        rng: np.random.Generator,
        objectives: Callable[[SearchSpace], BatchObjective],
    ) -> None:
        self.space, self.source, self.driver, self.method = space, source, driver, method
        self.rng, self.objectives = rng, objectives
        self.stages: list[Stage] = []
        self.running: tuple[SearchSpace, str, Optimizer] | None = None
        self.seconds: list[float] = []  # per evaluation, since the search started
        self.start = time.perf_counter()

    @property
    def history(self) -> list[tuple[np.ndarray, float]]:
        """Every evaluation so far, stage by stage, in the stages' own coordinates."""
        runs = [s.result.history for s in self.stages]
        if self.running is not None:
            runs.append(self.running[2].history)
        return [entry for run in runs for entry in run]

    def run(
        self,
        *,
        max_evals: int,
        target: float | None,
        time_limit: float | None,
        callback: Callable[[OptimizeResult], None] | None,
        batch: int,
    ) -> OptimizeResult:
        """Both stages; the result in the target space (its history: every evaluation)."""
        first = min(max_evals, max(1, round(GLOBAL_SHARE * max_evals)))
        limits: dict[str, Any] = {"target": target, "callback": callback, "batch": batch}
        result = self._stage(self.source, self.method, self.driver, first, time_limit, **limits)
        left = max_evals - result.nfev
        if result.status in GOES_ON and left > 0:
            starts, values = self._starts(result)
            spent = time.perf_counter() - self.start
            remaining = None if time_limit is None else time_limit - spent
            if len(starts) and (remaining is None or remaining > 0):
                local = MultiStart(
                    self.space.bounds, rng=self.rng, starts=starts, start_values=values
                )
                self._stage(self.space, "multistart", local, left, remaining, **limits)
        return self.combined()

    def _stage(
        self,
        space: SearchSpace,
        method: str,
        driver: Optimizer,
        max_evals: int,
        time_limit: float | None,
        *,
        target: float | None,
        callback: Callable[[OptimizeResult], None] | None,
        batch: int,
    ) -> OptimizeResult:
        """Run one stage to its end; record it in :attr:`stages`."""
        objective = self.objectives(space)
        offset = objective.start - self.start
        self.running = (space, method, driver)
        try:
            result = driver.run(
                objective,
                max_evals=max_evals,
                target=target,
                time_limit=time_limit,
                callback=self._shifted(callback),
                batch=batch,
                vectorized=True,
            )
        finally:
            objective.close()
            self.seconds.extend(offset + s for s in objective.seconds)
        self.running = None
        self.stages.append(Stage(space.name, method, result))
        return result

    def _shifted(self, callback):
        """``callback`` seeing the whole search's evaluations and record, not a stage's."""
        if callback is None:
            return None
        done = sum(s.evaluations for s in self.stages)
        best = min((s.result.fun for s in self.stages), default=np.inf)

        def whole(result: OptimizeResult) -> None:
            callback(replace(result, nfev=result.nfev + done, fun=min(result.fun, best)))

        return whole

    def _starts(self, result: OptimizeResult) -> tuple[np.ndarray, np.ndarray]:
        """Start points (m, d) of the local stage and their values (NaN: not known)."""
        views = distinct_best(result.history, self.source.bounds, STARTS)
        if len(views) == 0:
            return np.zeros((0, self.space.dim)), np.zeros(0)
        exact = np.isfinite(self.space.embed(self.source, views)).all(axis=1)
        values = {tuple(x): f for x, f in result.history}
        points: list[np.ndarray] = []
        known: list[float] = []
        for view, branches, same in zip(
            views, self.space.lift(self.source, views), exact, strict=True
        ):
            points.extend(branches)
            known.extend([values[tuple(view)] if same else np.nan] * len(branches))
        return np.array(points).reshape(-1, self.space.dim), np.array(known)

    def interrupted(self, message: str) -> OptimizeResult:
        """The search so far, after the stage under way was interrupted."""
        if self.running is not None:
            space, method, driver = self.running
            seconds = time.perf_counter() - self.start
            result = driver.result(message, seconds, status=Status.INTERRUPTED)
            self.stages.append(Stage(space.name, method, result))
            self.running = None
        return self.combined()

    def combined(self) -> OptimizeResult:
        """The search as one result in the target space's coordinates: every stage's
        evaluations in order, the global stage's embedded (NaN rows where a view is
        no point of the target space); ``x`` the best point of the target space."""
        history: list[tuple[np.ndarray, float]] = []
        for stage in self.stages:
            points = np.array([x for x, _ in stage.result.history]).reshape(stage.evaluations, -1)
            if stage.space != self.space.name:
                points = self.space.embed(self.source, points)
            history += [(x, f) for x, (_, f) in zip(points, stage.result.history, strict=True)]
        last = self.stages[-1].result
        words = "; ".join(
            f"{s.space} ({s.method}, {s.evaluations} evaluations): {s.result.message}"
            for s in self.stages
        )
        x, fun = self._best(history)
        return OptimizeResult(
            x=x,
            fun=fun,
            nfev=len(history),
            nit=sum(s.result.nit for s in self.stages),
            success=bool(history),
            message=f"staged search: {words}",
            history=history,
            seconds=time.perf_counter() - self.start,
            info=last.info,
            status=last.status,
        )

    def _best(self, history: list[tuple[np.ndarray, float]]) -> tuple[np.ndarray, float]:
        """The best point of the target space evaluated, else the best global view lifted
        (its first branch), else the box centre; and its value."""
        told = [(x, f) for x, f in history if np.isfinite(x).all()]
        if told:
            return min(told, key=lambda entry: entry[1])
        global_run = self.stages[0].result
        if global_run.history:
            branches = self.space.lift(self.source, global_run.x[None])[0]
            if len(branches):
                return branches[0], global_run.fun
        return self.space.bounds.mean(axis=1), np.inf
