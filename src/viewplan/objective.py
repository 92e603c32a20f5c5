"""The planner's objective: badness (k,) of k search-space points, in this process or in
``workers`` processes.

Each batch the driver asks for is cut into chunks of :data:`CHUNK` consecutive points,
each evaluated with ``Evaluator.evaluate_many`` (one vectorised kinematics pass, then
each candidate's cascade). With ``workers > 1`` the chunks are shared by a pool of
processes, each holding its own evaluator of the scene. The chunks do not depend on the
number of workers, so neither do the values (vectorised numpy can differ in the last
bit between array lengths) nor the plan: only the batch size matters.
"""

from __future__ import annotations

import multiprocessing
import signal
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Any

import numpy as np

from viewplan.errors import ViewplanValueError
from viewplan.interrupts import raise_if_interrupted

#: Points per ``evaluate_many`` call, the unit of work handed to a worker.
CHUNK = 4
#: The worker process's (evaluator, search space), set by :func:`_start_worker`.
_WORKER: tuple[Any, Any] | None = None


def badness_of(evaluator, space, params: np.ndarray) -> np.ndarray:
    """Badness (k,) of the points ``params`` (k, d) of ``space`` (early discard on).

    Pose spaces map all points at once (``space.to_cam2world``) and go through
    ``evaluate_many``; joint-space candidates are evaluated one by one.
    """
    params = np.atleast_2d(params)
    if space.poses:
        evaluations = evaluator.evaluate_many(space.to_cam2world(params))
    else:
        evaluations = [evaluator.evaluate(**space.to_candidate(x)) for x in params]
    return np.array([evaluation.badness for evaluation in evaluations], dtype=float)


class BatchObjective:
    """Vectorised objective for ``Optimizer.run(..., vectorized=True)``.

    Only the times are kept here: the driver's ``OptimizeResult.history`` is the one
    record of what was evaluated; ``seconds[i]`` (s since the start) belongs to its
    ``i``-th entry, the end of the batch that evaluated it.

    Parameters
    ----------
    evaluator, space : this process's evaluator and search space.
    workers : processes evaluating each batch (1: this process, no pool).
    space_spec : ``(scene, space name, space options)`` rebuilding ``space`` in a
        worker (needed when ``workers > 1``).
    """

    def __init__(self, evaluator, space, *, workers: int = 1, space_spec=None):
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
            raise ViewplanValueError(f"workers must be a positive integer, got {workers!r}")
        self.evaluator = evaluator
        self.space = space
        self.workers = workers
        self.seconds: list[float] = []
        self._pool = None
        if workers > 1:
            self._pool = ProcessPoolExecutor(
                workers,
                mp_context=_context(),
                initializer=_start_worker,
                initargs=space_spec,
            )
        self.start = time.perf_counter()

    def __call__(self, params: np.ndarray) -> np.ndarray:
        raise_if_interrupted()  # a Ctrl-C that a library swallowed still ends the search
        params = np.atleast_2d(params)
        chunks = [params[start : start + CHUNK] for start in range(0, len(params), CHUNK)]
        if self._pool is None:
            parts = [badness_of(self.evaluator, self.space, chunk) for chunk in chunks]
        else:
            parts = list(self._pool.map(_worker_badness, chunks))
        values = np.concatenate(parts)
        now = time.perf_counter() - self.start
        self.seconds.extend([now] * len(params))
        return values

    def close(self) -> None:
        """Stop the worker processes (unfinished chunks are dropped)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None


def _context():
    """forkserver where it exists (no fork of a threaded parent; the server imports the
    evaluator once and forks each worker from it), else spawn."""
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(["viewplan.objective", "viewplan.evaluation.evaluator"])
    return context


def _start_worker(scene, space_name: str, space_options: dict) -> None:
    from viewplan.evaluation.evaluator import Evaluator
    from viewplan.spaces import make_space

    global _WORKER
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    evaluator = Evaluator(scene)
    space = make_space(space_name, scene, evaluator.workcell.camera_robot, **space_options)
    _WORKER = (evaluator, space)


def _worker_badness(params: np.ndarray) -> np.ndarray:
    assert _WORKER is not None, "the pool's initializer sets the worker's evaluator"
    evaluator, space = _WORKER
    return badness_of(evaluator, space, params)
