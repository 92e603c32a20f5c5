"""The collision stage: infeasible through a box, clearance term when close, IK branch
choice. Uses the built-in puma560 and the pointer double."""

from __future__ import annotations

import numpy as np
import pytest

from viewplan.evaluation.evaluator import Evaluator
from viewplan.geometry.collision import separating_plane
from viewplan.geometry.transforms import look_at
from viewplan.robots import puma560
from viewplan.scene.model import Robot, Task

WIDE = np.tile([-np.pi, np.pi], (6, 1))
POSE = np.radians([20.0, 60.0, -150.0, 10.0, 40.0, 0.0])


def puma_scene(scene_builder, obstacles=()):
    """A puma with every joint limited to (-pi, pi), home zero: all 8 branches usable."""
    arm = Robot(name="pointer", model="puma560", joint_limits=WIDE, home=np.zeros(6))
    return scene_builder(robots=(arm,), obstacles=obstacles)


def test_arm_through_a_box_is_infeasible(scene_builder, obstacle):
    wide = puma560(joint_limits=WIDE, home=np.zeros(6))
    elbow = wide.link_frames(POSE)[0, 3, :3, 3]
    jammed = Evaluator(puma_scene(scene_builder, [obstacle("crate", elbow, (0.1, 0.1, 0.1))]))
    evaluation = jammed.evaluate(joints=POSE, full=True)
    assert evaluation.breakdown["collision"] == pytest.approx(1e4)
    assert not evaluation.feasible
    moving, other = evaluation.details["collision"]["colliding_pair"]
    assert other == "crate" and moving.startswith("pointer.link")
    clear = Evaluator(puma_scene(scene_builder)).evaluate(joints=POSE, full=True)
    assert clear.breakdown["collision"] == 0.0 and clear.feasible


def test_collision_stage_picks_a_free_branch(scene_builder, obstacle):
    wide = puma560(joint_limits=WIDE, home=np.zeros(6))
    cam2world = wide.flange2world(POSE)  # camera frame = flange frame in these scenes
    branches = wide.ik(cam2world)
    home_elbow = wide.link_frames(branches[0])[0, 3, :3, 3]
    crate = obstacle("crate", home_elbow, (0.1, 0.1, 0.1))
    chosen = Evaluator(puma_scene(scene_builder, [crate])).evaluate(cam2world, full=True)
    assert chosen.feasible
    assert chosen.details["collision"]["branch"] > 0
    chosen_elbow = wide.link_frames(chosen.joints)[0, 3, :3, 3]
    assert np.linalg.norm(chosen_elbow - home_elbow) > 0.1
    np.testing.assert_allclose(wide.flange2world(chosen.joints), cam2world, atol=1e-9)
    # The image tests describe the chosen branch, as if it had been given directly.
    direct = Evaluator(puma_scene(scene_builder, [crate])).evaluate(joints=chosen.joints, full=True)
    assert chosen.breakdown == pytest.approx(direct.breakdown)


def test_clearance_term_when_close(scene_builder, evaluator_for, obstacle, flange_sphere):
    # Flange sphere (r = 0.05) at x = 1; the crate's face at x = 1.06: 1 cm gap.
    crate = obstacle("crate", (1.16, 0.0, 0.0), (0.2, 0.2, 0.2), occludes=False)
    evaluator = evaluator_for(scene_builder(obstacles=[crate]), shapes=[flange_sphere(0.05)])
    near = evaluator.evaluate(joints=[1.0, 0, 0, 0, 0, 0], full=True)
    assert near.details["collision"]["clearance"] == pytest.approx(0.01, abs=1e-6)
    assert near.breakdown["collision"] == pytest.approx(((0.03 - 0.01) / 0.03) ** 2, rel=1e-4)
    assert near.feasible
    far = evaluator.evaluate(joints=[0.5, 0, 0, 0, 0, 0], full=True)
    assert far.breakdown["collision"] == 0.0
    inside = evaluator.evaluate(joints=[1.1, 0, 0, 0, 0, 0], full=True)
    assert inside.details["collision"]["colliding_pair"] == ("pointer.link1", "crate")


def test_image_tests_follow_the_branch_collision_chose(scene_builder, obstacle):
    # Looking down past the arm at a task near its base: the home branch's links hide
    # the task. A crate at that branch's elbow makes the collision stage take another
    # branch, whose links hide less of it; occlusion must describe that branch.
    wide = puma560(joint_limits=WIDE, home=np.zeros(6))
    arm = Robot(name="pointer", model="puma560", joint_limits=WIDE, home=np.zeros(6))
    task = Task(box=(0.1, 0.1, 0.1), frame={"xyz": (0.35, 0.0, 0.1)})
    cam2world = look_at([-0.19287024, -0.17337449, 0.92845748], [0.35, 0.0, 0.1])
    home_branch = wide.ik(cam2world)[0]
    elbow = wide.link_frames(home_branch)[0, 3, :3, 3]
    crate = obstacle("crate", elbow, (0.1, 0.1, 0.1), occludes=False)
    evaluator = Evaluator(scene_builder(robots=(arm,), task=task, obstacles=[crate]))
    chosen = evaluator.evaluate(cam2world, full=True)
    assert chosen.feasible and chosen.details["collision"]["branch"] > 0
    seen_from_home = evaluator.evaluate(joints=home_branch, full=True).breakdown["occlusion"]
    direct = evaluator.evaluate(joints=chosen.joints, full=True)
    assert chosen.breakdown["occlusion"] == pytest.approx(direct.breakdown["occlusion"])
    assert abs(chosen.breakdown["occlusion"] - seen_from_home) > 1.0
    assert chosen.badness == pytest.approx(sum(chosen.breakdown.values()))


def test_own_task_planes_follow_the_links(scene_builder):
    # The workcell reuses one fcl object per moving shape for the task planes; moved
    # through several poses, every plane equals one built from fresh objects.
    evaluator = Evaluator(puma_scene(scene_builder))
    workcell, robot = evaluator.workcell, evaluator.workcell.camera_robot
    rng = np.random.default_rng(5)
    for joints in rng.uniform(-1.0, 1.0, (4, 6)):
        link2world = robot.link_frames(joints)[0]
        for index, geometry in enumerate(workcell.moving_geometries):
            normal, offset = workcell.own_task_plane(index, link2world)
            shape2world = (
                link2world[workcell.moving_links[index]] @ workcell.moving_shape2link[index]
            )
            fresh = separating_plane(
                workcell.task_geometry,
                workcell.task2world,
                geometry,
                shape2world,
                workcell.task_centre,
            )
            np.testing.assert_allclose(normal, fresh[0], atol=1e-12)
            assert offset == pytest.approx(fresh[1], abs=1e-12)
