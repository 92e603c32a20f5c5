"""Cascade behaviour: early discard, batch path, registry contract, output."""

from __future__ import annotations

import json

import numpy as np
import pytest

from viewplan.errors import ViewplanValueError
from viewplan.evaluation.base import TestResult
from viewplan.evaluation.evaluator import Evaluator
from viewplan.evaluation.occlusion import Occlusion
from viewplan.evaluation.registry import CASCADE, view_test, view_tests
from viewplan.geometry.transforms import look_at, make_transform
from viewplan.robots import puma560
from viewplan.scene.model import Robot, Task

CHEAP = ("kinematics", "workspace", "focus", "resolution", "axis_offset", "task_view")


def test_the_evaluator_asks_every_registered_test_in_cascade_order(scene_builder, evaluator_for):
    demo_evaluator = evaluator_for(scene_builder())
    assert [test.name for test in demo_evaluator.tests] == list(CASCADE)
    assert [type(test) for test in demo_evaluator.tests] == view_tests()
    # the vectorised (batch) tests come first: evaluate_many runs them up front
    assert tuple(test.name for test in view_tests() if test.vectorised) == CHEAP


@pytest.mark.parametrize("name", CASCADE)
def test_every_view_test_says_what_0_and_1_mean(name):
    test = view_test(name)
    assert test.name == name
    assert "0:" in test.__doc__ and ("1:" in test.__doc__ or "infeasible" in test.__doc__)


def test_an_unknown_test_name_is_one_message_listing_the_tests_in_order():
    with pytest.raises(ViewplanValueError, match="unknown view test 'speed'; known: kinematics, "):
        view_test("speed")


def test_pose_under_the_table_stops_at_workspace(scene_builder, evaluator_for, monkeypatch):
    scene = scene_builder(workspace=[{"normal": (0, 0, 1), "offset": 0.0}])
    evaluator = evaluator_for(scene)
    collision = next(t for t in evaluator.tests if t.name == "collision")
    calls = []
    monkeypatch.setattr(type(collision), "__call__", lambda self, ctx: calls.append(ctx))
    evaluation = evaluator.evaluate(make_transform(None, (0.0, 0.0, -0.5)))
    assert evaluation.discarded_at == "workspace"
    assert list(evaluation.breakdown) == ["kinematics", "workspace"]
    assert calls == []
    assert evaluation.badness > scene.evaluator.cutoff and not evaluation.feasible


def test_batch_equals_single_on_the_cheap_stages(scene_builder):
    # The puma (closed-form IK, several branches, some poses out of reach) in a scene
    # with a clipping plane; candidates look at the task from random places.
    task = Task(box=(0.1, 0.1, 0.1), frame={"xyz": (0.5, 0.2, 0.3)})
    scene = scene_builder(
        task=task,
        robots=(Robot(name="pointer", model="puma560"),),
        workspace=[{"normal": (0, 0, 1), "offset": 0.05}],
        weights={"axis_offset": 2.0, "focus": 0.5},
    )
    evaluator = Evaluator(scene)
    rng = np.random.default_rng(7)
    eyes = rng.uniform([-1.0, -1.0, -0.2], [1.5, 1.5, 1.5], (60, 3))
    targets = np.array([0.5, 0.2, 0.3]) + rng.normal(0.0, 0.1, (60, 3))
    cam2world = look_at(eyes, targets)
    batch = evaluator.evaluate_batch(cam2world)
    single = [evaluator.evaluate(c, full=True).breakdown for c in cam2world]
    expected = np.array([sum(b[name] for name in CHEAP) for b in single])
    np.testing.assert_allclose(batch, expected, rtol=1e-9, atol=1e-9)
    reachable = np.array([b["kinematics"] == 0 for b in single])
    assert 0 < reachable.sum() < len(reachable)  # both kinds present


def test_weights_scale_the_breakdown(scene_builder, evaluator_for):
    task = Task(box=(0.1, 0.1, 0.1), frame={"xyz": (0.0, 0.5, 2.0)})
    plain = evaluator_for(scene_builder(task=task)).evaluate(np.eye(4), full=True)
    weighted = evaluator_for(scene_builder(task=task, weights={"axis_offset": 3.0}))
    evaluation = weighted.evaluate(np.eye(4), full=True)
    assert evaluation.breakdown["axis_offset"] == pytest.approx(3 * plain.breakdown["axis_offset"])
    assert evaluation.badness == pytest.approx(sum(evaluation.breakdown.values()))


