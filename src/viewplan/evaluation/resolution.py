"""Resolution: does the task's farthest point get ``camera.min_resolution`` px/mm?

Achieved resolution at depth z (m, along the optical axis) is min(fx, fy) / (1000 z)
pixels per millimetre (the coarser image axis); the farthest task vertex (depth clamped
to the near plane) is the worst.
badness = (required / achieved)^2 - 1 when below the requirement, else 0.
0: requirement met. 1: achieved resolution is 1/sqrt(2) of the requirement.
"""

from __future__ import annotations

import numpy as np

from viewplan.evaluation.base import CandidateBatch, ViewTest
from viewplan.evaluation.registry import register


@register("resolution")
class Resolution(ViewTest):
    """0: at least ``min_resolution`` px/mm everywhere on the task. 1: 1/sqrt(2) of it."""

    vectorised = True

    def measure(self, batch: CandidateBatch) -> dict[str, np.ndarray]:
        workcell = self.workcell
        _, farthest = batch.task_depth_range
        depth = np.maximum(farthest, workcell.z_near)
        focal = min(workcell.camera_matrix[0, 0], workcell.camera_matrix[1, 1])
        achieved = focal / (1000.0 * depth)
        badness = np.maximum((workcell.min_resolution / achieved) ** 2 - 1.0, 0.0)
        return {"badness": badness, "pixels_per_mm": achieved}
