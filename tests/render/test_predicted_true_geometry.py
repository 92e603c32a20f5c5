"""The predicted image draws what the occlusion test judged, with true mesh outlines."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from tests.evaluation.conftest import PointerRobot, make_scene
from tests.evaluation.test_true_geometry import TASK_CENTRE, cell_mesh, mesh_obstacle, task

from viewplan.evaluation.evaluator import Evaluator
from viewplan.geometry.transforms import look_at
from viewplan.render.colours import COLOURS
from viewplan.render.predicted import render_predicted
from viewplan.render.solids import scene_solids
from viewplan.scene.presets import task_vertices

pytest.importorskip("manifold3d")


def patches(ax, edge):
    target = np.array([int(edge[i : i + 2], 16) for i in (1, 3, 5)]) / 255.0
    return [p for p in ax.patches if np.allclose(p.get_edgecolor()[:3], target)]


def test_the_task_under_an_arch_is_drawn_as_judged(tmp_path):
    scene = make_scene(task=task(), obstacles=[mesh_obstacle(tmp_path, "arch", cell_mesh("arch"))])
    robots = {"pointer": PointerRobot()}
    evaluation = Evaluator(scene, robots=robots).evaluate(
        look_at(TASK_CENTRE + [0.0, 0.2, 0.45], TASK_CENTRE), full=True
    )
    occluded = evaluation.details["occlusion"]["occluded_fraction"]
    assert 0.2 < occluded < 0.9 and evaluation.worst_occluder == "arch"
    figure = render_predicted(
        scene, evaluation, scene_solids(scene, robots, evaluation.joints), task_vertices(scene.task)
    )
    ax = figure.axes[0]
    (visible,) = [p for p in patches(ax, COLOURS["task"]) if p.get_linewidth() > 2]
    drawn_visible = shapely.union_all(
        [shapely.Polygon(ring) for ring in visible.get_path().to_polygons() if len(ring) > 2]
    )
    task_area = evaluation.details["visibility"]["task_polygon"].area
    assert drawn_visible.area == pytest.approx((1 - occluded) * task_area, rel=0.02)
    # the arch is drawn by its front faces: the opening under the beam stays open
    arch_patch = next(p for p in ax.patches if p.get_linewidth() == 0.5)
    drawn_arch = shapely.union_all(
        [shapely.Polygon(ring) for ring in arch_patch.get_path().to_polygons() if len(ring) > 2]
    )
    hull = shapely.MultiPoint(arch_patch.get_path().vertices).convex_hull
    assert drawn_arch.area < 0.9 * hull.area
