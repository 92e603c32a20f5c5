"""Why a candidate is infeasible, in words: the failed binary test and its cause."""

from __future__ import annotations

from typing import Any


def infeasible_reason(evaluation) -> str | None:
    """One phrase naming why ``evaluation`` is infeasible, or None if it is feasible.

    The first failed binary test in cascade order decides: ``"out of reach by 0.12 m"``,
    ``"joint limits (q3 by 0.05)"``, ``"outside the workspace by 0.03 m"``,
    ``"collision: ur5.forearm_link with post"``; a candidate discarded before its
    binary tests ran is ``"discarded at <test> before the binary tests"``.
    """
    if evaluation.feasible:
        return None
    details: dict[str, dict[str, Any]] = evaluation.details
    kinematics = details.get("kinematics", {})
    if kinematics.get("reason") == "out of reach":
        return f"out of reach by {kinematics.get('reach_deficit', 0.0):.3g} m"
    if kinematics.get("reason") == "joint limits":
        joint = kinematics.get("joint")
        if joint is None:
            excess = kinematics.get("limit_excess", 0.0)
            if 0.0 < excess < float("inf"):
                return f"joint limits (the nearest IK solution is {excess:.3g} outside them)"
            return "joint limits (no IK solution found within them)"
        return f"joint limits ({joint} by {kinematics['limit_violation']:.3g})"
    workspace = details.get("workspace", {})
    if workspace.get("violation", 0.0) > 0:
        return f"outside the workspace by {workspace['violation']:.3g} m"
    pair = details.get("collision", {}).get("colliding_pair")
    if pair:
        return f"collision: {pair[0]} with {pair[1]}"
    if evaluation.discarded_at is not None:
        return f"discarded at {evaluation.discarded_at} before the binary tests"
    return "a binary test failed"
