"""ROS / MoveIt export: values round-trip through the YAML (quaternions checked with
the quaternion-to-matrix formula written out here, frames composed by hand), the
optical frame follows REP-103, and bad result files fail in one line."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

import viewplan
from viewplan.evaluation.evaluator import Evaluator
from viewplan.export import ResultFileError, export_text, robot_fields
from viewplan.paths import JointPath


def quaternion_matrix(x, y, z, w) -> np.ndarray:
    """Rotation of a unit quaternion (Hamilton), written out."""
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def transform(translation: dict, rotation: dict) -> np.ndarray:
    matrix = np.eye(4)
    matrix[:3, :3] = quaternion_matrix(rotation["x"], rotation["y"], rotation["z"], rotation["w"])
    matrix[:3, 3] = [translation["x"], translation["y"], translation["z"]]
    return matrix


JOINTS = np.array([0.3, 0.6, -2.6, 0.4, 0.9, -0.7])


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    """A result.json of the demo arm at fixed joints, with a two-waypoint path."""
    scene = viewplan.demo_scene()
    evaluator = Evaluator(scene)
    robot = evaluator.workcell.camera_robot
    evaluation = evaluator.evaluate(joints=JOINTS, full=True)
    path = JointPath(np.array([robot.home, JOINTS]), 1.0, 0.1, "RRTConnect", 0.03, 0.02, 10, 0)
    fields = robot_fields(robot, JOINTS, evaluation.flange2world, evaluation.cam2world, 0, path)
    result = {"camera_to_world": evaluation.cam2world.tolist(), "joints": JOINTS.tolist(), **fields}
    file = tmp_path_factory.mktemp("export") / "result.json"
    file.write_text(json.dumps(result))
    return file, evaluation, robot


def test_result_fields_name_joints_frames_and_units(planned):
    file, evaluation, robot = planned
    result = json.loads(file.read_text())
    assert result["joint_names"] == [f"left_joint_{i}" for i in range(1, 7)]
    assert result["flange_pose"]["frame_id"] == "world"
    assert result["flange_pose"]["child_frame_id"] == "left_flange"
    assert result["camera_pose"]["child_frame_id"] == "camera_optical_frame"
    assert result["units"]["length"] == "m" and result["units"]["angle"] == "rad"
    for key, matrix in (
        ("flange_pose", evaluation.flange2world),
        ("camera_pose", evaluation.cam2world),
    ):
        pose = result[key]
        x, y, z, w = pose["quaternion"]
        assert w >= 0
        np.testing.assert_allclose(quaternion_matrix(x, y, z, w), matrix[:3, :3], atol=1e-12)
        np.testing.assert_allclose(pose["position"], matrix[:3, 3], atol=1e-12)


def test_ros_export_round_trips(planned):
    file, evaluation, robot = planned
    document = yaml.safe_load(export_text(file, "ros"))
    state = document["joint_state"]
    assert state["name"] == [f"left_joint_{i}" for i in range(1, 7)]
    np.testing.assert_allclose(state["position"], JOINTS, atol=0)
    camera = document["camera_pose"]
    assert camera["header"]["frame_id"] == "world"
    cam2world = transform(camera["pose"]["position"], camera["pose"]["orientation"])
    np.testing.assert_allclose(cam2world, evaluation.cam2world, atol=1e-12)
    mount, optical = document["static_transforms"]
    assert mount["header"]["frame_id"] == "left_flange"
    assert mount["child_frame_id"] == "camera_link"
    assert optical["header"]["frame_id"] == "camera_link"
    assert optical["child_frame_id"] == "camera_optical_frame"
    # REP-103: camera_link -> optical frame is roll -90 deg, yaw -90 deg; quaternion
    # (-0.5, 0.5, -0.5, 0.5); the optical z (forward) is the link's x, x (right) its -y.
    rotation = optical["transform"]["rotation"]
    np.testing.assert_allclose([rotation[k] for k in "xyzw"], [-0.5, 0.5, -0.5, 0.5], atol=1e-12)
    link2flange = transform(**mount["transform"])
    optical2link = transform(**optical["transform"])
    np.testing.assert_allclose(optical2link[:3, :3] @ [0, 0, 1], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(optical2link[:3, :3] @ [1, 0, 0], [0, -1, 0], atol=1e-12)
    # world <- flange (forward kinematics) <- camera_link <- optical is the camera pose,
    # and the mount is the scene's camera_to_flange.
    flange2world = robot.flange2world(JOINTS)
    np.testing.assert_allclose(
        flange2world @ link2flange @ optical2link, evaluation.cam2world, atol=1e-9
    )
    cam2flange = viewplan.demo_scene().camera.camera_to_flange.matrix()
    np.testing.assert_allclose(link2flange @ optical2link, cam2flange, atol=1e-9)
    points = document["joint_path"]["points"]
    np.testing.assert_allclose(points[-1]["positions"], JOINTS, atol=0)


def test_moveit_export_is_a_joint_goal(planned):
    file, _, robot = planned
    document = yaml.safe_load(export_text(file, "moveit"))
    assert document["group_name"] == "left"
    (goal,) = document["goal_constraints"]
    constraints = goal["joint_constraints"]
    assert [c["joint_name"] for c in constraints] == [f"left_joint_{i}" for i in range(1, 7)]
    np.testing.assert_allclose([c["position"] for c in constraints], JOINTS, atol=0)
    assert all(c["tolerance_above"] > 0 and c["tolerance_below"] > 0 for c in constraints)
    np.testing.assert_allclose(document["start_state"]["joint_state"]["position"], robot.home)


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda r: r.pop("joint_names"), "joint_names: missing"),
        (lambda r: r.update(joints=None), "joints: the plan reached no joints"),
        (lambda r: r.update(joints=[0.0, 1.0]), "joint_names: 6 names for 2 joint values"),
        (
            lambda r: r["camera_pose"].update(quaternion=[0, 0, 0, 2]),
            "camera_pose.quaternion: must be a unit",
        ),
        (
            lambda r: r["flange_pose"].update(position=[0, "a", 0]),
            "flange_pose.position: must be 3 finite",
        ),
        (lambda r: r["path"].update(waypoints=[[0.0]]), "path.waypoints.0: must be 6 finite"),
    ],
)
def test_bad_result_files_fail_in_one_line(planned, tmp_path, mutate, message):
    result = json.loads(planned[0].read_text())
    mutate(result)
    file = tmp_path / "result.json"
    file.write_text(json.dumps(result))
    with pytest.raises(ResultFileError, match=message) as caught:
        export_text(file, "ros")
    assert "\n" not in str(caught.value) and str(file) in str(caught.value)


def test_unreadable_result_files(tmp_path):
    with pytest.raises(ResultFileError, match="no such file"):
        export_text(tmp_path / "missing.json", "ros")
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(ResultFileError, match="not JSON"):
        export_text(tmp_path / "bad.json", "moveit")
    (tmp_path / "list.json").write_text("[1, 2]")
    with pytest.raises(ResultFileError, match="not a viewplan result"):
        export_text(tmp_path / "list.json", "ros")
