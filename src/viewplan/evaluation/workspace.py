"""Workspace clipping planes: is the camera centre on the allowed side of every plane?

Binary test: 0 when ``normal . p >= offset`` for every plane, else
``settings.infeasible`` plus (with ``settings.soft_kinematics``) ``infeasible`` per
metre of summed plane violation.
"""

from __future__ import annotations

import numpy as np

from viewplan.evaluation.base import CandidateBatch, ViewTest
from viewplan.evaluation.kinematics import unreachable_badness
from viewplan.evaluation.registry import register


@register("workspace")
class Workspace(ViewTest):
    """0: inside every clipping plane. >= ``infeasible``: outside at least one."""

    vectorised = True
    binary = True

    def measure(self, batch: CandidateBatch) -> dict[str, np.ndarray]:
        workcell = self.workcell
        signed = batch.camera_position @ workcell.plane_normals.T - workcell.plane_offsets
        violation = np.maximum(-signed, 0.0).sum(axis=1)
        badness = np.where(violation > 0, unreachable_badness(violation, workcell.settings), 0.0)
        return {"badness": badness, "violation": violation}
