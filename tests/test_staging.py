"""Staged search (viewplan.staging): the upright space first, then local descents in the
pose or joints space, within one budget; the MultiStart local stage."""

from __future__ import annotations

import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import viewplan
from viewplan.errors import ViewplanValueError
from viewplan.evaluation.evaluator import Evaluator
from viewplan.optimize.api import Status, get_method
from viewplan.optimize.sequential import MultiStart
from viewplan.planner import plan
from viewplan.spaces import make_space
from viewplan.staging import StagedRun, distinct_best

BOX6 = np.array([[-1.0, 1.0]] * 3 + [[-0.5, 0.5]] * 3)


class Slice3:
    """The 3-D slice r = 0 of :class:`Box6` (the part a staged search starts in)."""

    name = "slice"
    bounds = BOX6[:3]
    dim = 3


class Box6:
    """A 6-D box whose points (p, r) with r = 0 are the slice's points p."""

    name = "box6"
    bounds = BOX6
    dim = 6

    def embed(self, source, params):
        params = np.atleast_2d(params)
        return np.hstack([params, np.zeros((len(params), 3))])

    def lift(self, source, params):
        return [row[None] for row in self.embed(source, params)]


class Counted:
    """A vectorised objective of 6-D points (k, 6) counting its evaluations; slice points
    (k, 3) are evaluated as (p, 0)."""

    def __init__(self, fun, log: list):
        self.fun, self.log = fun, log
        self.start, self.seconds = time.perf_counter(), []

    def __call__(self, params):
        params = np.atleast_2d(params)
        if params.shape[1] == 3:
            params = np.hstack([params, np.zeros((len(params), 3))])
        self.log.extend(params.tolist())
        self.seconds.extend([0.0] * len(params))
        return np.array([self.fun(x) for x in params])

    def close(self):
        pass


def staged(fun, *, max_evals, seed=0, batch=1, method="probabilistic"):
    """A staged search of ``fun`` over BOX6 from its slice; (result, run, points evaluated)."""
    log: list = []
    rng = np.random.default_rng(seed)
    driver = get_method(method)(Slice3.bounds, rng=rng)
    run = StagedRun(Box6(), Slice3(), driver, method, rng, lambda space: Counted(fun, log))
    result = run.run(max_evals=max_evals, target=None, time_limit=None, callback=None, batch=batch)
    return result, run, np.array(log)


def bowl(centre):
    """6-D function with its minimum 0 at (centre, 0, 0, 0), in the slice, by construction
    (a sum of squares, the rotation part weighted by 2 (1 + |p - centre|^2))."""

    def fun(x):
        miss = float(np.sum((x[:3] - centre) ** 2))
        return miss + 2.0 * (1.0 + miss) * float(np.sum(x[3:] ** 2))

    return fun


@settings(max_examples=8, deadline=None)
@given(st.lists(st.floats(-0.8, 0.8), min_size=3, max_size=3), st.integers(0, 2**16))
def test_a_staged_search_reaches_an_optimum_its_slice_holds(centre, seed):
    result, run, _ = staged(bowl(np.array(centre)), max_evals=300, seed=seed)
    assert result.fun <= 1e-4  # the minimum is 0
    assert [stage.space for stage in run.stages] == ["slice", "box6"]
    assert [stage.method for stage in run.stages] == ["probabilistic", "multistart"]


@settings(max_examples=20, deadline=None)
@given(st.integers(1, 80), st.integers(1, 7), st.integers(0, 100))
def test_the_evaluation_count_never_exceeds_max_evals(max_evals, batch, seed):
    result, run, log = staged(bowl(np.zeros(3)), max_evals=max_evals, seed=seed, batch=batch)
    assert len(log) == result.nfev == len(result.history) <= max_evals
    assert sum(stage.evaluations for stage in run.stages) == result.nfev
    if max_evals >= 2:  # both stages ran and the budget was spent
        assert result.nfev == max_evals and result.status is Status.MAX_EVALS
    # The history is every evaluation in order, the slice stage's embedded at r = 0.
    np.testing.assert_allclose(np.array([x for x, _ in result.history]), log)


def test_the_history_holds_the_global_stage_first_then_the_local_one():
    result, run, _ = staged(bowl(np.array([0.3, -0.2, 0.1])), max_evals=100)
    first = run.stages[0].evaluations
    assert first == 60  # GLOBAL_SHARE of the budget
    points = np.array([x for x, _ in result.history])
    assert np.all(points[:first, 3:] == 0.0)
    assert np.any(points[first:, 3:] != 0.0)  # the local stage turns the rotation
    assert "slice (probabilistic, 60 evaluations)" in result.message
    assert "box6 (multistart, 40 evaluations)" in result.message


def test_distinct_best_skips_near_duplicates_and_infinite_values():
    bounds = np.array([[0.0, 10.0], [0.0, 10.0]])
    history = [
        (np.array([1.0, 1.0]), 0.5),
        (np.array([1.1, 1.0]), 0.4),  # 0.01 unit from the best: a duplicate
        (np.array([5.0, 5.0]), 0.9),
        (np.array([9.0, 9.0]), np.inf),
    ]
    np.testing.assert_array_equal(distinct_best(history, bounds, 4), [[1.1, 1.0], [5.0, 5.0]])
    np.testing.assert_array_equal(distinct_best(history, bounds, 1), [[1.1, 1.0]])


