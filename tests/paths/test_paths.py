"""OMPL joint paths of the camera robot: collision free all along (checked with the
evaluator's fcl world directly, far finer than the planner checks), round a wall the
straight joint line crosses, deterministic per seed, and falling back to another view
when a tall wall cuts the goal off."""

from __future__ import annotations

import numpy as np
import pytest

from viewplan.errors import SceneError, ViewplanValueError
from viewplan.evaluation.evaluator import Evaluator
from viewplan.paths.checker import PathChecker
from viewplan.paths.planning import plan_path
from viewplan.paths.reach import reachable_view
from viewplan.scene.model import Camera, Obstacle, Robot, Scene, Task
from viewplan.spaces import make_space

#: Sampling step (rad) of the independent check: a quarter of the planner's own.
FINE = 0.005
HOME = np.array([0.0, np.pi / 4, -np.pi, 0.0, np.pi / 4, 0.0])  # the puma560's home
TURNED = HOME + np.array([1.5, 0, 0, 0, 0, 0])  # the whole arm swung 86 degrees


def arm_scene(*obstacles, joints=None) -> Scene:
    """A puma560 at the origin carrying the camera; a small task 0.8 m along +y."""
    return Scene(
        name="wall",
        camera=Camera(robot="arm", horizontal_fov=0.8),
        robots=(Robot(name="arm", model="puma560", joints=joints),),
        obstacles=obstacles,
        task=Task(box=(0.1, 0.1, 0.1), frame={"xyz": (0.0, 0.8, 0.0)}),
    )


def radial_wall(angle: float, inner: float, outer: float, low: float, high: float) -> Obstacle:
    """A 2 cm thick vertical wall on the ray at ``angle`` (rad) from the arm's axis,
    from radius ``inner`` to ``outer`` and height ``low`` to ``high`` (m)."""
    radius, size = 0.5 * (inner + outer), (outer - inner, 0.02, high - low)
    centre = (radius * np.cos(angle), radius * np.sin(angle), 0.5 * (low + high))
    return Obstacle(name="wall", pose={"xyz": centre, "rpy": (0, 0, angle)}, box={"size": size})


def clearances(workcell, states) -> np.ndarray:
    """(n,) distance (m) of each joint state to the environment, 0 where colliding,
    straight from the workcell's fcl collision world."""
    robot, world = workcell.camera_robot, workcell.collision_world
    out = []
    for joints in states:
        report = world.check(workcell.moving2world(robot.link_frames(joints)[0]))
        out.append(0.0 if report.colliding else report.clearance)
    return np.array(out)


def densely(waypoints) -> np.ndarray:
    """Every waypoint and states at most :data:`FINE` apart between them."""
    pieces = [waypoints[:1]]
    for a, b in zip(waypoints[:-1], waypoints[1:], strict=True):
        count = int(np.ceil(np.linalg.norm(b - a) / FINE)) + 1
        pieces.append(np.linspace(a, b, count + 1)[1:])
    return np.concatenate(pieces)


@pytest.fixture(scope="module")
def wall_workcell():
    """A 0.5 m x 0.6 m wall at 45 degrees, between the arm at home and swung round."""
    return Evaluator(arm_scene(radial_wall(np.pi / 4, 0.6, 1.1, 0.4, 1.0))).workcell


def test_path_goes_round_the_wall_and_is_clear_all_along(wall_workcell):
    straight = clearances(wall_workcell, densely(np.array([HOME, TURNED])))
    assert straight.min() == 0.0, "the straight joint line must cross the wall"
    path = plan_path(PathChecker(wall_workcell), HOME, TURNED, seed=0)
    assert path is not None
    np.testing.assert_array_equal(path.waypoints[0], HOME)
    np.testing.assert_array_equal(path.waypoints[-1], TURNED)
    assert len(path.waypoints) > 2  # not the straight line
    along = clearances(wall_workcell, densely(path.waypoints))
    assert along.min() > 0.0
    # The margin kept: the evaluator's 3 cm clearance (both ends are clearer than that),
    # up to what the planner's coarser 0.02 rad check can miss between its samples.
    assert path.clearance == pytest.approx(0.03)
    assert along.min() > 0.02
    steps = np.linalg.norm(np.diff(path.waypoints, axis=0), axis=1)
    assert path.length == pytest.approx(steps.sum())
    assert path.length >= np.linalg.norm(TURNED - HOME)
    assert path.planner == "RRTConnect" and path.seconds > 0
    assert np.all(wall_workcell.camera_robot.within_limits(path.waypoints))


