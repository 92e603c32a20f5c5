"""Joint paths of the camera robot to a planned view (OMPL, the evaluator's collision model).

:class:`~viewplan.paths.checker.PathChecker` judges joint configurations and straight
joint-space motions with the evaluator's own fcl collision world;
:func:`~viewplan.paths.planning.plan_path` asks OMPL for a collision-free path between
two configurations; :func:`~viewplan.paths.reach.reachable_view` makes a plan
path-reachable (next IK branch, then next candidate). Imports here stay cheap: OMPL
loads only when a path is planned.
"""

from __future__ import annotations

from viewplan.paths.result import JointPath

__all__ = ["JointPath"]
