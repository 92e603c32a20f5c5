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

    def camera_track(self, robot, cam2flange: np.ndarray, step: float = 0.02) -> np.ndarray:
        """(n, 3) world positions (m) of the camera centre along the path, the joints
        sampled at most ``step`` apart (rad) on each straight segment."""
        from viewplan.paths.checker import segment_states

        states = [self.waypoints[:1]]
        for a, b in zip(self.waypoints[:-1], self.waypoints[1:], strict=True):
            states.append(segment_states(a, b, step)[1:])
        flange2world = robot.link_frames(np.concatenate(states))[:, -1]
        return (flange2world @ np.asarray(cam2flange, dtype=float))[:, :3, 3]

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
