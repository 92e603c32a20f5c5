"""plan(): the result contract, reproducibility, Ctrl-C, sanity errors, the demo's
difficulty (local drivers get stuck where the global search does not)."""

from __future__ import annotations

import json

import numpy as np
import pytest

import viewplan
from contract import RESULT_KEYS
from viewplan.errors import SceneError, ViewplanValueError
from viewplan.evaluation.evaluator import Evaluator
from viewplan.evaluation.registry import CASCADE
from viewplan.objective import BatchObjective
from viewplan.planner import plan
from viewplan.scene.io import scene_from_dict
from viewplan.settings import DEFAULT_MAX_EVALS, resolve_search
from viewplan.spaces import make_space


@pytest.fixture(scope="module")
def demo():
    return viewplan.demo_scene()


@pytest.fixture(scope="module")
def sobol_plan(demo):
    return plan(demo, method="sobol", max_evals=60, seed=0)


def demo_dict(demo) -> dict:
    return demo.model_dump(mode="json", by_alias=True, exclude_defaults=True)


def test_result_json_has_exactly_the_contract_keys_and_plain_types(sobol_plan):
    data = json.loads(sobol_plan.to_json())
    assert tuple(data) == RESULT_KEYS
    assert np.asarray(data["camera_to_world"]).shape == (4, 4)
    assert len(data["joints"]) == 6
    assert data["evaluations"] == 60 and data["method"] == "sobol" and data["seed"] == 0
    assert data["space"] == "upright" and data["scene"]["name"] == "demo"
    assert data["scene"]["file"].endswith("demo.yaml")
    assert data["feasible"] is True


def test_reported_pose_is_the_best_evaluated_point_re_evaluated_in_full(demo, sobol_plan):
    best = int(np.argmin(sobol_plan.history_f))
    assert sobol_plan.badness <= sobol_plan.history_f.min() + 1e-9  # full run can only add
    space = make_space("upright", demo, Evaluator(demo).workcell.camera_robot)
    expected = space.to_candidate(sobol_plan.history_params[best])["cam2world"]
    np.testing.assert_allclose(sobol_plan.cam2world, expected)
    assert set(sobol_plan.breakdown) == set(CASCADE)
    assert sum(sobol_plan.breakdown.values()) == pytest.approx(sobol_plan.badness)
    # The joints really put the camera there.
    evaluator = Evaluator(demo)
    flange2world = evaluator.workcell.camera_robot.flange2world(sobol_plan.joints)
    np.testing.assert_allclose(
        flange2world @ evaluator.workcell.cam2flange, sobol_plan.cam2world, atol=1e-8
    )


def test_same_seed_same_plan_and_another_seed_another_search(demo):
    first = plan(demo, method="random", max_evals=25, seed=7)
    again = plan(demo, method="random", max_evals=25, seed=7)
    other = plan(demo, method="random", max_evals=25, seed=8)
    np.testing.assert_array_equal(first.history_params, again.history_params)
    np.testing.assert_array_equal(first.history_f, again.history_f)
    np.testing.assert_array_equal(first.cam2world, again.cam2world)
    assert not np.array_equal(first.history_params, other.history_params)


def test_ctrl_c_during_the_search_returns_the_best_so_far(demo):
    def interrupt_after_ten(result):
        if result.nfev >= 10:
            raise KeyboardInterrupt

    result = plan(demo, method="sobol", max_evals=100, callback=interrupt_after_ten)
    assert result.interrupted and result.message.startswith("interrupted")
    assert result.evaluations == 10
    assert result.badness <= result.history_f.min() + 1e-9


