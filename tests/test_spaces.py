"""Search spaces: bounds derived from the scene, params -> camera poses."""

from __future__ import annotations

import numpy as np
import pytest

import viewplan
from viewplan.errors import SceneError, ViewplanValueError
from viewplan.geometry.transforms import LEVEL_CONE
from viewplan.robots import build_robot
from viewplan.scene.io import scene_from_dict
from viewplan.scene.presets import view_preference
from viewplan.spaces import camera_reach_box, get_space, make_space, space_names, task_origin


@pytest.fixture(scope="module")
def demo():
    scene = viewplan.demo_scene()
    return scene, build_robot(scene.camera_robot(), scene)


def test_registry_lists_the_spaces_and_refuses_unknown_names(demo):
    assert space_names() == ["joints", "mount", "pose", "upright"]
    with pytest.raises(ViewplanValueError, match="unknown search space 'cube'"):
        make_space("cube", *demo)


def test_upright_poses_look_at_the_task_centre_with_world_up_at_the_image_top(demo):
    space = make_space("upright", *demo)
    rng = np.random.default_rng(1)
    params = rng.uniform(space.bounds[:, 0], space.bounds[:, 1], size=(50, 3))
    cam2world = space.to_cam2world(params)
    target = task_origin(demo[0])
    expected_axis = (target - params) / np.linalg.norm(target - params, axis=1, keepdims=True)
    np.testing.assert_allclose(cam2world[:, :3, 2], expected_axis, atol=1e-12)
    np.testing.assert_allclose(cam2world[:, :3, 3], params)
    rotations = cam2world[:, :3, :3]
    np.testing.assert_allclose(
        rotations @ rotations.transpose(0, 2, 1), np.tile(np.eye(3), (50, 1, 1)), atol=1e-12
    )
    np.testing.assert_allclose(np.linalg.det(rotations), 1.0)
    # Away from the vertical, image x (right) is horizontal and image y (down) points
    # downward in the world (near it the task's long side sets the roll: test_roll.py).
    tilted = np.arccos(np.abs(expected_axis[:, 2])) >= LEVEL_CONE
    assert tilted.sum() > 25
    np.testing.assert_allclose(cam2world[tilted, 2, 0], 0.0, atol=1e-12)
    assert np.all(cam2world[tilted, 2, 1] < 0)


def test_to_candidate_is_the_vectorised_map_of_one_point(demo):
    space = make_space("upright", *demo)
    x = space.bounds.mean(axis=1)
    np.testing.assert_array_equal(
        space.to_candidate(x)["cam2world"], space.to_cam2world(x[None])[0]
    )


def test_upright_box_is_cut_by_task_distance_reach_and_the_workspace_floor(demo):
    scene, robot = demo
    space = make_space("upright", scene, robot, distance_margin=1.25)
    far = view_preference(scene.task).distance[1] * 1.25
    centre = task_origin(scene)
    assert np.all(space.bounds[:, 0] >= centre - far - 1e-12)
    assert np.all(space.bounds[:, 1] <= centre + far + 1e-12)
    floor = next(p for p in scene.workspace if p.normal == (0.0, 0.0, 1.0)).offset
    assert space.bounds[2, 0] == pytest.approx(floor)
    reach = camera_reach_box(scene, robot)
    assert np.all(space.bounds[:, 0] >= reach[:, 0]) and np.all(space.bounds[:, 1] <= reach[:, 1])


def test_reach_box_holds_the_camera_for_joints_it_never_sampled(demo):
    scene, robot = demo
    reach = camera_reach_box(scene, robot)
    limits = robot.joint_limits
    joints = np.random.default_rng(99).uniform(limits[:, 0], limits[:, 1], size=(3000, 6))
    cam2flange = scene.camera.camera_to_flange.matrix()
    cam2world = robot.flange2world(joints) @ cam2flange
    positions = cam2world[:, :3, 3]
    assert np.all(positions >= reach[:, 0]) and np.all(positions <= reach[:, 1])


def test_bounds_override_and_its_shape_check(demo):
    box = [[0.0, 0.1], [-0.4, -0.3], [0.5, 0.6]]
    np.testing.assert_array_equal(make_space("upright", *demo, bounds=box).bounds, box)
    with pytest.raises(ViewplanValueError, match=r"shape \(3, 2\)"):
        make_space("upright", *demo, bounds=[[0, 1], [0, 1]])
    with pytest.raises(ViewplanValueError, match="low < high"):
        make_space("upright", *demo, bounds=[[0, 1], [0, 1], [1, 0]])


