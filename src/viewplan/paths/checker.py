"""Collision checks of camera-robot joint configurations and motions.

The collision model is the evaluator's: the :class:`~viewplan.evaluation.workcell.Workcell`
collision world (the camera robot's moving link shapes and the camera body against the
obstacles and the other robots at their scene joints, plus the checked self pairs), so
a path state is valid exactly when the evaluator's collision test would pass it, with
a clearance margin on top.

Clearance: every path state keeps at least ``margin`` metres from the environment.
The default margin is the evaluator's ``clearance`` setting, lowered to what the two
ends of the path already have (a view may sit closer than ``clearance``: the evaluator
only charges a soft term for that), so the robot never comes closer to anything on the
way than at either end or than the evaluator's clearance.
"""

from __future__ import annotations

import numpy as np

from viewplan.evaluation.workcell import Workcell


class PathChecker:
    """Collision model for joint paths of ``workcell``'s camera robot.

    Parameters
    ----------
    workcell : the evaluator's workcell (``Evaluator(scene).workcell``).
    margin : clearance (m) every valid state keeps from the environment; 0 means
        "not colliding" only (the evaluator's binary collision test).
    """

    def __init__(self, workcell: Workcell, margin: float = 0.0):
        self.workcell = workcell
        self.robot = workcell.camera_robot
        self.margin = float(margin)
        self.checks = 0

    def clearance(self, joints) -> float:
        """Distance (m) from the moving shapes at ``joints`` (dof,) to the environment;
        0 when colliding (environment or a checked self pair)."""
        self.checks += 1
        link2world = self.robot.link_frames(np.asarray(joints, dtype=float))[0]
        report = self.workcell.collision_world.check(self.workcell.moving2world(link2world))
        return 0.0 if report.colliding else float(report.clearance)

    def is_valid(self, joints) -> bool:
        """Within the joint limits, not colliding, and clear by ``margin``."""
        joints = np.asarray(joints, dtype=float)
        if not self.robot.within_limits(joints):
            return False
        return self._clear(self.robot.link_frames(joints)[0])

    def _clear(self, link2world: np.ndarray) -> bool:
        """Not colliding and clear by ``margin`` at (n_links, 4, 4) link frames."""
        self.checks += 1
        world = self.workcell.collision_world
        report = world.check(self.workcell.moving2world(link2world), with_clearance=self.margin > 0)
        return not report.colliding and report.clearance >= self.margin

    def first_invalid(self, waypoints, step: float) -> tuple[int, np.ndarray] | None:
        """The first invalid state along ``waypoints`` (k, dof), each straight segment
        sampled so that consecutive states are at most ``step`` apart (rad, Euclidean),
        both ends included; ``(segment index, joints)`` or ``None`` if all are valid.
        (The joint box is convex: states between two in-limit waypoints are in limits.)"""
        waypoints = np.asarray(waypoints, dtype=float)
        outside = np.flatnonzero(~self.robot.within_limits(waypoints))
        if len(outside):
            return max(int(outside[0]) - 1, 0), waypoints[outside[0]]
        for index, (a, b) in enumerate(zip(waypoints[:-1], waypoints[1:], strict=True)):
            states = segment_states(a, b, step)
            states = states if index == 0 else states[1:]
            for joints, link2world in zip(states, self.robot.link_frames(states), strict=True):
                if not self._clear(link2world):
                    return index, joints
        if len(waypoints) == 1 and not self.is_valid(waypoints[0]):
            return 0, waypoints[0]
        return None


def segment_states(a, b, step: float) -> np.ndarray:
    """(n, dof) states from ``a`` to ``b`` (both included) on the straight joint-space
    line, evenly spaced at most ``step`` apart (rad); n >= 2."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    count = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
    fractions = np.linspace(0.0, 1.0, count + 1)[:, None]
    return a + fractions * (b - a)


def default_margin(checker: PathChecker, start, goal) -> float:
    """The evaluator's ``clearance`` lowered to the clearance of ``start`` and ``goal``
    (m): the margin a path between them can keep all the way."""
    setting = float(checker.workcell.settings.clearance)
    if setting <= 0:
        return 0.0
    return min(setting, checker.clearance(start), checker.clearance(goal))