def test_to_dict_is_json_and_inputs_are_checked(scene_builder, evaluator_for, obstacle):
    wall = obstacle("wall", (0.25, 0.0, 1.0), (0.5, 1.0, 0.02))
    evaluator = evaluator_for(scene_builder(obstacles=[wall]))
    evaluation = evaluator.evaluate(np.eye(4), full=True)
    data = json.loads(json.dumps(evaluation.to_dict()))
    assert data["worst_occluder"] == "wall"
    assert data["breakdown"].keys() == set(CASCADE)
    assert data["details"]["occlusion"]["occluded_polygon"]["type"] == "Polygon"
    with pytest.raises(ViewplanValueError):
        evaluator.evaluate()
    with pytest.raises(ViewplanValueError):
        evaluator.evaluate(np.eye(4), joints=np.zeros(6))
    with pytest.raises(ViewplanValueError, match="joints"):
        evaluator.evaluate(joints=np.zeros(5))
    with pytest.raises(ViewplanValueError, match="cam2world"):
        evaluator.evaluate(np.full((4, 4), np.nan))
    many = evaluator.evaluate_many([np.eye(4), np.eye(4)], full=True)
    assert [e.badness for e in many] == [evaluation.badness] * 2


def test_fill_area_matches_the_task_polygon(scene_builder, evaluator_for):
    # Two independent silhouette areas: task_view's (half the projected triangle areas
    # of the closed hull) and visibility's (shapely convex hull of the projected points).
    task = Task(box=(0.3, 0.2, 0.1), frame={"xyz": (0.0, 0.0, 2.0), "rpy": (0.3, -0.2, 0.5)})
    evaluator = evaluator_for(scene_builder(task=task))
    rng = np.random.default_rng(3)
    eyes = np.array([0.0, 0.0, 2.0]) + rng.normal(0.0, 1.0, (40, 3))
    checked = 0
    for cam2world in look_at(eyes, rng.normal([0.0, 0.0, 2.0], 0.05, (40, 3))):
        evaluation = evaluator.evaluate(cam2world, full=True)
        visibility = evaluation.details["visibility"]
        if visibility["clipped_fraction"] > 0 or evaluation.details["task_view"]["fill"] >= 1:
            continue
        area = evaluation.details["task_view"]["fill"] * 640 * 480
        assert area == pytest.approx(visibility["task_polygon"].area, rel=1e-9)
        checked += 1
    assert checked > 10


@pytest.mark.parametrize("full", [False, True])
def test_evaluate_many_equals_evaluate(scene_builder, obstacle, full):
    # Vectorised kinematics and cheap stages first, then each cascade: same results,
    # including unreachable, discarded and occluded candidates.
    wall = obstacle("wall", (0.45, 0.25, 0.6), (0.3, 0.02, 0.3))
    scene = scene_builder(
        task=Task(box=(0.1, 0.1, 0.1), frame={"xyz": (0.5, 0.2, 0.3)}),
        robots=(Robot(name="pointer", model="puma560"),),
        workspace=[{"normal": (0, 0, 1), "offset": 0.05}],
        obstacles=[wall],
    )
    evaluator = Evaluator(scene)
    rng = np.random.default_rng(11)
    eyes = rng.uniform([-1.0, -1.0, -0.2], [1.5, 1.5, 1.5], (40, 3))
    cam2world = look_at(eyes, np.broadcast_to([0.5, 0.2, 0.3], eyes.shape))
    many = evaluator.evaluate_many(cam2world, full=full)
    for pose, batched in zip(cam2world, many, strict=True):
        single = evaluator.evaluate(pose, full=full)
        assert batched.breakdown == pytest.approx(single.breakdown, rel=1e-9, abs=1e-9)
        assert batched.discarded_at == single.discarded_at
        assert batched.feasible == single.feasible
        assert (batched.joints is None) == (single.joints is None)
        if single.joints is not None:
            np.testing.assert_allclose(batched.joints, single.joints)
    assert {e.discarded_at for e in many} >= ({None, "kinematics"} if not full else {None})
    with pytest.raises(ViewplanValueError):
        evaluator.evaluate_many([np.eye(3)])
    with pytest.raises(ViewplanValueError):
        evaluator.evaluate_batch(np.zeros((2, 3, 4)))
    assert evaluator.evaluate_many([]) == []
    assert evaluator.evaluate_batch(np.empty((0, 4, 4))).shape == (0,)