def test_same_seed_same_path(wall_workcell):
    checker = PathChecker(wall_workcell)
    first = plan_path(checker, HOME, TURNED, seed=2)
    plan_path(checker, HOME, TURNED, seed=0)  # a query in between changes nothing
    again = plan_path(checker, HOME, TURNED, seed=2)
    np.testing.assert_array_equal(first.waypoints, again.waypoints)
    assert first.checks == again.checks


def test_invalid_ends_give_no_path(wall_workcell):
    inside = HOME + np.array([np.pi / 4 + 0.2, 0, 0, 0, 0, 0])  # forearm in the wall
    assert clearances(wall_workcell, [inside])[0] == 0.0
    assert plan_path(PathChecker(wall_workcell), HOME, inside, seed=0) is None


def test_unknown_planner_is_refused(wall_workcell):
    with pytest.raises(ViewplanValueError, match="unknown path planner 'nope'"):
        plan_path(PathChecker(wall_workcell), HOME, TURNED, planner="nope")


def test_view_cut_off_by_a_tall_wall_falls_back_to_a_reachable_one():
    # A wall on the +x ray from 0.25 m out, floor to ceiling: joint 1 (limits +-160
    # degrees) cannot swing the arm round behind, so poses on the far side of the wall
    # (joint 1 > 0) are cut off from the start (joint 1 = -0.8).
    start = HOME + np.array([-0.8, 0, 0, 0, 0, 0])
    scene = arm_scene(radial_wall(0.0, 0.25, 2.0, -1.5, 2.5), joints=start)
    evaluator = Evaluator(scene)
    workcell = evaluator.workcell
    cut_off = HOME + np.array([1.5, 0, 0, 0, 0, 0])
    same_side = HOME + np.array([-1.6, 0.1, 0, 0, 0, 0])
    assert clearances(workcell, [start, cut_off, same_side]).min() > 0.0
    space = make_space("joints", scene, workcell.camera_robot)
    winner = evaluator.evaluate(joints=cut_off, full=True)
    assert winner.feasible
    history = [(cut_off, winner.badness), (same_side, winner.badness + 1.0)]
    found = reachable_view(scene, evaluator, space, winner, history, seed=0, max_checks=3000)
    assert found is not None
    assert found.tried[0][:2] == (0, 0) and found.tried[0][2] == "no path"
    goal = found.path.waypoints[-1]
    np.testing.assert_array_equal(goal, found.evaluation.joints)
    assert goal[0] < 0.0, "the path must end on the start's side of the wall"
    np.testing.assert_allclose(
        found.evaluation.cam2world,
        workcell.camera_robot.flange2world(goal) @ workcell.cam2flange,
        atol=1e-9,
    )
    assert clearances(workcell, densely(found.path.waypoints)).min() > 0.0


def test_colliding_start_is_a_scene_error():
    inside = HOME + np.array([np.pi / 4 + 0.2, 0, 0, 0, 0, 0])
    scene = arm_scene(radial_wall(np.pi / 4, 0.6, 1.1, 0.4, 1.0), joints=inside)
    evaluator = Evaluator(scene)
    space = make_space("joints", scene, evaluator.workcell.camera_robot)
    winner = evaluator.evaluate(joints=TURNED, full=True)
    with pytest.raises(SceneError, match="robots.0.joints: the camera robot 'arm' collides"):
        reachable_view(scene, evaluator, space, winner, [(TURNED, 0.0)])


def test_no_reachable_candidate_is_a_one_line_error():
    from dataclasses import dataclass

    from viewplan.paths.reach import NoPathError, with_path

    scene = arm_scene(radial_wall(np.pi / 4, 0.6, 1.1, 0.4, 1.0))
    evaluator = Evaluator(scene)
    space = make_space("joints", scene, evaluator.workcell.camera_robot)
    winner = evaluator.evaluate(joints=TURNED, full=True)

    @dataclass
    class Found:  # the fields of a Plan that with_path reads and replaces
        evaluation: object

    # A budget of one collision check cannot get round the wall.
    with pytest.raises(NoPathError, match="no collision-free joint path") as caught:
        with_path(Found(winner), scene, evaluator, space, [(TURNED, 0.0)], max_checks=1)
    assert "\n" not in str(caught.value)