def test_ctrl_c_mid_batch_keeps_only_what_the_driver_was_told(demo, monkeypatch):
    # batch 4: the first batch is told, the second is interrupted before its values
    # reach the driver, so the plan has exactly 4 evaluations.
    evaluate = BatchObjective.__call__

    def interrupt_the_second_batch(self, params):
        if len(self.seconds) == 4:
            raise KeyboardInterrupt
        return evaluate(self, params)

    monkeypatch.setattr(BatchObjective, "__call__", interrupt_the_second_batch)
    result = plan(demo, method="random", max_evals=40, batch=4, check=False)
    assert result.interrupted
    assert result.evaluations == result.result.nfev == 4
    assert result.history_params.shape == (4, 3)
    assert len(result.history_f) == len(result.history_seconds) == 4
    told = np.array([x for x, _ in result.result.history])
    np.testing.assert_array_equal(result.history_params, told)
    assert np.all(np.diff(result.history_seconds) >= 0)
    assert result.badness <= result.history_f.min() + 1e-9


def test_ctrl_c_before_any_evaluation_propagates(demo, monkeypatch):
    def interrupted(self, params):
        raise KeyboardInterrupt

    monkeypatch.setattr(BatchObjective, "__call__", interrupted)
    with pytest.raises(KeyboardInterrupt):
        plan(demo, method="sobol", max_evals=10, check=False)


def test_a_time_limit_too_short_for_one_evaluation_is_an_error(demo):
    with pytest.raises(ViewplanValueError, match="stopped before any evaluation"):
        plan(demo, method="sobol", time_limit=1e-12, check=False)


def test_a_time_limit_stops_the_search_early(demo):
    result = plan(demo, method="sobol", max_evals=100_000, time_limit=0.3, check=False)
    assert result.message.startswith("reached time_limit") and result.evaluations < 100_000


def test_a_target_stops_at_the_first_view_at_or_below_it(demo):
    # Sobol's points do not depend on the values: the unstopped run says where the
    # first value <= target is.
    full = plan(demo, method="sobol", max_evals=40, check=False)
    target = float(np.median(full.history_f))
    first = int(np.flatnonzero(full.history_f <= target)[0])
    stopped = plan(demo, method="sobol", max_evals=40, target=target, check=False)
    assert full.stop == "max_evals" and stopped.stop == "target"
    assert stopped.evaluations == first + 1
    np.testing.assert_array_equal(stopped.history_f, full.history_f[: first + 1])
    assert json.loads(stopped.to_json())["stop"] == "target"


def test_a_gain_tolerance_stops_on_diminishing_expected_gain(demo):
    result = plan(demo, max_evals=250, gain_tol=0.5, check=False)
    assert result.stop == "converged" and result.evaluations < 250
    assert result.result.info["max_gain"] <= 0.5 * result.result.info["F"]


def test_a_time_limit_and_ctrl_c_name_their_stop(demo):
    timed = plan(demo, method="sobol", max_evals=100_000, time_limit=0.2, check=False)
    assert timed.stop == "time_limit"

    def interrupt(result):
        raise KeyboardInterrupt

    assert plan(demo, method="sobol", max_evals=9, callback=interrupt).stop == "interrupted"


@pytest.mark.parametrize(
    ("options", "message"),
    [
        ({"target": float("nan")}, "target must be a finite number"),
        ({"gain_tol": -0.1}, "gain_tol must be a number >= 0"),
        ({"method": "sobol", "gain_tol": 0.1}, "gain_tol needs a driver with an expected"),
        ({"method": "hillclimb"}, "unknown method 'hillclimb'"),
        ({"space": "sphere"}, "unknown search space 'sphere'"),
        ({"max_evals": 0}, "max_evals must be a positive integer"),
        ({"max_evals": -5}, "max_evals must be a positive integer"),
        ({"time_limit": -1.0}, "time_limit must be positive"),
        ({"seed": -1}, "seed must be a non-negative integer"),
        ({"seed": 1.5}, "seed must be a non-negative integer"),
        ({"space_options": {"distance_margin": 0.0}}, "distance_margin must be a positive"),
    ],
)
def test_bad_options_raise_one_clear_error(demo, options, message):
    with pytest.raises(ViewplanValueError, match=message):
        plan(demo, **options)