def test_only_binary_tests_decide_feasibility(scene_builder, evaluator_for, obstacle):
    # A wall hides the whole task: occlusion and task_view score far above
    # ``infeasible`` = 20, but the pose is reachable, inside the workspace and
    # collision-free, so it is feasible.
    wall = obstacle("wall", (0.0, 0.0, 1.0), (1.0, 1.0, 0.02))
    scene = scene_builder(obstacles=[wall], infeasible=20.0, cutoff=1e6)
    evaluation = evaluator_for(scene).evaluate(np.eye(4))
    assert evaluation.breakdown["occlusion"] > 20 and evaluation.breakdown["task_view"] > 20
    assert evaluation.discarded_at is None and evaluation.feasible
    assert {name for name, test in ((t.name, t) for t in view_tests()) if test.binary} == {
        "kinematics",
        "workspace",
        "collision",
    }
    # A binary test at ``infeasible`` still makes it infeasible.
    unreachable = evaluator_for(scene, reach=0.5).evaluate(make_transform(None, (0, 0, 1.0)))
    assert unreachable.breakdown["kinematics"] >= 20 and not unreachable.feasible


def test_branch_change_rejudges_the_cutoff(scene_builder, obstacle, monkeypatch):
    # A crate at the home branch's elbow makes the collision stage take another branch.
    # Occlusion is replaced by a stub scoring 0 on the home branch and 50 on any other:
    # the first pass stays under the cut-off of 20 (through collision), the re-run for
    # the chosen branch puts the running sum past it at occlusion.
    wide = puma560(joint_limits=np.tile([-np.pi, np.pi], (6, 1)), home=np.zeros(6))
    arm = Robot(name="pointer", model="puma560", joint_limits=wide.joint_limits, home=wide.home)
    task = Task(box=(0.1, 0.1, 0.1), frame={"xyz": (0.35, 0.0, 0.1)})
    cam2world = look_at([-0.19287024, -0.17337449, 0.92845748], [0.35, 0.0, 0.1])
    home_branch = wide.ik(cam2world)[0]
    crate = obstacle("crate", wide.link_frames(home_branch)[0, 3, :3, 3], (0.1, 0.1, 0.1), False)
    scene = scene_builder(robots=(arm,), task=task, obstacles=[crate], cutoff=20.0)
    evaluator = Evaluator(scene)

    def stub(self, context):
        return TestResult(0.0 if np.array_equal(context.joints, home_branch) else 50.0)

    monkeypatch.setattr(Occlusion, "__call__", stub)
    evaluation = evaluator.evaluate(cam2world)
    assert evaluation.details["collision"]["branch"] > 0
    assert evaluation.breakdown["occlusion"] == 50.0
    before_occlusion = sum(list(evaluation.breakdown.values())[:7])
    assert before_occlusion < 20 < before_occlusion + 50
    assert evaluation.discarded_at == "occlusion"
    assert evaluation.badness == pytest.approx(sum(evaluation.breakdown.values()))
    # Every binary test ran and none fired: feasible, though scored past the cut-off.
    assert evaluation.feasible


def test_binary_failures_share_one_penalty(scene_builder, evaluator_for):
    # Workspace and kinematics price a failure alike: ``infeasible``, plus ``infeasible``
    # per metre short with soft_kinematics, nothing more without it.
    plane = [{"normal": (0.0, 0.0, 1.0), "offset": 0.0}]  # z >= 0
    below = make_transform(None, (0.0, 0.0, -0.25))  # 0.25 m under the plane, in reach
    for soft, expected in ((True, 1e4 * 1.25), (False, 1e4)):
        evaluator = evaluator_for(scene_builder(workspace=plane, soft_kinematics=soft))
        assert evaluator.evaluate(below).breakdown["workspace"] == pytest.approx(expected)
        short = evaluator_for(scene_builder(soft_kinematics=soft), reach=1.0)
        far = short.evaluate(make_transform(None, (0.0, 0.0, 1.25)))  # 0.25 m past reach
        assert far.breakdown["kinematics"] == pytest.approx(expected)
