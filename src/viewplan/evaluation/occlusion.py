"""Occlusion: how much of the visible task silhouette do objects in front of it cover?

occluded_fraction = area(union of front objects' overlaps with the task) / area(task),
see :mod:`viewplan.evaluation.overlap` for the depth rule. badness =
(occluded_fraction / 0.1)^2. 0: unoccluded. 1: 10 % hidden. 100: wholly hidden.
The object with the largest overlap in front is the ``worst_occluder``.
"""

from __future__ import annotations

import numpy as np
import shapely

from viewplan.evaluation.base import Context, TestResult, ViewTest
from viewplan.evaluation.overlap import image_overlap
from viewplan.evaluation.registry import register

MARGINAL_OCCLUDED_FRACTION = 0.1


@register("occlusion")
class Occlusion(ViewTest):
    """0: nothing in front of the task. 1: 10 % of it hidden. 100: all hidden."""

    uses_joints = True

    def __call__(self, context: Context) -> TestResult:
        analysis = context.shared("overlap", image_overlap)
        front = np.flatnonzero(analysis.in_front)
        if len(front) == 0:
            return TestResult(0.0, {"occluded_fraction": 0.0, "worst_occluder": None})
        covered = shapely.union_all(analysis.overlaps[front])
        fraction = min(covered.area / analysis.task_area, 1.0)
        worst = analysis.names[front[np.argmax(analysis.overlap_areas[front])]]
        detail = {
            "occluded_fraction": fraction,
            "worst_occluder": worst,
            "occluders": [analysis.names[i] for i in front],
            "occluded_polygon": covered,
        }
        return TestResult((fraction / MARGINAL_OCCLUDED_FRACTION) ** 2, detail)
