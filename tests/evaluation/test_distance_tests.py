"""Kinematics, workspace, focus, resolution, axis offset and task view by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from viewplan.evaluation.focus import depth_of_field
from viewplan.geometry.transforms import look_at, make_transform
from viewplan.scene.model import Intrinsics, Lens, Task

LOOK_UP = np.eye(4)


def flat_task_at(depth, size=0.2):
    """A thin task box centred on the optical axis of LOOK_UP at ``depth`` (m)."""
    return Task(box=(size, size, 1e-6), frame={"xyz": (0.0, 0.0, depth)})


def test_depth_of_field_by_hand():
    # f = 8 mm, N = 4, c = 10 um: H = f^2 / (N c) + f = 1.6 + 0.008 = 1.608 m.
    near, far = depth_of_field(Lens(focal_length=0.008, f_number=4, focus_distance=0.8))
    assert near == pytest.approx(0.8 * 1.6 / (1.608 + 0.8 - 0.016))  # 0.53512
    assert far == pytest.approx(0.8 * 1.6 / (1.608 - 0.8))  # 1.58416
    near, far = depth_of_field(Lens(focal_length=0.008, f_number=4, focus_distance=2.0))
    assert far == math.inf  # focused beyond the hyperfocal distance
    assert near == pytest.approx(2.0 * 1.6 / (1.608 + 2.0 - 0.016))


@pytest.mark.parametrize(
    ("depth", "expected"),
    [
        (1.0, 0.0),  # inside [0.535, 1.584]
        (0.4, ((0.8 * 1.6 / 2.392 - 0.4) / (0.8 - 0.8 * 1.6 / 2.392)) ** 2),
        (2.0, ((2.0 - 1.28 / 0.808) / (1.28 / 0.808 - 0.8)) ** 2),
    ],
)
def test_focus_badness(scene_builder, evaluator_for, depth, expected):
    lens = Lens(focal_length=0.008, f_number=4, focus_distance=0.8)
    scene = scene_builder(task=flat_task_at(depth), lens=lens)
    evaluation = evaluator_for(scene).evaluate(LOOK_UP, full=True)
    assert evaluation.breakdown["focus"] == pytest.approx(expected, rel=1e-5)


@pytest.mark.parametrize(("required", "expected"), [(1.0, 0.0), (2.5, (2.5 / 1.25) ** 2 - 1)])
def test_resolution_is_fx_over_depth(scene_builder, evaluator_for, required, expected):
    # fx = 500 px at 0.4 m: 500 / 400 mm = 1.25 px/mm.
    scene = scene_builder(task=flat_task_at(0.4), min_resolution=required)
    evaluation = evaluator_for(scene).evaluate(LOOK_UP, full=True)
    assert evaluation.details["resolution"]["pixels_per_mm"] == pytest.approx(1.25, rel=1e-5)
    assert evaluation.breakdown["resolution"] == pytest.approx(expected, rel=1e-4)


@pytest.mark.parametrize(("fx", "fy", "pixels_per_mm"), [(800.0, 400.0, 1.0), (300.0, 900.0, 0.75)])
def test_resolution_uses_the_coarser_image_axis(
    scene_builder, evaluator_for, fx, fy, pixels_per_mm
):
    # At 0.4 m the coarser axis gives min(fx, fy) / 400 mm px/mm; 1.5 px/mm is required.
    scene = scene_builder(task=flat_task_at(0.4), min_resolution=1.5)
    intrinsics = Intrinsics(fx=fx, fy=fy, cx=320.0, cy=240.0)
    scene = scene.model_copy(
        update={"camera": scene.camera.model_copy(update={"intrinsics": intrinsics})}
    )
    evaluation = evaluator_for(scene).evaluate(LOOK_UP, full=True)
    assert evaluation.details["resolution"]["pixels_per_mm"] == pytest.approx(
        pixels_per_mm, rel=1e-5
    )
    assert evaluation.breakdown["resolution"] == pytest.approx(
        (1.5 / pixels_per_mm) ** 2 - 1, rel=1e-4
    )


def test_axis_offset_quadratic_in_angle(scene_builder, evaluator_for):
    # Half of the narrower (vertical) half-FOV atan(480 / 1000): badness 1/4.
    angle = 0.5 * math.atan(0.48)
    task = Task(box=(0.1, 0.1, 0.1), frame={"xyz": (0.0, 2.0 * math.tan(angle), 2.0)})
    evaluation = evaluator_for(scene_builder(task=task)).evaluate(LOOK_UP, full=True)
    assert evaluation.details["axis_offset"]["angle"] == pytest.approx(angle)
    assert evaluation.breakdown["axis_offset"] == pytest.approx(0.25)


def test_task_view_angle_and_distance_terms(scene_builder, evaluator_for):
    # Inspection task facing +z with view overrides: cone 0.5 rad, distance 0.4..0.8 m.
    view = {"cone": 0.5, "distance": (0.4, 0.8), "fill": (0.0, 1.0)}
    task = Task(box=(0.1, 0.1, 0.1), view=view)
    evaluator = evaluator_for(scene_builder(task=task))
    # Camera 1.2 m away at 0.25 rad from the task's +z, looking at it.
    eye = 1.2 * np.array([math.sin(0.25), 0.0, math.cos(0.25)])
    evaluation = evaluator.evaluate(look_at(eye, (0.0, 0.0, 0.0)), full=True)
    detail = evaluation.details["task_view"]
    assert detail["angle_term"] == pytest.approx((0.25 / 0.5) ** 2)
    assert detail["distance_term"] == pytest.approx(((1.2 - 0.8) / 0.4) ** 2)
    assert detail["fill_term"] == 0.0


def test_task_view_fill_is_the_silhouette_area(scene_builder, evaluator_for):
    # A 0.2 m square face-on at 1 m images as 100 x 100 px: fill = 1e4 / (640 * 480).
    view = {"fill": (0.1, 0.5)}
    task = Task(box=(0.2, 0.2, 1e-6), frame={"xyz": (0.0, 0.0, 1.0)}, view=view)
    evaluation = evaluator_for(scene_builder(task=task)).evaluate(LOOK_UP, full=True)
    fill = 1e4 / (640 * 480)
    assert evaluation.details["task_view"]["fill"] == pytest.approx(fill, rel=1e-4)
    assert evaluation.details["task_view"]["fill_term"] == pytest.approx(
        ((0.1 - fill) / 0.1) ** 2, rel=1e-4
    )


def test_workspace_plane_violation(scene_builder, evaluator_for):
    scene = scene_builder(workspace=[{"normal": (0.0, 0.0, 2.0), "offset": 0.2}])  # z >= 0.1
    evaluator = evaluator_for(scene)
    assert (
        evaluator.evaluate(make_transform(None, (0, 0, 0.5)), full=True).breakdown["workspace"]
        == 0.0
    )
    below = evaluator.evaluate(make_transform(None, (0, 0, -0.2)), full=True)
    assert below.details["workspace"]["violation"] == pytest.approx(0.3)
    assert below.breakdown["workspace"] == pytest.approx(1e4 + 1e4 * 0.3)
    assert not below.feasible


def test_unreachable_is_infeasible_with_soft_term_growing(scene_builder, evaluator_for):
    evaluator = evaluator_for(scene_builder(), reach=3.0)
    four, five = (evaluator.evaluate(make_transform(None, (x, 0, 0))) for x in (4.0, 5.0))
    assert four.breakdown["kinematics"] == pytest.approx(1e4 + 1e4 * 1.0)
    assert five.breakdown["kinematics"] == pytest.approx(1e4 + 1e4 * 2.0)
    assert four.discarded_at == "kinematics" and not four.feasible and four.joints is None
    hard = evaluator_for(scene_builder(soft_kinematics=False), reach=3.0)
    assert hard.evaluate(make_transform(None, (5.0, 0, 0))).breakdown["kinematics"] == 1e4


def test_joint_space_candidate_outside_limits(scene_builder, evaluator_for):
    evaluator = evaluator_for(scene_builder())
    evaluation = evaluator.evaluate(joints=[0, 0, 0, 0, 2.0, 0])  # pitch limit pi/2
    assert evaluation.breakdown["kinematics"] == pytest.approx(1e4 + 1e4 * (2.0 - math.pi / 2))


def test_three_input_spaces_agree(scene_builder, evaluator_for):
    evaluator = evaluator_for(scene_builder())
    joints = np.array([0.1, -0.2, 0.3, 0.2, -0.1, 0.4])
    by_joints = evaluator.evaluate(joints=joints, full=True)
    by_flange = evaluator.evaluate(flange2world=by_joints.flange2world, full=True)
    by_camera = evaluator.evaluate(by_joints.cam2world, full=True)
    for other in (by_flange, by_camera):
        np.testing.assert_allclose(other.joints, joints, atol=1e-9)
        assert other.badness == pytest.approx(by_joints.badness)


def test_camera_to_flange_is_cam2flange(scene_builder, evaluator_for):
    # Camera 0.1 m along the flange z axis, turned 90 deg about it.
    offset = {"xyz": (0.0, 0.0, 0.1), "rpy": (0.0, 0.0, math.pi / 2)}
    evaluator = evaluator_for(scene_builder(camera_to_flange=offset))
    at_zero = evaluator.evaluate(joints=np.zeros(6), full=True)
    np.testing.assert_allclose(at_zero.cam2world[:3, 3], [0.0, 0.0, 0.1], atol=1e-12)
    np.testing.assert_allclose(at_zero.cam2world[:3, 0], [0.0, 1.0, 0.0], atol=1e-12)
    back = evaluator.evaluate(at_zero.cam2world, full=True)
    np.testing.assert_allclose(back.flange2world, np.eye(4), atol=1e-12)
