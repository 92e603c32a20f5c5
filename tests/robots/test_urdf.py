"""URDF robots: FK by hand and against yourdfpy, chain selection, shapes, errors."""

from __future__ import annotations

import numpy as np
import pytest
import yourdfpy
from tests.robots.helpers import ARM6_URDF, DATA, random_joints

from viewplan.errors import SceneError
from viewplan.geometry.transforms import make_transform, rpy_to_matrix
from viewplan.robots.urdf import UrdfRobot

ROT_X_MINUS_90 = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def test_arm6_zero_configuration_by_hand(arm6):
    # Straight up: y offsets 0.14 - 0.12 + 0.10 + 0.08, heights 0.16 + 0.45 + 0.40 + 0.09.
    expected = make_transform(ROT_X_MINUS_90, (0.0, 0.20, 1.10))
    np.testing.assert_allclose(arm6.flange2world(np.zeros(6)), expected, atol=1e-12)


def test_arm6_shoulder_lift_quarter_turn_by_hand(arm6):
    # Ry(90) about the shoulder-lift axis at (0, 0.14, 0.16) tips the arm onto +x:
    # the rest of the arm (0, 0.06, 0.94) from there becomes (0.94, 0.06, 0).
    rot_y90 = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
    expected = make_transform(rot_y90 @ ROT_X_MINUS_90, (0.94, 0.20, 0.16))
    joints = [0.0, np.pi / 2, 0.0, 0.0, 0.0, 0.0]
    np.testing.assert_allclose(arm6.flange2world(joints), expected, atol=1e-12)


def test_arm6_matches_yourdfpy_on_every_link(arm6):
    reference = yourdfpy.URDF.load(str(ARM6_URDF), load_meshes=False)
    joints = random_joints(arm6, 20, np.random.default_rng(0))
    frames = arm6.link_frames(joints)
    assert frames.shape == (20, 8, 4, 4)
    for config, config_frames in zip(joints, frames, strict=True):
        reference.update_cfg(config)
        for link_name, link2world in zip(arm6.link_names, config_frames, strict=True):
            np.testing.assert_allclose(link2world, reference.get_transform(link_name), atol=1e-12)


def test_arm6_model_facts(arm6):
    assert arm6.dof == 6 and arm6.n_links == 8
    assert arm6.link_names[0] == "base_link" and arm6.link_names[-1] == "tool0"
    np.testing.assert_allclose(arm6.joint_limits[2], [-2.9671, 2.9671])
    assert {shape.kind for shape in arm6.shapes} == {"box", "cylinder", "sphere"}
    upper_arm = [s for s in arm6.shapes if s.link == 2]
    assert len(upper_arm) == 1 and upper_arm[0].size == (0.055, 0.45)
    np.testing.assert_allclose(upper_arm[0].shape2link[:3, 3], [0.0, 0.0, 0.225])


def test_slider_tree_chain_and_hand_fk():
    robot = UrdfRobot(DATA / "slider_tree.urdf")
    assert robot.link_names == ["world", "carriage", "turret", "arm", "tip"]
    assert robot.joint_names == ["slide", "spin", "tilt"]
    np.testing.assert_array_equal(robot.prismatic, [True, False, False])
    np.testing.assert_allclose(
        robot.joint_limits, [[-0.4, 0.6], [-2 * np.pi, 2 * np.pi], [-1.0, 1.0]]
    )
    slide, spin, tilt = 0.25, 0.8, -0.6
    expected = make_transform(
        rpy_to_matrix((0.0, tilt, spin)), (slide + 0.3 * np.cos(spin), 0.3 * np.sin(spin), 0.7)
    )
    np.testing.assert_allclose(robot.flange2world([slide, spin, tilt]), expected, atol=1e-12)


def test_slider_tree_shapes_include_scaled_mesh():
    robot = UrdfRobot(DATA / "slider_tree.urdf")
    mesh_shape = next(s for s in robot.shapes if s.kind == "mesh")
    assert mesh_shape.link == 1
    np.testing.assert_allclose(mesh_shape.mesh.extents, [0.2, 0.2, 0.3], atol=1e-9)
    sphere = next(s for s in robot.shapes if s.kind == "sphere")
    assert sphere.link == 3 and sphere.size == (0.05,)