def test_pose_space_rotates_the_look_at_frame_in_camera_coordinates(demo):
    upright = make_space("upright", *demo)
    pose = make_space("pose", *demo, max_rotation=0.4)
    assert pose.names == ("x", "y", "z", "rx", "ry", "rz")
    np.testing.assert_allclose(pose.bounds[3:], [[-0.4, 0.4]] * 3)
    position = upright.bounds.mean(axis=1)
    np.testing.assert_allclose(
        pose.to_cam2world(np.r_[position, 0, 0, 0][None])[0],
        upright.to_candidate(position)["cam2world"],
    )
    # A roll of 0.3 rad about the optical axis keeps the axis and turns image x by 0.3 rad.
    rolled = pose.to_cam2world(np.r_[position, 0, 0, 0.3][None])[0]
    level = upright.to_candidate(position)["cam2world"]
    np.testing.assert_allclose(rolled[:3, 2], level[:3, 2], atol=1e-12)
    assert np.arccos(np.clip(rolled[:3, 0] @ level[:3, 0], -1, 1)) == pytest.approx(0.3)
    # A pan (rotation about camera y) of 0.2 rad tilts the optical axis 0.2 rad off the task.
    panned = pose.to_cam2world(np.r_[position, 0, 0.2, 0][None])[0]
    assert np.arccos(panned[:3, 2] @ level[:3, 2]) == pytest.approx(0.2)


def test_joint_space_uses_the_limits_cut_to_one_turn_centred_on_home(demo):
    scene, robot = demo
    space = make_space("joints", scene, robot)
    home = robot.home[:, None]
    expected = np.clip(robot.joint_limits, home - np.pi, home + np.pi)
    np.testing.assert_allclose(space.bounds, expected)
    # the Puma's q3 (-225..45 deg, home -180 deg): -225..0 deg, one turn about home
    np.testing.assert_allclose(np.degrees(space.bounds[2]), [-225.0, 0.0])
    assert space.names == tuple(f"q{i}" for i in range(1, 7))
    q = space.bounds.mean(axis=1)
    np.testing.assert_array_equal(space.to_candidate(q)["joints"], q)
    with pytest.raises(NotImplementedError):
        space.to_cam2world(q[None])


def test_a_workspace_that_excludes_every_reachable_height_is_an_error(demo):
    data = viewplan.demo_scene().model_dump(mode="json", by_alias=True, exclude_defaults=True)
    data["workspace"] = [{"normal": [0.0, 0.0, 1.0], "offset": 3.0}]
    scene = scene_from_dict(data)
    with pytest.raises(SceneError, match="cannot bring the camera within") as error:
        make_space("upright", scene, build_robot(scene.camera_robot(), scene))
    assert error.value.field == "camera.robot"


def test_each_space_lists_its_options_and_parameter_names(demo):
    scene, robot = demo
    options = {name: get_space(name).option_names() for name in space_names()}
    assert options == {
        "upright": ("distance_margin",),
        "pose": ("distance_margin", "max_rotation"),
        "joints": (),
        "mount": ("max_turn",),  # a fixed camera's space (tests/test_view_sets.py)
    }
    for name in set(space_names()) - {"mount"}:
        space = make_space(name, scene, robot)
        assert get_space(name).parameter_names(robot) == space.names
        assert len(space.names) == space.bounds.shape[0]


@pytest.mark.parametrize(
    ("name", "option", "value"),
    [
        ("upright", "distance_margin", 0.0),
        ("pose", "max_rotation", -0.1),
        ("pose", "max_rotation", "big"),
    ],
)
def test_space_options_must_be_positive_numbers(demo, name, option, value):
    with pytest.raises(ViewplanValueError, match=f"{option} must be a positive number"):
        make_space(name, *demo, **{option: value})


