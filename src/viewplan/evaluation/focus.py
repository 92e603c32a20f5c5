"""Focus: does the task's depth range lie inside the lens's depth of field?

Thin lens with focal length f, f-number N, focus distance s and circle of confusion c:
hyperfocal distance H = f^2 / (N c) + f, near limit s (H - f) / (H + s - 2 f), far limit
s (H - f) / (H - s) (infinite when s >= H).

badness = (e_near / (s - near))^2 + (e_far / (far - s))^2 where e_near, e_far >= 0 are
how far (m, along the optical axis) the task reaches in front of the near limit or
beyond the far limit. 0: the whole task is acceptably sharp. 1: the task pokes out of
the depth of field by as much as that limit lies from the focus plane.
"""

from __future__ import annotations

import math

import numpy as np

from viewplan.evaluation.base import CandidateBatch, ViewTest
from viewplan.evaluation.registry import register


def depth_of_field(lens) -> tuple[float, float]:
    """(near, far) limits of acceptable sharpness (m) of a thin ``Lens``; far may be inf."""
    f, s = lens.focal_length, lens.focus_distance
    hyperfocal = f * f / (lens.f_number * lens.circle_of_confusion) + f
    near = s * (hyperfocal - f) / (hyperfocal + s - 2.0 * f)
    far = s * (hyperfocal - f) / (hyperfocal - s) if s < hyperfocal else math.inf
    return near, far


@register("focus")
class Focus(ViewTest):
    """0: task inside the depth of field. 1: out by the limit's distance from focus."""

    vectorised = True

    def __init__(self, workcell):
        super().__init__(workcell)
        self.near, self.far = depth_of_field(workcell.lens)

    def measure(self, batch: CandidateBatch) -> dict[str, np.ndarray]:
        focus_distance = self.workcell.lens.focus_distance
        nearest, farthest = batch.task_depth_range
        near_excess = np.maximum(self.near - nearest, 0.0)
        badness = (near_excess / (focus_distance - self.near)) ** 2
        if math.isfinite(self.far):
            far_excess = np.maximum(farthest - self.far, 0.0)
            badness = badness + (far_excess / (self.far - focus_distance)) ** 2
        return {"badness": badness, "task_near": nearest, "task_far": farthest}
