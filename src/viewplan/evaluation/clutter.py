"""Clutter: objects behind the task in the image, or near it, busy its background.

clutter_fraction = (area of the union of behind-objects' overlaps with the task
+ area of the union of all nearby objects within the margin band around the task)
/ area(task). The band is ``settings.clutter_margin`` times the square root of the
task's visible silhouette area wide. badness = clutter_fraction.
0: clean background and surround. 1: clutter as large as the task's own image.
Support surfaces (a table under the task) are always behind it; give them
``occludes: false`` to leave them out of occlusion and clutter.
"""

from __future__ import annotations

import numpy as np
import shapely

from viewplan.evaluation.base import Context, TestResult, ViewTest
from viewplan.evaluation.overlap import image_overlap


class Clutter(ViewTest):
    """0: nothing behind or around the task. 1: clutter area equals the task's."""

    name = "clutter"
    rank = 8

    def __call__(self, context: Context) -> TestResult:
        analysis = context.shared("overlap", image_overlap)
        if not analysis.names or analysis.task_area <= 0:
            return TestResult(0.0, {"clutter_fraction": 0.0, "clutter": []})
        behind = [
            overlap
            for overlap, front in zip(analysis.overlaps, analysis.in_front, strict=True)
            if not front and overlap.area > 0
        ]
        behind_area = shapely.union_all(behind).area if behind else 0.0
        around = shapely.intersection(shapely.union_all(analysis.silhouettes), analysis.ring)
        fraction = (behind_area + around.area) / analysis.task_area
        near = [
            name
            for name, outline, front in zip(
                analysis.names, analysis.silhouettes, analysis.in_front, strict=True
            )
            if not front or outline.intersects(analysis.ring)
        ]
        detail = {"clutter_fraction": fraction, "behind_fraction": behind_area / analysis.task_area}
        detail["clutter"] = sorted(set(near))
        return TestResult(float(np.float64(fraction)), detail)
