"""Robot-ready output: the plan's joints and poses for ROS and MoveIt.

Frames (REP-103 / REP-105 names):

``world``
    the scene's world frame (z up), the ``frame_id`` of every world pose.
``<flange>``
    the camera robot's flange: a URDF robot's tip link, else ``<robot>_flange``.
``camera_link``
    the camera body frame in ROS convention: x forward (along the optical axis),
    y left, z up.
``camera_optical_frame``
    the camera frame this project plans with (OpenCV convention: z forward along the
    optical axis, x right, y down in the image), which is REP-103's optical frame.

``camera_optical_frame`` -> ``camera_link`` is the fixed rotation
:data:`OPTICAL_TO_LINK`; quaternions are ``(x, y, z, w)`` (Hamilton, unit length, w >= 0),
positions in metres, joint values in radians (metres for prismatic joints).

:func:`robot_fields` gives the ``result.json`` entries; :func:`load_result` reads
them back (one-line :class:`ResultFileError` for a bad file); :func:`ros_document`
and :func:`moveit_document` build the exported YAML documents.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from viewplan.errors import ViewplanValueError

WORLD_FRAME = "world"
CAMERA_LINK = "camera_link"
OPTICAL_FRAME = "camera_optical_frame"
#: (3, 3) rotation taking optical-frame coordinates to camera_link coordinates: the
#: optical z (forward) is the link's x, optical x (right) is the link's -y, optical y
#: (down) is the link's -z.
OPTICAL_TO_LINK = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
#: Export formats by name.
FORMATS = ("ros", "moveit")
#: The units ``result.json`` states.
UNITS = {
    "length": "m",
    "angle": "rad",
    "joints": "rad (m for prismatic joints)",
    "quaternion": "x, y, z, w (unit, w >= 0)",
    "time": "s",
}
#: Joint tolerance (rad) of the exported MoveIt goal constraints.
GOAL_TOLERANCE = 1e-3


class ResultFileError(ViewplanValueError):
    """A result file that cannot be exported (unreadable, not viewplan's, no joints)."""

    def __init__(self, file, message: str, key: str | None = None):
        where = f"{file}: {key}" if key else str(file)
        super().__init__(f"{where}: {message}")


def joint_names(robot) -> list[str]:
    """The camera robot's joint names: a URDF robot's own, else ``<robot>_joint_<i>``."""
    names = getattr(robot, "joint_names", None)
    return list(names) if names else [f"{robot.name}_joint_{i + 1}" for i in range(robot.dof)]


def flange_frame(robot) -> str:
    """The flange's frame name: a URDF robot's tip link, else ``<robot>_flange``."""
    links = getattr(robot, "link_names", None)
    return str(links[-1]) if links else f"{robot.name}_flange"


def ik_branch(robot, flange2world, joints, tolerance: float = 1e-6) -> int | None:
    """Index of ``joints`` (dof,) among the valid IK branches of ``flange2world`` (nearest
    home first, as :meth:`~viewplan.robots.base.RobotModel.ik` orders them), or ``None``
    when none is within ``tolerance`` (rad) of it."""
    solutions = robot.ik(np.asarray(flange2world, dtype=float))
    if len(solutions) == 0:
        return None
    gaps = np.linalg.norm(solutions - np.asarray(joints, dtype=float), axis=1)
    best = int(np.argmin(gaps))
    return best if gaps[best] <= tolerance else None


def quaternion_xyzw(rotation: np.ndarray) -> list[float]:
    """Unit quaternion ``[x, y, z, w]`` (w >= 0) of a (3, 3) rotation matrix."""
    from scipy.spatial.transform import Rotation

    quaternion = Rotation.from_matrix(np.asarray(rotation, dtype=float)).as_quat()
    return (quaternion if quaternion[3] >= 0 else -quaternion).tolist()


def rotation_of(quaternion) -> np.ndarray:
    """(3, 3) rotation matrix of a unit quaternion ``[x, y, z, w]``."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_quat(np.asarray(quaternion, dtype=float)).as_matrix()


def stamped_pose(a2b: np.ndarray, frame_id: str, child_frame_id: str) -> dict[str, Any]:
    """A pose entry of result.json: frame ``child_frame_id`` in ``frame_id``."""
    a2b = np.asarray(a2b, dtype=float)
    return {
        "frame_id": frame_id,
        "child_frame_id": child_frame_id,
        "position": a2b[:3, 3].tolist(),
        "quaternion": quaternion_xyzw(a2b[:3, :3]),
    }


def matrix_of(pose: dict[str, Any]) -> np.ndarray:
    """(4, 4) child -> frame transform of a pose entry (:func:`stamped_pose`)."""
    matrix = np.eye(4)
    matrix[:3, :3] = rotation_of(pose["quaternion"])
    matrix[:3, 3] = pose["position"]
    return matrix


def robot_fields(robot, joints, flange2world, cam2world, ik_branch, path=None) -> dict:
    """The robot-ready entries of ``result.json``.

    Parameters
    ----------
    robot : the camera robot's model (``None``: every entry but ``units`` is ``None``).
    joints : (dof,) planned joints, or ``None`` (unreachable).
    flange2world, cam2world : (4, 4) planned flange and camera (optical frame) poses.
    ik_branch : index of the joints among the pose's valid IK branches (nearest home
        first), or ``None``.
    path : a :class:`~viewplan.paths.JointPath` to the joints, or ``None``.
    """
    if robot is None:
        keys = ("robot", "joint_names", "ik_branch", "flange_pose", "camera_pose")
        return {**dict.fromkeys(keys), "units": dict(UNITS), "path": None}
    flange = flange_frame(robot)
    return {
        "robot": robot.name,
        "joint_names": joint_names(robot),
        "ik_branch": None if ik_branch is None else int(ik_branch),
        "flange_pose": stamped_pose(flange2world, WORLD_FRAME, flange),
        "camera_pose": stamped_pose(cam2world, WORLD_FRAME, OPTICAL_FRAME),
        "units": dict(UNITS),
        "path": None if path is None else path.to_dict(),
    }


# -- reading a result file back ------------------------------------------------------------


def load_result(file) -> dict[str, Any]:
    """The checked contents of a ``result.json`` to export.

    Raises ResultFileError (one line naming the file and the key) for a missing or
    unreadable file, bad JSON, a missing or malformed key, or a plan without joints.
    """
    file = Path(file)
    try:
        result = json.loads(file.read_text())
    except FileNotFoundError:
        raise ResultFileError(file, "no such file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise ResultFileError(file, f"cannot read it ({error.__class__.__name__})") from None
    except json.JSONDecodeError as error:
        raise ResultFileError(file, f"not JSON ({error.msg}, line {error.lineno})") from None
    if not isinstance(result, dict):
        raise ResultFileError(file, "not a viewplan result (expected a JSON object)")
    for key in ("joints", "joint_names", "robot", "flange_pose", "camera_pose"):
        if key not in result:
            raise ResultFileError(
                file, "missing (is this a viewplan plan result.json of this version?)", key
            )
    joints = result["joints"]
    if joints is None:
        raise ResultFileError(
            file, "the plan reached no joints (unreachable): nothing to export", "joints"
        )
    _numbers(file, "joints", joints)
    names = result["joint_names"]
    if not (isinstance(names, list) and all(isinstance(n, str) and n for n in names)):
        raise ResultFileError(file, "must be a list of joint names", "joint_names")
    if len(names) != len(joints):
        raise ResultFileError(
            file, f"{len(names)} names for {len(joints)} joint values", "joint_names"
        )
    if not isinstance(result["robot"], str) or not result["robot"]:
        raise ResultFileError(file, "must be the camera robot's name", "robot")
    for key in ("flange_pose", "camera_pose"):
        _check_pose(file, key, result[key])
    path = result.get("path")
    if path is not None:
        waypoints = path.get("waypoints") if isinstance(path, dict) else None
        if not isinstance(waypoints, list) or not waypoints:
            raise ResultFileError(
                file, "must be a non-empty list of joint vectors", "path.waypoints"
            )
        for index, waypoint in enumerate(waypoints):
            _numbers(file, f"path.waypoints.{index}", waypoint, len(joints))
    return result


def _numbers(file, key: str, values, length: int | None = None) -> None:
    ok = isinstance(values, list) and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in values
    )
    if not ok or (length is not None and len(values) != length):
        wanted = f"{length} finite numbers" if length else "a list of finite numbers"
        raise ResultFileError(file, f"must be {wanted}", key)


def _check_pose(file, key: str, pose) -> None:
    if not isinstance(pose, dict):
        raise ResultFileError(file, "must be a pose object", key)
    for name in ("frame_id", "child_frame_id"):
        if not isinstance(pose.get(name), str) or not pose[name]:
            raise ResultFileError(file, "must be a frame name", f"{key}.{name}")
    _numbers(file, f"{key}.position", pose.get("position"), 3)
    _numbers(file, f"{key}.quaternion", pose.get("quaternion"), 4)
    if abs(float(np.linalg.norm(pose["quaternion"])) - 1.0) > 1e-6:
        raise ResultFileError(file, "must be a unit quaternion [x, y, z, w]", f"{key}.quaternion")


# -- the exported documents -------------------------------------------------------------


def _header(frame_id: str) -> dict[str, Any]:
    return {"stamp": {"sec": 0, "nanosec": 0}, "frame_id": frame_id}


def _transform(a2b: np.ndarray, frame_id: str, child_frame_id: str) -> dict[str, Any]:
    """geometry_msgs/TransformStamped of frame ``child_frame_id`` in ``frame_id``."""
    x, y, z = (float(v) for v in a2b[:3, 3])
    qx, qy, qz, qw = quaternion_xyzw(a2b[:3, :3])
    return {
        "header": _header(frame_id),
        "child_frame_id": child_frame_id,
        "transform": {
            "translation": {"x": x, "y": y, "z": z},
            "rotation": {"x": qx, "y": qy, "z": qz, "w": qw},
        },
    }


def _joint_state(result) -> dict[str, Any]:
    """sensor_msgs/JointState of the planned joints."""
    return {
        "header": _header(""),
        "name": list(result["joint_names"]),
        "position": [float(q) for q in result["joints"]],
        "velocity": [],
        "effort": [],
    }


def ros_document(result: dict[str, Any]) -> dict[str, Any]:
    """The ``--format ros`` document for a :func:`load_result` mapping.

    ``joint_state``: sensor_msgs/JointState of the planned joints. ``camera_pose``:
    geometry_msgs/PoseStamped of ``camera_optical_frame`` in ``world``.
    ``static_transforms``: geometry_msgs/TransformStamped list (a tf2_msgs/TFMessage)
    of the camera mount, ``<flange>`` -> ``camera_link`` -> ``camera_optical_frame``
    (REP-103). ``joint_path`` (if planned): trajectory_msgs/JointTrajectory waypoints,
    positions only; timing is left to the controller.
    """
    camera, flange = result["camera_pose"], result["flange_pose"]
    cam2world, flange2world = matrix_of(camera), matrix_of(flange)
    optical2flange = np.linalg.inv(flange2world) @ cam2world
    optical2link = np.eye(4)
    optical2link[:3, :3] = OPTICAL_TO_LINK
    link2flange = optical2flange @ np.linalg.inv(optical2link)
    x, y, z = (float(v) for v in camera["position"])
    qx, qy, qz, qw = (float(v) for v in camera["quaternion"])
    document = {
        "joint_state": _joint_state(result),
        "camera_pose": {
            "header": _header(camera["frame_id"]),
            "pose": {
                "position": {"x": x, "y": y, "z": z},
                "orientation": {"x": qx, "y": qy, "z": qz, "w": qw},
            },
        },
        "static_transforms": [
            _transform(link2flange, flange["child_frame_id"], CAMERA_LINK),
            _transform(optical2link, CAMERA_LINK, camera["child_frame_id"]),
        ],
    }
    path = result.get("path")
    if path is not None:
        document["joint_path"] = {
            "header": _header(""),
            "joint_names": list(result["joint_names"]),
            "points": [{"positions": [float(q) for q in w]} for w in path["waypoints"]],
        }
    return document


def moveit_document(result: dict[str, Any]) -> dict[str, Any]:
    """The ``--format moveit`` document: a joint-space goal (moveit_msgs/Constraints
    with one JointConstraint per joint, tolerance :data:`GOAL_TOLERANCE`) for the
    planning group named after the camera robot, and the start state if a path was
    planned (its first waypoint)."""
    names, joints = result["joint_names"], result["joints"]
    document: dict[str, Any] = {
        "group_name": result["robot"],
        "goal_constraints": [
            {
                "name": "viewplan_view",
                "joint_constraints": [
                    {
                        "joint_name": name,
                        "position": float(q),
                        "tolerance_above": GOAL_TOLERANCE,
                        "tolerance_below": GOAL_TOLERANCE,
                        "weight": 1.0,
                    }
                    for name, q in zip(names, joints, strict=True)
                ],
            }
        ],
    }
    path = result.get("path")
    if path is not None:
        start = [float(q) for q in path["waypoints"][0]]
        document["start_state"] = {"joint_state": {"name": list(names), "position": start}}
    return document


DOCUMENTS = {"ros": ros_document, "moveit": moveit_document}


def export_text(result_file, fmt: str) -> str:
    """The YAML text exporting ``result_file`` in format ``fmt`` (one of :data:`FORMATS`).

    Raises ResultFileError for a bad result file, ViewplanValueError for an unknown format.
    """
    import yaml

    if fmt not in DOCUMENTS:
        raise ViewplanValueError(f"unknown export format {fmt!r}; known: {', '.join(FORMATS)}")
    document = DOCUMENTS[fmt](load_result(result_file))
    comment = (
        f"# viewplan export --format {fmt} of {Path(result_file).name}: metres, radians, "
        "quaternions x y z w; frames per REP-103 (camera_optical_frame: z forward, "
        "x right, y down)\n"
    )
    return comment + yaml.safe_dump(document, sort_keys=False, default_flow_style=None)
