"""Camera-axis offset: angle between the optical axis and the line of sight to the
task origin, pulling the view toward the task.

badness = (angle / half_fov)^2, half_fov the half-angle of the largest cone about the
optical axis that fits in the image (the smallest of the four principal-point-to-edge
angles). 0: the task origin is on the axis. 1: it is at the edge of that cone.
"""

from __future__ import annotations

import numpy as np

from viewplan.evaluation.base import CandidateBatch, ViewTest


def inscribed_half_fov(camera_matrix: np.ndarray, image_size) -> float:
    """Half-angle (rad) of the largest optical-axis cone inside the image."""
    width, height = image_size
    (fx, _, cx), (_, fy, cy) = camera_matrix[0], camera_matrix[1]
    return float(np.arctan(min(cx / fx, (width - cx) / fx, cy / fy, (height - cy) / fy)))


class AxisOffset(ViewTest):
    """0: task origin on the optical axis. 1: at the inscribed half field of view."""

    name = "axis_offset"
    rank = 4
    vectorised = True

    def __init__(self, workcell):
        super().__init__(workcell)
        self.half_fov = inscribed_half_fov(workcell.camera_matrix, workcell.image_size)

    def measure(self, batch: CandidateBatch) -> dict[str, np.ndarray]:
        to_task = batch.to_task_origin
        distance = np.linalg.norm(to_task, axis=1)
        cosine = np.einsum("ni,ni->n", to_task, batch.optical_axis) / np.maximum(distance, 1e-12)
        angle = np.arccos(np.clip(cosine, -1.0, 1.0))
        return {"badness": (angle / self.half_fov) ** 2, "angle": angle}