def test_multistart_evaluates_unknown_starts_once_and_descends_from_the_best():
    calls: list = []

    def fun(x):
        calls.append(x.copy())
        return float(np.sum((x - 0.7) ** 2))

    starts = np.array([[0.0, 0.0], [0.6, 0.6], [0.9, 0.1]])
    driver = MultiStart([[0.0, 1.0]] * 2, rng=0, starts=starts, start_values=[np.nan, 0.02, np.nan])
    result = driver.run(fun, max_evals=120)
    # First batch: the two starts whose values are unknown (the known one is not re-run).
    np.testing.assert_allclose(calls[:2], starts[[0, 2]])
    assert not any(np.array_equal(x, starts[1]) for x in calls[2:3])
    assert result.nfev == 120 and result.fun < 1e-6
    assert driver.descents >= 2  # the starts' descents, then restarts from the record


def test_multistart_refuses_bad_starts():
    with pytest.raises(ViewplanValueError, match="starts is required"):
        MultiStart([[0.0, 1.0]], rng=0)
    with pytest.raises(ViewplanValueError, match="x0 must lie inside"):
        MultiStart([[0.0, 1.0]], rng=0, starts=[[2.0]])
    with pytest.raises(ViewplanValueError, match="one value per start"):
        MultiStart([[0.0, 1.0]], rng=0, starts=[[0.5]], start_values=[1.0, 2.0])


# -- the planner's staged pose and joints searches on the demo --------------------------
@pytest.fixture(scope="module")
def demo():
    return viewplan.demo_scene()


@pytest.fixture(scope="module")
def joints_plan(demo):
    return plan(demo, space="joints", max_evals=80, seed=3)


def test_a_staged_joints_plan_reports_both_stages_within_the_budget(joints_plan):
    stages = joints_plan.stages
    assert [(s.space, s.method) for s in stages] == [
        ("upright", "probabilistic"),
        ("joints", "multistart"),
    ]
    assert [s.evaluations for s in stages] == [48, 32]
    assert joints_plan.evaluations == 80 == len(joints_plan.history_f)
    assert joints_plan.stop == "max_evals"
    # Upright views are no joint vectors: NaN rows; the joints stage's rows are joints.
    assert np.isnan(joints_plan.history_params[:48]).all()
    assert np.isfinite(joints_plan.history_params[48:]).all()


def test_a_joints_plan_s_joints_reproduce_its_pose_by_forward_kinematics(demo, joints_plan):
    workcell = Evaluator(demo).workcell
    flange2world = workcell.camera_robot.flange2world(joints_plan.joints)
    np.testing.assert_allclose(flange2world @ workcell.cam2flange, joints_plan.cam2world, atol=1e-9)
    # ... and they are the best joint vector the search evaluated.
    rows = np.isfinite(joints_plan.history_params).all(axis=1)
    best = np.flatnonzero(rows)[np.argmin(joints_plan.history_f[rows])]
    np.testing.assert_allclose(joints_plan.joints, joints_plan.history_params[best])


def test_the_lifted_ik_branches_give_the_upright_view_s_pose(demo):
    robot = Evaluator(demo).workcell.camera_robot
    upright = make_space("upright", demo, robot)
    joints = make_space("joints", demo, robot)
    views = upright.bounds.mean(axis=1)[None] + [[0.0, 0.0, 0.0], [0.1, -0.1, 0.05]]
    cam2flange = demo.camera.camera_to_flange.matrix()
    for view, branches in zip(views, joints.lift(upright, views), strict=True):
        assert len(branches) >= 1
        cam2world = robot.flange2world(branches) @ cam2flange
        np.testing.assert_allclose(
            cam2world, np.broadcast_to(upright.to_cam2world(view), cam2world.shape), atol=1e-8
        )


def test_the_same_seed_gives_the_same_staged_plan(demo, joints_plan):
    again = plan(demo, space="joints", max_evals=80, seed=3)
    np.testing.assert_array_equal(again.history_f, joints_plan.history_f)
    np.testing.assert_array_equal(again.joints, joints_plan.joints)
    pose = [plan(demo, space="pose", max_evals=50, seed=1) for _ in range(2)]
    np.testing.assert_array_equal(pose[0].history_params, pose[1].history_params)


def test_a_staged_pose_plan_starts_on_the_upright_slice(demo):
    result = plan(demo, space="pose", max_evals=50, seed=1)
    assert [s.evaluations for s in result.stages] == [30, 20]
    assert np.all(result.history_params[:30, 3:] == 0.0)
    flat = plan(demo, space="pose", max_evals=50, seed=1, staged=False)
    assert [(s.space, s.method) for s in flat.stages] == [("pose", "probabilistic")]
    assert not np.all(flat.history_params[:30, 3:] == 0.0)


def test_staged_must_be_a_bool(demo):
    with pytest.raises(ViewplanValueError, match="staged must be True or False"):
        plan(demo, space="pose", staged="yes")
