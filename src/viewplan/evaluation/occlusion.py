"""Occlusion: how much of the visible task silhouette do objects in front of it cover?

occluded_fraction = area(union of front objects' overlaps with the task) / area(task),
see :mod:`viewplan.evaluation.overlap` for the depth rule. badness =
(occluded_fraction / 0.1)^2. 0: unoccluded. 1: 10 % hidden. 100: wholly hidden.
The object whose parts in front overlap the task most (summed) is the
``worst_occluder``. The detail's ``occluded_polygon`` is that union (a
:class:`~viewplan.geometry.polygons.PolygonUnion`: exact area, its shapely geometry built
when drawn or written).
"""

from __future__ import annotations

from viewplan.evaluation.base import Context, TestResult, ViewTest
from viewplan.evaluation.overlap import image_overlap
from viewplan.evaluation.registry import register
from viewplan.geometry.polygons import PolygonUnion

MARGINAL_OCCLUDED_FRACTION = 0.1


@register("occlusion")
class Occlusion(ViewTest):
    """0: nothing in front of the task. 1: 10 % of it hidden. 100: all hidden."""

    uses_joints = True

    def __call__(self, context: Context) -> TestResult:
        analysis = context.shared("overlap", image_overlap)
        (front,) = analysis.in_front.nonzero()
        if len(front) == 0:
            return TestResult(0.0, {"occluded_fraction": 0.0, "worst_occluder": None})
        covered = analysis.occluded_area
        fraction = min(covered / analysis.task_area, 1.0)
        areas = analysis.area_by_name(front)
        detail = {
            "occluded_fraction": fraction,
            "worst_occluder": max(areas, key=areas.__getitem__),
            "occluders": list(areas),
            "occluded_polygon": PolygonUnion(analysis.overlaps, covered, analysis.in_front),
        }
        return TestResult((fraction / MARGINAL_OCCLUDED_FRACTION) ** 2, detail)
