"""Set planning: several tasks, coverage sets, fixed cameras."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import viewplan
from viewplan.errors import SceneError, ViewplanValueError
from viewplan.evaluation.coverage import covered_fraction
from viewplan.fixed_mount import FixedMount, MountRegion
from viewplan.planner import plan
from viewplan.scene import scene_from_dict
from viewplan.view_sets import TaskSetEvaluator, plan_views

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def _load(name):
    return viewplan.load_scene(EXAMPLES / name)


def test_set_planning_beats_independent_single_view_plans_on_coverage():
    scene = _load("inspection_coverage.yaml")
    k, budget = 3, 100
    together = plan_views(scene, k, max_evals=budget, seed=0, rounds=1)
    evaluator = TaskSetEvaluator(scene)
    singles = [plan(scene, max_evals=budget, seed=seed, check=False) for seed in range(k)]
    views = [evaluator.view(p.cam2world, full=True) for p in singles]
    alone = evaluator.union_fraction(views, 0)
    total = together.coverage["channel"]["total"]
    assert total > alone
    # the reported total is the union of the views' own seen faces
    surface = evaluator.surfaces[0]
    union = np.logical_or.reduce([v.seen[0] for v in together.views])
    assert total == pytest.approx(covered_fraction(surface, union))
    unreached = together.coverage["channel"]["unreached_faces"]
    assert len(unreached) == np.count_nonzero(~union)


def test_coverage_target_adds_views_until_reached_or_capped():
    scene = _load("inspection_coverage.yaml")
    result = plan_views(scene, coverage=0.2, max_evals=40, seed=0, rounds=0, max_views=4)
    total = result.coverage["channel"]["total"]
    assert total >= 0.2 or len(result.views) == 4
    if len(result.views) > 1:  # fewest: one view less did not reach it
        assert sum(result.coverage["channel"]["added"][:-1]) < 0.2


def test_several_tasks_one_view_is_the_weighted_sum_and_two_views_serve_them():
    scene = _load("multi_task.yaml")
    one = plan_views(scene, 1, max_evals=40, seed=0, rounds=0)
    view = one.views[0]
    weights = np.array([2.0, 1.0, 1.0]) / 4.0
    assert one.badness == pytest.approx(view.binary + weights @ view.scoring)
    two = plan_views(scene, 2, max_evals=40, seed=0, rounds=1)
    assert two.feasible and len(two.views) == 2
    assert two.badness <= one.badness + two.views[1].binary + 1e-9
    data = json.loads(two.to_json())
    assert set(data["tasks"]) == {"peg", "tray_part", "fixture"}
    for name, task in data["tasks"].items():
        index = task["served_by"]
        assert index is None or data["views"][index]["tasks"][name]["serves"]
    assert all(v["joints"] is not None for v in data["views"])


def test_fixed_cameras_are_placed_on_their_mount_with_no_joints():
    scene = _load("fixed_cameras.yaml")
    result = plan_views(scene, 2, max_evals=40, seed=0, rounds=0)
    region = MountRegion(scene.camera.mount)
    for view in result.views:
        assert view.joints is None
        assert region.distance(view.cam2world[:3, 3])[0] < 1e-6
    assert json.loads(result.to_json())["views"][0]["joints"] is None


def test_mount_region_distances_by_hand():
    data = {"rectangles": [{"origin": [0, 0, 2], "u": [1, 0, 0], "v": [0, 1, 0]}]}
    scene_mount = _mount_scene(data).camera.mount
    region = MountRegion(scene_mount)
    points = [[0.5, 0.5, 2.0], [0.5, 0.5, 2.3], [2.0, 0.5, 2.0], [2.0, 2.0, 2.0]]
    assert region.distance(points) == pytest.approx([0.0, 0.3, 1.0, np.sqrt(2)])
    box = MountRegion(_mount_scene({"box": {"center": [0, 0, 1], "size": [2, 2, 2]}}).camera.mount)
    assert box.distance([[0, 0, 1], [0, 0, 3], [2, 2, 1]]) == pytest.approx([0, 1, np.sqrt(2)])
    model = FixedMount(scene_mount)
    flange2world = np.eye(4)
    flange2world[:3, 3] = [0.25, 0.75, 2.0]
    solutions, valid = model.ik_batch(flange2world[None])
    assert valid[0, 0] and np.allclose(model.flange2world(solutions[0, 0]), flange2world)


def _mount_scene(mount):
    return scene_from_dict(
        {"camera": {"horizontal_fov": 1.0, "mount": mount}, "task": {"box": [0.1, 0.1, 0.1]}}
    )


def test_scene_checks_one_camera_carrier_and_one_task_list():
    base = {
        "camera": {"horizontal_fov": 1.0, "robot": "arm"},
        "robots": [{"name": "arm", "model": "puma560"}],
    }
    box = {"box": [0.1] * 3}
    with pytest.raises(SceneError, match="exactly one of task"):
        scene_from_dict({**base, "task": box, "tasks": [box]})
    with pytest.raises(SceneError, match="tasks.1.name: duplicate"):
        scene_from_dict(
            {**base, "tasks": [{"box": [0.1] * 3, "name": "a"}, {"box": [0.1] * 3, "name": "a"}]}
        )
    camera = {**base["camera"], "mount": {"box": {"center": [0, 0, 1], "size": [1, 1, 1]}}}
    with pytest.raises(SceneError, match="camera.robot: give exactly one of robot"):
        scene_from_dict({**base, "camera": camera, "task": {"box": [0.1] * 3}})
    scene = scene_from_dict(
        {**base, "tasks": [{"box": [0.1] * 3}, {"box": [0.2] * 3, "weight": 3}]}
    )
    assert scene.task_names() == ["task1", "task2"]
    assert scene.for_task(1).task.box == (0.2, 0.2, 0.2)


def test_bad_view_counts_are_refused():
    scene = _load("multi_task.yaml")
    with pytest.raises(ViewplanValueError, match="views"):
        plan_views(scene, 0)
    with pytest.raises(ViewplanValueError, match="mesh"):
        plan_views(scene, coverage=0.9)
