"""The :class:`Plan` a search returns, its ``result.json`` and why the search stopped."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: Why a search stopped (``Plan.stop``, ``result.json``'s ``stop``): the evaluation
#: budget, the time limit, a view at or below ``target``, the driver's convergence
#: (diminishing expected gain, ``gain_tol``, or its own rule), the callback, or Ctrl-C.
STOPS = ("max_evals", "time_limit", "target", "converged", "callback", "interrupted")

RESULT_KEYS = (
    "camera_to_world",
    "joints",
    "badness",
    "breakdown",
    "feasible",
    "worst_occluder",
    "evaluations",
    "seconds",
    "stop",
    "method",
    "seed",
    "space",
    "scene",
    "robot",
    "joint_names",
    "ik_branch",
    "flange_pose",
    "camera_pose",
    "units",
    "path",
)


@dataclass
class Plan:
    """The outcome of :func:`viewplan.planner.plan`.

    cam2world : (4, 4) camera-to-world pose of the best candidate (metres).
    joints : (dof,) camera robot joints reaching it, or ``None`` if unreachable.
    badness : its total weighted badness (0 ideal, > 1 marginal).
    breakdown : test name -> weighted badness, every test run (``full=True``).
    feasible : reachable and collision free.
    worst_occluder : name of the object hiding most of the task, or ``None``.
    evaluations : evaluations the driver was told of (its ``nfev``).
    seconds : wall time of the search (s).
    stop : why the search stopped, one of :data:`STOPS`; message : the driver's words.
    history_params : (n, d) every evaluated point in order; history_f : (n,) values
    (NaN as inf), both from the driver's ``result.history``;
    history_seconds : (n,) time since the search start at each evaluation (s).
    evaluation : the winner's full ``Evaluation``; result : the driver's ``OptimizeResult``.
    robot : the camera robot's model (joint names, frames and IK branch in result.json).
    robots : name -> RobotModel of every robot, as the evaluator built them (for pictures).
    path : the :class:`~viewplan.paths.JointPath` from the current joints to ``joints``
        (planned with ``require_path``), or ``None``.
    stages : the search's :class:`~viewplan.staging.Stage` records in order, each with
        its space, driver and own ``OptimizeResult`` (one for a search in one stage). In a
        staged search ``history_params`` holds the upright stage's views in this space's
        coordinates, NaN rows in joint space (a pose is no single joint vector).
    """

    cam2world: np.ndarray
    joints: np.ndarray | None
    badness: float
    breakdown: dict[str, float]
    feasible: bool
    worst_occluder: str | None
    evaluations: int
    seconds: float
    method: str
    seed: int
    space: str
    scene_name: str
    scene_file: str | None
    stop: str
    message: str
    history_params: np.ndarray
    history_f: np.ndarray
    history_seconds: np.ndarray
    evaluation: Any = field(repr=False)
    result: Any = field(repr=False)
    robot: Any = field(default=None, repr=False)
    robots: Any = field(default=None, repr=False)
    path: Any = None
    stages: tuple[Any, ...] = ()

    @property
    def interrupted(self) -> bool:
        return self.stop == "interrupted"

    def to_dict(self) -> dict[str, Any]:
        """The ``result.json`` mapping (plain JSON types, exactly :data:`RESULT_KEYS`)."""
        return {
            "camera_to_world": np.asarray(self.cam2world, dtype=float).tolist(),
            "joints": None if self.joints is None else [float(q) for q in self.joints],
            "badness": _json_float(self.badness),
            "breakdown": {name: _json_float(v) for name, v in self.breakdown.items()},
            "feasible": bool(self.feasible),
            "worst_occluder": self.worst_occluder,
            "evaluations": int(self.evaluations),
            "seconds": float(self.seconds),
            "stop": self.stop,
            "method": self.method,
            "seed": int(self.seed),
            "space": self.space,
            "scene": {"name": self.scene_name, "file": self.scene_file},
            **self._robot_fields(),
        }

    def _robot_fields(self) -> dict[str, Any]:
        """Joint names, IK branch, flange/camera poses, units, path (:mod:`viewplan.export`)."""
        from viewplan.export import ik_branch, robot_fields

        evaluation = self.evaluation
        branch = None
        if self.path is not None:
            branch = self.path.branch
        elif self.joints is not None:
            branch = ik_branch(self.robot, evaluation.flange2world, self.joints)
        return robot_fields(
            self.robot, self.joints, evaluation.flange2world, self.cam2world, branch, self.path
        )

    def to_json(self) -> str:
        """``result.json`` text (see :meth:`to_dict`)."""
        return json.dumps(self.to_dict(), indent=2, allow_nan=False)


def _json_float(value: float) -> float | None:
    return float(value) if math.isfinite(value) else None


def stop_of(result) -> str:
    """Which of :data:`STOPS` ended the driver's run (an ``OptimizeResult``): its
    ``status`` in words; a stage's or a third-party optimiser's own end counts as
    ``converged``."""
    name = result.status.name.lower()
    return "converged" if name in ("stage_finished", "backend_finished") else name