@pytest.mark.parametrize("name", ["upright", "pose"])
def test_a_position_on_the_task_origin_is_a_finite_downward_pose_not_nan(demo, name):
    # The default box is centred on the task origin, so drivers that start at the
    # box centre land exactly there; look_at alone would refuse (no direction).
    scene, robot = demo
    space = make_space(name, scene, robot)
    origin = task_origin(scene)
    params = np.zeros((2, len(space.names)))
    params[:, :3] = [origin, origin + [0.3, 0.0, 0.0]]
    cam2world = space.to_cam2world(params)
    assert np.all(np.isfinite(cam2world))
    np.testing.assert_allclose(cam2world[0, :3, 3], origin)
    np.testing.assert_allclose(cam2world[0, :3, 2], [0.0, 0.0, -1.0], atol=1e-12)  # down
    np.testing.assert_allclose(cam2world[1, :3, 2], [-1.0, 0.0, 0.0], atol=1e-12)  # at task
    rotation = cam2world[0, :3, :3]
    np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(rotation) == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("normal", "offset", "low", "high"),
    [
        ((0.0, 0.0, 2.0), 0.1, 0.05, None),  # 2 z >= 0.1: z >= 0.05
        ((0.0, 0.0, -4.0), -2.0, None, 0.5),  # -4 z >= -2: z <= 0.5
    ],
)
def test_axis_aligned_planes_of_any_normal_length_cut_the_box_where_they_lie(
    demo, normal, offset, low, high
):
    data = viewplan.demo_scene().model_dump(mode="json", by_alias=True, exclude_defaults=True)
    data["workspace"] = [{"normal": list(normal), "offset": offset}]
    scene = scene_from_dict(data)
    bounds = make_space("upright", scene, build_robot(scene.camera_robot(), scene)).bounds
    if low is not None:
        assert bounds[2, 0] == pytest.approx(low)
    if high is not None:
        assert bounds[2, 1] == pytest.approx(high)


def _mount_space(mount):
    from viewplan.fixed_mount import FixedMount

    scene = scene_from_dict(
        {"camera": {"horizontal_fov": 1.0, "mount": mount}, "task": {"box": [0.1, 0.1, 0.1]}}
    )
    return make_space("mount", scene, FixedMount(scene.camera.mount))


def _pose_spaces(demo):
    """Every registered space of camera poses, one per kind of mount region."""
    spaces = [make_space(name, *demo) for name in ("upright", "pose")]
    spaces.append(_mount_space({"box": {"center": [0.3, 0.2, 1.0], "size": [1.0, 1.0, 0.5]}}))
    rectangles = [
        {"origin": [-1.0, 1.0, 0.5], "u": [2.0, 0.0, 0.0], "v": [0.0, 0.0, 1.0]},
        {"origin": [1.0, -1.0, 0.5], "u": [0.0, 2.0, 0.0], "v": [0.0, 0.0, 1.0]},
    ]
    spaces.append(_mount_space({"rectangles": rectangles}))
    spaces.append(_mount_space({"rectangles": rectangles[:1]}))
    spaces.append(
        _mount_space(
            {
                "brackets": [
                    {"name": "a", "xyz": [0.5, 0.5, 1.5]},
                    {"name": "b", "xyz": [-0.5, 0.2, 1.2]},
                ]
            }
        )
    )
    return spaces


def test_every_pose_space_maps_many_points_as_it_maps_each_alone(demo):
    # the planner maps a driver's whole batch at once (objective.badness_of); each pose
    # must be the one the point alone gives (also near the vertical, where level_up
    # turns the roll, and on the task's aim point, where the view looks straight down)
    names = set()
    for space in _pose_spaces(demo):
        assert space.poses
        names.add(space.name)
        rng = np.random.default_rng(7)
        params = rng.uniform(space.bounds[:, 0], space.bounds[:, 1], size=(40, space.dim))
        if space.name != "mount":
            params[0, :3] = space.target  # the degenerate look-at
            params[1, :3] = space.target + [1e-3, -2e-3, 0.4]  # 0.3 degrees off vertical
        together = space.to_cam2world(params)
        alone = np.array([space.to_candidate(x)["cam2world"] for x in params])
        np.testing.assert_allclose(together, alone, rtol=0, atol=1e-12)
        rotations = together[:, :3, :3]
        np.testing.assert_allclose(
            rotations @ rotations.transpose(0, 2, 1), np.tile(np.eye(3), (40, 1, 1)), atol=1e-12
        )
    assert names == set(space_names()) - {"joints"}
    assert not make_space("joints", *demo).poses