def test_a_box_the_camera_robot_cannot_reach_is_refused_naming_the_field(demo):
    far_away = [[3.0, 3.5], [3.0, 3.5], [0.5, 1.0]]
    with pytest.raises(SceneError, match="can reach none of 2048 probe poses") as error:
        plan(demo, bounds=far_away)
    assert error.value.field == "camera.robot" and error.value.file.endswith("demo.yaml")


def test_a_task_sealed_in_a_closed_box_is_refused_as_visible_nowhere(demo):
    data = demo_dict(demo)
    data["obstacles"].append(
        {"name": "lid", "pose": {"xyz": [0.3, -0.2, 0.175]}, "box": {"size": [0.32, 0.32, 0.01]}}
    )
    sealed = scene_from_dict(data, source="sealed.yaml")
    with pytest.raises(SceneError, match="task is visible from none") as error:
        plan(sealed, max_evals=10)
    assert error.value.field == "task" and error.value.file.endswith("sealed.yaml")


def test_joint_space_plans_return_the_searched_joints(demo):
    result = plan(demo, space="joints", method="sobol", max_evals=30, staged=False)
    best = result.history_params[int(np.argmin(result.history_f))]
    np.testing.assert_allclose(result.joints, best)
    assert result.space == "joints"


# The demo is hard in the paper's way: from these start points (unit-cube coordinates of
# the upright box) local drivers slide into the basin behind the other arm's forearm
# (badness ~3.3) or onto an occluded plateau (~20-100), while the best views (~1.8) lie
# on the far side of that ridge, at the edge of the camera arm's reach.
LOCAL_STARTS = [(0.1, 0.5, 0.5), (0.5, 0.5, 0.5), (0.2, 0.8, 0.3)]
GOOD_ENOUGH = 3.0
BUDGET = 150


@pytest.fixture(scope="module")
def local_runs(demo):
    box = make_space("upright", demo, Evaluator(demo).workcell.camera_robot).bounds
    runs = {}
    for method in ("gradient", "neldermead"):
        for start in LOCAL_STARTS:
            x0 = box[:, 0] + np.asarray(start) * (box[:, 1] - box[:, 0])
            options = {"x0": x0}
            runs[method, start] = plan(
                demo, method=method, max_evals=BUDGET, method_options=options, check=False
            ).badness
    return runs


def test_local_drivers_get_stuck_on_the_demo(local_runs):
    stuck = [key for key, badness in local_runs.items() if badness > GOOD_ENOUGH]
    assert len(stuck) >= len(local_runs) // 2, local_runs
    assert {method for method, _ in stuck} == {"gradient", "neldermead"}, local_runs


@pytest.mark.parametrize("seed", [0, 1])
def test_the_probabilistic_search_does_not(demo, seed):
    result = plan(demo, method="probabilistic", max_evals=BUDGET, seed=seed)
    assert result.feasible
    assert result.badness < GOOD_ENOUGH


def test_demo_best_view_is_at_the_edge_of_the_camera_arm_reach(demo):
    result = plan(demo, method="probabilistic", max_evals=BUDGET, seed=0)
    evaluator = Evaluator(demo)
    robot = evaluator.workcell.camera_robot
    shoulder = robot.link_frames(robot.home)[0][1][:3, 3]
    farthest = robot.flange2world(result.joints)[:3, 3]
    # Puma-560 wrist centre reaches at most sqrt((a2 + d4)^2 + d3^2) = 0.877 m from the
    # shoulder; the plan uses over 90 % of it.
    wrist = farthest - robot.flange2world(result.joints)[:3, 2] * 0.0762
    reach = np.hypot(0.4318 + 0.4318, 0.15005)
    assert np.linalg.norm(wrist - shoulder) > 0.9 * reach


