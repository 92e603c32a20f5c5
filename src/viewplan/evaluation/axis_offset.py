"""Camera-axis offset: angle between the optical axis and the line of sight to the
task's aim point (``task.aim``, default the centre of its hull), pulling the view
toward the task.

badness = (angle / half_fov)^2, half_fov the smaller of the horizontal and vertical
half fields of view, atan(width / (2 fx)) and atan(height / (2 fy)).
0: the aim point is on the axis. 1: it is half the narrower field of view off it.
"""

from __future__ import annotations

import numpy as np

from viewplan.evaluation.base import CandidateBatch, ViewTest
from viewplan.evaluation.registry import register


def half_field_of_view(camera_matrix: np.ndarray, image_size) -> float:
    """The smaller of the horizontal and vertical half fields of view (rad)."""
    width, height = image_size
    return float(np.arctan(min(width / camera_matrix[0, 0], height / camera_matrix[1, 1]) / 2))


@register("axis_offset")
class AxisOffset(ViewTest):
    """0: aim point on the optical axis. 1: at the narrower half field of view."""

    vectorised = True

    def __init__(self, workcell):
        super().__init__(workcell)
        self.half_fov = half_field_of_view(workcell.camera_matrix, workcell.image_size)

    def measure(self, batch: CandidateBatch) -> dict[str, np.ndarray]:
        to_task = batch.to_aim_point
        distance = np.linalg.norm(to_task, axis=1)
        cosine = np.einsum("ni,ni->n", to_task, batch.optical_axis) / np.maximum(distance, 1e-12)
        angle = np.arccos(np.clip(cosine, -1.0, 1.0))
        return {"badness": (angle / self.half_fov) ** 2, "angle": angle}
