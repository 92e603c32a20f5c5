"""Robot kinematics: can the camera robot put the camera there?

Binary test: 0 when some IK branch reaches the pose within the joint limits, else
``settings.infeasible``. With ``settings.soft_kinematics`` an unreachable pose also pays
``infeasible`` per metre of reach deficit (or per radian of joint-limit violation for
joint-space candidates), so a search is pulled back toward the reachable region.

IK-reachable poses whose every branch is outside the joint limits (reach deficit 0)
pay ``infeasible`` per radian of the least limit violation over the branches
(:meth:`~viewplan.robots.base.RobotModel.limit_excess`: exact for the closed forms,
the least over the solutions found with the limits lifted for numerical-IK URDF
arms), or ``infeasible`` only where the model cannot measure it (``inf``).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import cast

import numpy as np

from viewplan.evaluation.base import CandidateBatch, Context, TestResult, ViewTest
from viewplan.evaluation.registry import register


def unreachable_badness(shortfall: np.ndarray, settings) -> np.ndarray:
    """Badness (n,) of candidates failing a binary test by ``shortfall`` (n,) (m or rad
    short of reach, joint limits or workspace planes): ``settings.infeasible``, plus
    ``infeasible`` per unit of shortfall with ``settings.soft_kinematics``."""
    soft = settings.infeasible * shortfall if settings.soft_kinematics else 0.0
    return settings.infeasible + soft


def shortfall(robot, flange2world: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(n,) how far poses (n, 4, 4) no branch reaches within the limits are from
    reachable: the reach deficit (m) when out of reach, else the least joint-limit
    excess (rad; 0 where the model cannot measure it); and (n,) out of reach."""
    deficit = robot.reach_deficit(flange2world)
    in_reach = deficit <= 0
    if in_reach.any():
        excess = robot.limit_excess(flange2world[in_reach])
        deficit[in_reach] = np.where(np.isfinite(excess), excess, 0.0)
    return deficit, ~in_reach


@register("kinematics")
class Kinematics(ViewTest):
    """0: reachable within the joint limits. >= ``infeasible``: not reachable."""

    vectorised = True
    binary = True

    def measure(self, batch: CandidateBatch) -> dict[str, np.ndarray]:
        _, _, valid, deficit, _ = self._ik(batch)
        reachable = valid.any(axis=1)
        badness = np.where(reachable, 0.0, unreachable_badness(deficit, self.workcell.settings))
        return {"badness": badness, "shortfall": deficit, "reachable": reachable}

    def _ik(self, batch: CandidateBatch):
        """IK of every candidate: flange2world (n, 4, 4), solutions (n, k, dof), valid
        (n, k) and :func:`shortfall`'s (n,) deficit (0 for reachable candidates) and
        (n,) out of reach."""
        robot = self.workcell.camera_robot
        flange2world = batch.cam2world @ self.workcell.flange2cam
        solutions, valid = robot.ik_batch(flange2world)
        deficit = np.zeros(len(batch))
        out_of_reach = np.zeros(len(batch), dtype=bool)
        unreachable = ~valid.any(axis=1)
        if unreachable.any():
            deficit[unreachable], out_of_reach[unreachable] = shortfall(
                robot, flange2world[unreachable]
            )
        return flange2world, solutions, valid, deficit, out_of_reach

    def __call__(self, context: Context) -> TestResult:
        """Fill in the missing cam2world / flange2world / joints of ``context``."""
        workcell = self.workcell
        if context.joints is not None:
            return self._from_joints(context)
        if context.flange2world is None:
            context.flange2world = context.cam2world @ workcell.flange2cam
        elif context.cam2world is None:
            context.cam2world = context.flange2world @ workcell.cam2flange
        solutions, valid = workcell.camera_robot.ik_batch(context.flange2world[None])
        return self._settle(context, solutions[0], valid[0], None)

    def settle_batch(
        self, batch: CandidateBatch
    ) -> tuple[Callable[[Context, int], TestResult], np.ndarray, np.ndarray]:
        """IK for every candidate of ``batch`` at once. Returns ``settle(context, i)``,
        which fills candidate i's ``context`` (made from ``batch.cam2world[i]``) and
        gives the result :meth:`__call__` would; (n, L, 4, 4) the camera robot's link
        frames at each candidate's first joints (its nearest-home branch), and (n,)
        which candidates have joints (the frames of the others are meaningless)."""
        flange2world, solutions, valid, deficit, out_of_reach = self._ik(batch)
        # The link frames of every candidate's branches, in one call.
        robot = self.workcell.camera_robot
        frames = robot.link_frames(solutions[valid]) if valid.any() else None
        first = np.concatenate([[0], np.cumsum(valid.sum(axis=1))])
        placed = valid.any(axis=1)
        if frames is None:
            nearest = np.zeros((len(batch), 0, 4, 4))
        else:
            nearest = frames[np.minimum(first[:-1], len(frames) - 1)]

        def settle(context: Context, index: int) -> TestResult:
            context.flange2world = flange2world[index]
            shortfall_of = (deficit[index], out_of_reach[index])
            result = self._settle(context, solutions[index], valid[index], shortfall_of)
            if frames is not None:
                context.branch_link2world = frames[first[index] : first[index + 1]]
            return result

        return settle, nearest, placed

    def _settle(self, context: Context, solutions, valid, known_shortfall) -> TestResult:
        """Set ``context``'s branches and joints from one pose's IK; ``known_shortfall``
        ((deficit, out of reach) of :func:`shortfall`) is computed when None and needed."""
        context.branches = solutions[valid]
        if len(context.branches):
            context.joints = context.branches[0]
            return TestResult(0.0, {"branches": len(context.branches)})
        if known_shortfall is None:
            flange2world = cast(np.ndarray, context.flange2world)  # set with the IK pose
            deficits, out = shortfall(self.workcell.camera_robot, flange2world[None])
            known_shortfall = (deficits[0], out[0])
        deficit, out_of_reach = known_shortfall
        badness = float(unreachable_badness(np.array(deficit), self.workcell.settings))
        if out_of_reach:
            return TestResult(badness, {"reach_deficit": float(deficit), "reason": "out of reach"})
        return TestResult(badness, {"limit_excess": float(deficit), "reason": "joint limits"})

    def _from_joints(self, context: Context) -> TestResult:
        workcell, robot = self.workcell, self.workcell.camera_robot
        joints = cast(np.ndarray, context.joints)  # given in joint space
        context.flange2world = robot.flange2world(joints)
        context.cam2world = context.flange2world @ workcell.cam2flange
        low, high = robot.joint_limits[:, 0], robot.joint_limits[:, 1]
        excess = np.maximum(low - joints, 0) + np.maximum(joints - high, 0)
        violation = float(np.sum(excess))
        if robot.within_limits(joints):
            context.branches = joints[None]
            return TestResult(0.0, {"branches": 1})
        context.joints = None
        badness = float(unreachable_badness(np.array(violation), workcell.settings))
        worst = int(np.argmax(excess))
        joint = getattr(robot, "joint_names", [f"q{i + 1}" for i in range(robot.dof)])[worst]
        detail = {"limit_violation": violation, "reason": "joint limits", "joint": joint}
        return TestResult(badness, detail)