def test_demo_views_from_behind_the_other_arm_form_a_worse_separate_basin(demo):
    box = make_space("upright", demo, Evaluator(demo).workcell.camera_robot).bounds
    peg_y = -0.2
    behind = box.copy()
    behind[1, 0] = peg_y  # camera on the +y side of the peg
    front = box.copy()
    front[1, 1] = peg_y
    best_behind = plan(demo, method="sobol", max_evals=120, bounds=behind).badness
    best_front = plan(demo, method="sobol", max_evals=120, bounds=front).badness
    assert best_front < 2.5 < 3.0 < best_behind


# --- the scene's search section: argument > scene > default ----------------------------


def with_search(demo, **search):
    data = demo_dict(demo)
    data["search"] = search
    return scene_from_dict(data, source="cell.yaml")


def test_without_arguments_or_section_the_built_in_defaults_apply(demo):
    choice = resolve_search(demo)
    assert (choice.method, choice.space, choice.max_evals, choice.seed) == (
        "probabilistic",
        "upright",
        DEFAULT_MAX_EVALS,
        0,
    )
    assert choice.bounds is None and choice.space_options == {} and not choice.from_scene


def test_the_scene_search_section_is_used_when_the_caller_gives_nothing(demo):
    scene = with_search(demo, space="pose", method="random", max_evals=7, seed=5, max_rotation=0.1)
    result = plan(scene, check=False)
    assert (result.method, result.space, result.evaluations, result.seed) == (
        "random",
        "pose",
        7,
        5,
    )
    assert np.all(np.abs(result.history_params[:, 3:]) <= 0.1)
    # The very search the same settings give as arguments.
    explicit = plan(
        demo,
        method="random",
        space="pose",
        max_evals=7,
        seed=5,
        space_options={"max_rotation": 0.1},
        check=False,
    )
    np.testing.assert_array_equal(result.history_params, explicit.history_params)


def test_arguments_win_over_the_scene_search_section(demo):
    scene = with_search(demo, space="pose", method="random", max_evals=7, seed=5, max_rotation=0.1)
    result = plan(scene, method="sobol", space="upright", max_evals=4, seed=2, check=False)
    assert (result.method, result.space, result.evaluations, result.seed) == (
        "sobol",
        "upright",
        4,
        2,
    )
    choice = resolve_search(scene, max_evals=3, space_options={"max_rotation": 0.3})
    assert (choice.method, choice.space, choice.max_evals, choice.seed) == ("random", "pose", 3, 5)
    assert choice.space_options == {"max_rotation": 0.3}
    assert choice.from_scene == {"method", "space", "seed"}


def test_the_scene_distance_margin_sizes_the_position_box(demo):
    robot = Evaluator(demo).workcell.camera_robot
    scene = with_search(demo, distance_margin=0.5)
    result = plan(scene, method="sobol", max_evals=16, check=False)
    box = make_space("upright", demo, robot, distance_margin=0.5).bounds
    assert np.all(result.history_params >= box[:, 0]) and np.all(result.history_params <= box[:, 1])
    # 0.5 x the far viewing distance (0.8 m) around the task origin (0.3, -0.2, 0.08), cut
    # by the floor plane z >= 0.05 and, at +x, by the arm's reach.
    assert box[0, 0] == pytest.approx(0.3 - 0.4) and box[0, 1] <= 0.3 + 0.4
    assert box[1].tolist() == pytest.approx([-0.2 - 0.4, -0.2 + 0.4])
    assert box[2].tolist() == pytest.approx([0.05, 0.08 + 0.4])


def test_scene_bounds_are_searched_and_belong_to_the_section_space(demo):
    box = [[0.0, 0.2], [-0.7, -0.5], [0.3, 0.5]]
    scene = with_search(demo, bounds=box)
    result = plan(scene, method="random", max_evals=12, check=False)
    low, high = np.array(box).T
    assert np.all(result.history_params >= low) and np.all(result.history_params <= high)
    assert resolve_search(scene, space="joints").bounds is None  # another space: not used
    other = [[0.1, 0.2], [-0.6, -0.5], [0.3, 0.4]]
    np.testing.assert_array_equal(resolve_search(scene, bounds=other).bounds, other)