def test_explicit_tip_link_takes_the_side_branch():
    robot = UrdfRobot(DATA / "slider_tree.urdf", flange_link="camera_mount")
    assert robot.link_names == ["world", "carriage", "camera_mount"]
    assert robot.dof == 1
    np.testing.assert_allclose(robot.flange2world([0.1])[:3, 3], [0.1, 0.3, 0.5], atol=1e-12)


def test_base_pose_applied(arm6):
    base2world = make_transform(rpy_to_matrix((0.1, 0.2, -2.0)), (0.5, 0.4, 0.8))
    moved = UrdfRobot(ARM6_URDF, base2world=base2world)
    joints = random_joints(arm6, 10, np.random.default_rng(1))
    np.testing.assert_allclose(
        moved.link_frames(joints), base2world @ arm6.link_frames(joints), atol=1e-12
    )


@pytest.mark.parametrize("robot_file", ["arm6", "slider_tree"])
def test_jacobian_matches_finite_differences(robot_file):
    path = ARM6_URDF if robot_file == "arm6" else DATA / "slider_tree.urdf"
    robot = UrdfRobot(path)
    joints = random_joints(robot, 5, np.random.default_rng(2))
    flange2world, jacobian = robot.jacobian(joints)
    step = 1e-6
    for joint in range(robot.dof):
        shifted = joints.copy()
        shifted[:, joint] += step
        moved = robot.flange2world(shifted)
        linear = (moved[:, :3, 3] - flange2world[:, :3, 3]) / step
        spin = (
            (moved[:, :3, :3] - flange2world[:, :3, :3])
            / step
            @ np.swapaxes(flange2world[:, :3, :3], 1, 2)
        )
        angular = np.stack([spin[:, 2, 1], spin[:, 0, 2], spin[:, 1, 0]], axis=1)
        np.testing.assert_allclose(jacobian[:, :3, joint], linear, atol=1e-5)
        np.testing.assert_allclose(jacobian[:, 3:, joint], angular, atol=1e-5)


def test_sphere_deficit_beyond_bounding_sphere(arm6):
    # Bound: sum of the joint offsets after the shoulder-pan joint at (0, 0, 0.16).
    radius = 0.14 + np.hypot(0.12, 0.45) + 0.40 + 0.10 + 0.09 + 0.08
    direction = np.array([0.6, -0.3, 0.74]) / np.linalg.norm([0.6, -0.3, 0.74])
    flange2world = np.broadcast_to(np.eye(4), (2, 4, 4)).copy()
    flange2world[:, :3, 3] = [0.0, 0.0, 0.16] + np.array([[radius + 0.3], [0.5]]) * direction
    np.testing.assert_allclose(arm6.sphere_deficit(flange2world), [0.3, 0.0], atol=1e-12)
    deficit = arm6.reach_deficit(flange2world)
    assert deficit[0] >= 0.3 and deficit[1] == 0.0  # the second point is reachable


def test_numerical_reach_deficit_between_sphere_bound_and_sampled_distance():
    # The numerical (position-only) estimate, used for arms without a closed form.
    # Second method: the distance to the nearest of many sampled flange positions
    # bounds the true deficit from above (the search should find at least as close a
    # configuration); the bounding sphere bounds it from below.
    from scipy.spatial import cKDTree

    arm6 = UrdfRobot(ARM6_URDF, rng=np.random.default_rng(3), closed_form=False)
    rng = np.random.default_rng(20)
    reached = arm6.flange2world(random_joints(arm6, 100_000, rng))[:, :3, 3]
    # On the shoulder-pan axis (the arm's lateral offsets keep the flange off it),
    # straight above the reach, below the base, and a point the arm reaches.
    reachable = arm6.flange2world(np.array([0.4, -0.9, 1.3, 0.2, -0.5, 0.1]))[:3, 3]
    points = np.array([[0, 0, 0.16], [0, 0, -0.5], [0, 0, 1.5], [0.3, 0.3, -0.9], reachable])
    flange2world = np.broadcast_to(np.eye(4), (len(points), 4, 4)).copy()
    flange2world[:, :3, 3] = points
    deficit = arm6.reach_deficit(flange2world)
    sampled, _ = cKDTree(reached).query(points)
    assert np.all(deficit >= arm6.sphere_deficit(flange2world))
    assert np.all(deficit <= sampled + 1e-9)
    assert np.all(deficit[:4] > 0.03)  # unreachable although inside the sphere (but one)
    assert deficit[4] == 0.0


