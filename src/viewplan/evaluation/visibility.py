"""Image visibility: how much of the task's projected hull falls outside the image?

The task hull is clipped at the near plane, projected, and clipped to the image
rectangle. badness = clipped_fraction / 0.1 with clipped_fraction = 1 - area(inside) /
area(projected). 0: wholly inside the image. 1: 10 % clipped. 10: nothing visible
(also when the task is wholly behind the camera). The detail's ``task_polygon`` is the
visible silhouette (a :class:`~viewplan.geometry.polygons.PolygonUnion`: exact area, its
shapely geometry built when drawn).
"""

from __future__ import annotations

from viewplan.evaluation.base import Context, TestResult, ViewTest
from viewplan.evaluation.registry import register
from viewplan.geometry.polygons import PolygonUnion

MARGINAL_CLIPPED_FRACTION = 0.1


@register("visibility")
class Visibility(ViewTest):
    """0: task wholly in the image. 1: 10 % of its silhouette clipped. 10: invisible."""

    def __call__(self, context: Context) -> TestResult:
        full_area, inside_area = context.task_areas
        visible = context.visible_task_outline
        clipped = 1.0 - inside_area / full_area if full_area > 0 else 1.0
        task_polygon = PolygonUnion(visible, inside_area)
        detail = {"clipped_fraction": clipped, "task_polygon": task_polygon}
        return TestResult(clipped / MARGINAL_CLIPPED_FRACTION, detail)