@pytest.mark.parametrize(
    ("search", "message"),
    [
        ({"bounds": [[0, 1], [0, 1]]}, "has 2 [low, high] pair(s) but the upright space has 3"),
        (
            {"space": "joints", "bounds": [[0, 1]] * 3},
            "the joints space has 6 parameters (q1, q2, q3, q4, q5, q6)",
        ),
    ],
)
def test_scene_bounds_of_the_wrong_length_name_search_bounds(demo, search, message):
    with pytest.raises(SceneError) as error:
        plan(with_search(demo, **search), check=False)
    assert error.value.file.endswith("cell.yaml") and error.value.field == "search.bounds"
    assert message in error.value.message


@pytest.mark.parametrize(
    ("search", "field", "message"),
    [
        ({"method": "hillclimb"}, "search.method", "unknown method 'hillclimb'; known: "),
        ({"space": "sphere"}, "search.space", "unknown search space 'sphere'; known: "),
        (
            {"max_rotation": 0.2},
            "search.max_rotation",
            "the upright space takes no max_rotation (it applies to the pose space",
        ),
        (
            {"space": "joints", "distance_margin": 1.5},
            "search.distance_margin",
            "the joints space takes no distance_margin (it applies to the pose and upright",
        ),
    ],
)
def test_bad_names_and_options_in_the_section_name_the_field(demo, search, field, message):
    with pytest.raises(SceneError) as error:
        plan(with_search(demo, **search), max_evals=5, check=False)
    assert error.value.file.endswith("cell.yaml") and error.value.field == field
    assert message in error.value.message


def test_a_caller_choice_overrides_a_bad_or_inapplicable_section_value(demo):
    assert resolve_search(with_search(demo, method="hillclimb"), method="sobol").method == "sobol"
    scene = with_search(demo, max_rotation=0.2)
    assert resolve_search(scene, space="pose").space_options == {"max_rotation": 0.2}
    assert resolve_search(scene, space="upright").space_options == {}  # caller's space


def test_the_plan_for_a_seed_is_the_same_for_every_number_of_workers(demo):
    # batch 10: chunks of 4 + 4 + 2 points, in this process or shared by 2 workers.
    runs = [plan(demo, max_evals=20, batch=10, workers=n, check=False) for n in (1, 2)]
    for other in runs[1:]:
        np.testing.assert_array_equal(other.history_params, runs[0].history_params)
        np.testing.assert_array_equal(other.history_f, runs[0].history_f)
        np.testing.assert_array_equal(other.cam2world, runs[0].cam2world)


def test_batched_values_equal_one_at_a_time_evaluation(demo, sobol_plan):
    evaluator = Evaluator(demo)
    space = make_space("upright", demo, evaluator.workcell.camera_robot)
    alone = [evaluator.evaluate(**space.to_candidate(x)).badness for x in sobol_plan.history_params]
    np.testing.assert_allclose(sobol_plan.history_f, alone, rtol=1e-12)


def test_bad_worker_counts_are_one_clear_error(demo):
    with pytest.raises(ViewplanValueError, match="workers must be a positive integer"):
        plan(demo, max_evals=5, workers=0, check=False)


def test_written_plans_draw_the_robots_the_evaluator_built(demo, sobol_plan, tmp_path, monkeypatch):
    from viewplan.render.outputs import write_plan

    assert set(sobol_plan.robots) == {robot.name for robot in demo.robots}

    def rebuilt(*args, **kwargs):
        raise AssertionError("write_plan rebuilt a robot the evaluator had built")

    monkeypatch.setattr("viewplan.robots.build_robot", rebuilt)
    written = write_plan(sobol_plan, demo, tmp_path / "out")
    assert {path.name for path in written} == {
        "result.json", "predicted.png", "scene.png", "convergence.png"
    }  # fmt: skip