def test_missing_file_is_a_scene_error():
    with pytest.raises(SceneError, match="not found"):
        UrdfRobot(DATA / "no_such_robot.urdf")


def test_unsupported_joint_is_a_scene_error():
    with pytest.raises(SceneError, match="floating"):
        UrdfRobot(DATA / "bad_joint.urdf")


def test_unknown_tip_is_a_scene_error():
    with pytest.raises(SceneError, match="flange_link 'gripper' is not a link") as caught:
        UrdfRobot(ARM6_URDF, flange_link="gripper")
    assert "the chain's links: base_link, shoulder_link, upper_arm_link" in str(caught.value)
    assert str(caught.value).endswith("wrist_3_link, tool0")
    assert caught.value.file == str(ARM6_URDF)


def one_joint_urdf(tmp_path, joint_type: str, extra: str):
    """A two-link URDF whose single joint has type ``joint_type`` and body ``extra``."""
    path = tmp_path / "one_joint.urdf"
    path.write_text(
        '<robot name="one"><link name="base"/><link name="tip"/>'
        f'<joint name="j1" type="{joint_type}"><parent link="base"/><child link="tip"/>'
        f"{extra}</joint></robot>"
    )
    return path


@pytest.mark.parametrize(
    ("joint_type", "limit", "expected"),
    [
        # URDF spec: a missing lower or upper bound is 0
        ("revolute", '<limit upper="1.5" effort="1" velocity="1"/>', (0.0, 1.5)),
        ("revolute", '<limit lower="-0.7" effort="1" velocity="1"/>', (-0.7, 0.0)),
        ("prismatic", '<limit lower="-0.2" upper="0.3" effort="1" velocity="1"/>', (-0.2, 0.3)),
        ("continuous", "", (-2 * np.pi, 2 * np.pi)),  # one turn each way
    ],
)
def test_joint_limits_follow_the_urdf_defaults(tmp_path, joint_type, limit, expected):
    path = one_joint_urdf(tmp_path, joint_type, f'<axis xyz="0 0 1"/>{limit}')
    robot = UrdfRobot(path, n_seeds=1)
    assert robot.joint_limits.tolist() == [list(expected)]


@pytest.mark.parametrize(
    ("joint_type", "limit"),
    [
        ("revolute", '<limit lower="1.0" upper="0.5" effort="1" velocity="1"/>'),
        ("revolute", '<limit lower="0.4" upper="0.4" effort="1" velocity="1"/>'),
        ("revolute", '<limit lower="0.5" effort="1" velocity="1"/>'),  # upper = 0
        ("prismatic", ""),  # no <limit>: [0, 0], not +-pi metres
        ("revolute", '<limit effort="1" velocity="1"/>'),
    ],
)
def test_empty_joint_range_is_a_scene_error_naming_joint_and_file(tmp_path, joint_type, limit):
    path = one_joint_urdf(tmp_path, joint_type, f'<axis xyz="1 0 0"/>{limit}')
    with pytest.raises(SceneError, match="'j1' needs limit lower < upper") as caught:
        UrdfRobot(path, n_seeds=1)
    assert caught.value.file == str(path)
    assert caught.value.field == "joints.j1.limit"


@pytest.mark.parametrize("joint_type", ["revolute", "continuous", "prismatic"])
def test_zero_joint_axis_is_a_scene_error(tmp_path, joint_type):
    limit = '<limit lower="-1" upper="1" effort="1" velocity="1"/>'
    path = one_joint_urdf(tmp_path, joint_type, f'<axis xyz="0 0 0"/>{limit}')
    with pytest.raises(SceneError, match="'j1' has a zero axis") as caught:
        UrdfRobot(path, n_seeds=1)
    assert (caught.value.file, caught.value.field) == (str(path), "joints.j1.axis")
