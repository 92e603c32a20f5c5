"""The planned joint path, as the plan and ``result.json`` carry it."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass(frozen=True)
class JointPath:
    """A collision-free joint-space path of the camera robot.

    waypoints : (k, dof) joint values (rad, or m for prismatic joints), start first,
        goal last; the robot moves in straight joint-space lines between them.
    length : sum of the Euclidean joint-space lengths of its segments (rad).
    seconds : wall time of planning, simplification and verification (s).
    planner : the OMPL planner's name (e.g. ``"RRTConnect"``).
    clearance : the smallest distance (m) to the environment every checked state keeps
        (see :class:`~viewplan.paths.checker.PathChecker`).
    step : the longest joint-space step (rad) between checked states along a segment.
    checks : collision checks made while planning.
    seed : the seed OMPL's random numbers were drawn with.
    branch : index of the goal's IK branch among the view's valid branches (nearest
        home first), or ``None`` when the goal was given as joints.
    """

    waypoints: np.ndarray
    length: float
    seconds: float
    planner: str
    clearance: float
    step: float
    checks: int
    seed: int
    branch: int | None = None

    @property
    def start(self) -> np.ndarray:
        return self.waypoints[0]

    @property
    def goal(self) -> np.ndarray:
        return self.waypoints[-1]

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready mapping (plain lists and numbers; units spelled out)."""
        return {
            "waypoints": np.asarray(self.waypoints, dtype=float).tolist(),
            "length": float(self.length),
            "seconds": float(self.seconds),
            "planner": self.planner,
            "clearance": float(self.clearance),
            "step": float(self.step),
            "checks": int(self.checks),
            "seed": int(self.seed),
            "branch": self.branch,
            "units": {"waypoints": "rad", "length": "rad", "clearance": "m", "seconds": "s"},
        }


def path_length(waypoints: np.ndarray) -> float:
    """Sum of Euclidean joint-space segment lengths of (k, dof) ``waypoints`` (rad)."""
    steps = np.diff(np.asarray(waypoints, dtype=float), axis=0)
    return float(np.linalg.norm(steps, axis=1).sum())
