"""Clutter: objects behind the task in the image, or near it, busy its background.

clutter_fraction = (area of the union of behind-objects' overlaps with the task
+ area of the union of all nearby objects within the margin band around the task)
/ area(task). The band is ``settings.clutter_margin`` times the square root of the
task's visible silhouette area wide (a mitred outward offset of the convex silhouette).
badness = clutter_fraction. 0: clean background and surround. 1: clutter as large as
the task's own image. Supports, fixtures and bins (always behind or around the task)
given ``clutter: false`` are no clutter but still occlude; ``occludes: false`` leaves an
object out of both. The ``clutter`` names are the clutter objects whose silhouette
covers some (nonzero) area of the surround (task and band).
"""

from __future__ import annotations

from viewplan.evaluation.base import Context, TestResult, ViewTest
from viewplan.evaluation.overlap import image_overlap
from viewplan.evaluation.registry import register


@register("clutter")
class Clutter(ViewTest):
    """0: nothing behind or around the task. 1: clutter area equals the task's."""

    uses_joints = True

    def __call__(self, context: Context) -> TestResult:
        analysis = context.shared("overlap", image_overlap)
        if not analysis.names:
            return TestResult(0.0, {"clutter_fraction": 0.0, "clutter": []})
        behind_area, around_area, near = analysis.clutter
        fraction = (behind_area + around_area) / analysis.task_area
        names = [name for name, hit in zip(analysis.names, near, strict=True) if hit]
        detail = {
            "clutter_fraction": fraction,
            "behind_fraction": behind_area / analysis.task_area,
            "clutter": list(dict.fromkeys(names)),
        }
        return TestResult(fraction, detail)
