"""Visibility, occlusion and clutter against geometry worked out by hand.

Camera at the world origin looking along +z (cam2world = I), fx = fy = 500 px,
principal point (320, 240), 640 x 480 image.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import shapely

from viewplan.evaluation.base import Context
from viewplan.geometry.projection import image_polygon
from viewplan.geometry.transforms import make_transform, rpy_to_matrix
from viewplan.robots.base import LinkShape
from viewplan.scene.model import Obstacle

LOOK_UP = np.eye(4)


def test_task_fully_inside_is_visible(scene_builder, evaluator_for):
    evaluation = evaluator_for(scene_builder()).evaluate(LOOK_UP, full=True)
    assert evaluation.breakdown["visibility"] == 0.0
    assert evaluation.details["visibility"]["clipped_fraction"] == pytest.approx(0.0)


def test_task_half_outside_is_half_clipped(scene_builder, evaluator_for):
    # Principal point on the left image edge (cx = 0): the plane x = 0 images onto the
    # edge u = 0 and cuts the task box, symmetric about it, into two mirror halves.
    evaluation = evaluator_for(scene_builder(cx=0.0)).evaluate(LOOK_UP, full=True)
    assert evaluation.details["visibility"]["clipped_fraction"] == pytest.approx(0.5)
    assert evaluation.breakdown["visibility"] == pytest.approx(0.5 / 0.1)


def test_task_behind_the_camera_is_invisible_without_crash(scene_builder, evaluator_for):
    looking_down = make_transform(rpy_to_matrix((np.pi, 0.0, 0.0)))  # optical axis -z
    evaluation = evaluator_for(scene_builder()).evaluate(looking_down, full=True)
    assert evaluation.details["visibility"]["clipped_fraction"] == 1.0
    assert evaluation.breakdown["visibility"] == pytest.approx(10.0)
    assert evaluation.breakdown["occlusion"] == 0.0 and evaluation.breakdown["clutter"] == 0.0
    json.dumps(evaluation.to_dict())


def test_wall_in_front_hides_exactly_half(scene_builder, evaluator_for, obstacle):
    # The wall spans x >= 0 at z = 1; x = 0 projects to u = 320 at every depth, the
    # vertical centre line of the task's (symmetric) silhouette: half is hidden.
    wall = obstacle("wall", (0.25, 0.0, 1.0), (0.5, 1.0, 0.02))
    evaluation = evaluator_for(scene_builder(obstacles=[wall])).evaluate(LOOK_UP, full=True)
    occlusion = evaluation.details["occlusion"]
    assert occlusion["occluded_fraction"] == pytest.approx(0.5)
    assert evaluation.breakdown["occlusion"] == pytest.approx((0.5 / 0.1) ** 2)
    assert evaluation.worst_occluder == "wall"
    assert evaluation.details["clutter"]["behind_fraction"] == 0.0


def test_same_wall_behind_the_task_is_clutter(scene_builder, evaluator_for, obstacle):
    wall = obstacle("wall", (0.5, 0.0, 3.0), (1.0, 2.0, 0.02))
    evaluation = evaluator_for(scene_builder(obstacles=[wall])).evaluate(LOOK_UP, full=True)
    assert evaluation.breakdown["occlusion"] == 0.0
    assert evaluation.worst_occluder is None
    clutter = evaluation.details["clutter"]
    assert clutter["behind_fraction"] == pytest.approx(0.5)
    # Plus the right half of the margin band (it also covers the band there).
    assert clutter["clutter_fraction"] > 0.5
    assert clutter["clutter"] == ["wall"]


def test_worst_occluder_is_the_larger_cover(scene_builder, evaluator_for, obstacle):
    # Right wall covers x >= 0 (half). The left post's inner edge x = -0.05 images
    # outermost from its back face z = 1.01: u <= 320 - 25/1.01; the task's silhouette
    # (its front face, z = 1.99) spans u in 320 -+ 100/1.99.
    right = obstacle("right wall", (0.25, 0.0, 1.0), (0.5, 1.0, 0.02))
    left = obstacle("left post", (-0.15, 0.0, 1.0), (0.2, 1.0, 0.02))
    evaluation = evaluator_for(scene_builder(obstacles=[right, left])).evaluate(LOOK_UP, full=True)
    assert evaluation.worst_occluder == "right wall"
    half_width = 100.0 / 1.99
    left_fraction = (half_width - 25.0 / 1.01) / (2 * half_width)
    fraction = evaluation.details["occlusion"]["occluded_fraction"]
    assert fraction == pytest.approx(0.5 + left_fraction)


def test_object_near_but_beside_the_task_is_clutter_only(scene_builder, evaluator_for, obstacle):
    # Task silhouette spans u in [269.7, 370.3]; margin 0.1 * sqrt(area) ~ 10 px.
    # A post at z = 2 whose image starts at u = 375 lies inside the band, not on the task.
    left_edge = (375 - 320) * 2.0 / 500
    post = obstacle("post", (left_edge + 0.1, 0.0, 2.0), (0.2, 0.2, 0.2))
    evaluation = evaluator_for(scene_builder(obstacles=[post])).evaluate(LOOK_UP, full=True)
    assert evaluation.breakdown["occlusion"] == 0.0
    assert evaluation.details["clutter"]["behind_fraction"] == 0.0
    assert evaluation.breakdown["clutter"] > 0.0


def test_non_occluding_obstacle_is_ignored(scene_builder, evaluator_for, obstacle):
    wall = obstacle("glass", (0.25, 0.0, 1.0), (0.5, 1.0, 0.02), occludes=False)
    evaluation = evaluator_for(scene_builder(obstacles=[wall])).evaluate(LOOK_UP, full=True)
    assert evaluation.breakdown["occlusion"] == 0.0


def test_wall_reaching_behind_the_camera_is_clipped_and_occludes(
    scene_builder, evaluator_for, obstacle
):
    # The wall spans z in [-1, 1.5] (through the camera plane) and x in [0, 0.5]: its
    # clipped image covers u >= 320, the right half of the task.
    wall = obstacle("wall", (0.25, 0.0, 0.25), (0.5, 1.0, 2.5))
    evaluation = evaluator_for(scene_builder(obstacles=[wall])).evaluate(LOOK_UP, full=True)
    assert evaluation.details["occlusion"]["occluded_fraction"] == pytest.approx(0.5)
    assert evaluation.worst_occluder == "wall"


def test_own_link_in_front_occludes(scene_builder, evaluator_for):
    # A sphere (r = 0.025) carried 0.5 m ahead of the camera on its axis images as a
    # disc of radius 500 * 0.025 / sqrt(0.25 - 0.025^2) ~ 25 px in the middle of the
    # task's ~100 x 100 px square: it hides about pi 25^2 / 100.5^2 of it.
    ahead = LinkShape(1, "sphere", (0.025,), make_transform(None, (0.0, 0.0, 0.5)))
    evaluator = evaluator_for(scene_builder(), shapes=[ahead])
    evaluation = evaluator.evaluate(joints=np.zeros(6), full=True)
    assert evaluation.worst_occluder == "pointer.link1"
    radius = 500 * 0.025 / np.sqrt(0.25 - 0.025**2)
    expected = np.pi * radius**2 / (200 / 1.99) ** 2
    # The icosphere hull is inscribed in the sphere: slightly less, never more.
    fraction = evaluation.details["occlusion"]["occluded_fraction"]
    assert 0.95 * expected < fraction <= expected


def test_mesh_obstacle_occludes_like_the_same_box(scene_builder, evaluator_for, tmp_path):
    # The wall of test_wall_in_front_hides_exactly_half, as an STL mesh file.
    import trimesh

    path = tmp_path / "wall.stl"
    trimesh.creation.box(extents=(0.5, 1.0, 0.02)).export(path)
    wall = Obstacle(name="wall", pose={"xyz": (0.25, 0.0, 1.0)}, mesh={"file": str(path)})
    evaluation = evaluator_for(scene_builder(obstacles=[wall])).evaluate(LOOK_UP, full=True)
    assert evaluation.details["occlusion"]["occluded_fraction"] == pytest.approx(0.5)
    assert evaluation.worst_occluder == "wall"


def test_camera_robot_base_occludes_but_never_collides(scene_builder, evaluator_for):
    # The wall of test_wall_in_front_hides_exactly_half, bolted to the robot's base link.
    base_wall = LinkShape(0, "box", (0.5, 1.0, 0.02), make_transform(None, (0.25, 0.0, 1.0)))
    evaluator = evaluator_for(scene_builder(), shapes=[base_wall])
    evaluation = evaluator.evaluate(LOOK_UP, full=True)
    assert evaluation.details["occlusion"]["occluded_fraction"] == pytest.approx(0.5)
    assert evaluation.worst_occluder == "pointer.link0"
    # The camera inside its own robot's base: not a collision (link 0 is mounted).
    inside = evaluator.evaluate(joints=[0.25, 0.0, 1.0, 0.0, 0.0, 0.0], full=True)
    assert inside.breakdown["collision"] == 0.0


def test_visible_task_is_the_task_clipped_by_one_image_rectangle(scene_builder, evaluator_for):
    # Principal point at x = 0: the left half of the task's image is off the image.
    evaluator = evaluator_for(scene_builder(cx=0.0))
    context = Context(evaluator.workcell, np.eye(4))
    evaluator.tests[0](context)
    whole = context.task_polygon
    assert whole.bounds[0] < 0 < whole.bounds[2]
    by_hand = whole.intersection(shapely.box(0, 0, 640, 480))
    assert context.visible_task_polygon.area == pytest.approx(by_hand.area, rel=1e-12)
    assert context.visible_task_polygon.area == pytest.approx(whole.area / 2, rel=1e-9)
    assert image_polygon((640, 480)) is image_polygon([640.0, 480.0])  # built once
