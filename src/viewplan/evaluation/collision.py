"""Robot-environment collision, last because it is the most expensive test.

IK branches are tried nearest-home first; the first collision-free one becomes the
candidate's joints. Binary: ``settings.infeasible`` when every branch collides
(the nearest-home branch's colliding pair is reported), else a clearance term
((clearance - d) / clearance)^2 when the smallest moving-to-environment distance d
(m) is below ``settings.clearance``. 0: clear by at least ``clearance``. 1: touching.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, cast

from viewplan.evaluation.base import Context, TestResult, ViewTest
from viewplan.evaluation.registry import register

if TYPE_CHECKING:
    from viewplan.geometry.collision import CollisionReport


@register("collision")
class Collision(ViewTest):
    """0: clear by ``clearance``. 1: just touching. ``infeasible``: colliding."""

    binary = True

    def __call__(self, context: Context) -> TestResult:
        workcell, settings = self.workcell, self.workcell.settings
        if len(context.branches) == 0:
            return TestResult(0.0, {"skipped": "no joints (unreachable)"})
        world, link2world = workcell.collision_world, context.branch_link2world
        first_report = None
        for index, frames in enumerate(link2world):
            moving2world = workcell.moving2world(frames)
            report = world.check(moving2world, with_clearance=settings.clearance > 0)
            first_report = first_report or report
            if not report.colliding:
                context.joints = context.branches[index]
                detail = {"clearance": report.clearance, "nearest": report.nearest, "branch": index}
                gap = max(settings.clearance - report.clearance, 0.0)
                badness = (gap / settings.clearance) ** 2 if settings.clearance > 0 else 0.0
                return TestResult(badness, detail)
        context.joints = context.branches[0]
        # Every branch was checked (there is at least one), so a report exists.
        pair = cast("CollisionReport", first_report).pair
        detail = {"colliding_pair": pair, "branches_tried": len(link2world)}
        return TestResult(settings.infeasible, detail)
