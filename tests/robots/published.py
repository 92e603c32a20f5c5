"""The vendored published robot descriptions (tests/data/robots, see its README)."""

from __future__ import annotations

from tests.robots.helpers import DATA

#: name -> (URDF, flange link, SRDF), each file as published.
PUBLISHED = {
    "ur5": (
        DATA / "ur_description" / "urdf" / "ur5.urdf",
        "tool0",
        DATA / "ur5_moveit_config" / "config" / "ur5.srdf",
    ),
    "panda": (
        DATA / "panda_description" / "urdf" / "panda.urdf",
        "panda_link8",
        DATA / "panda_moveit_config" / "config" / "panda.srdf",
    ),
    "irb2400": (
        DATA / "abb_irb2400_support" / "urdf" / "irb2400.urdf",
        "tool0",
        DATA / "abb_irb2400_moveit_config" / "config" / "abb_irb2400.srdf",
    ),
}


#: camera offset (m) along the flange's z axis: clear of the Panda's hand and fingers
#: (the hand's mesh reaches 0.066 m past panda_link8, the fingertips 0.112 m)
CAMERA_OFFSET = {"ur5": 0.05, "panda": 0.12, "irb2400": 0.05}


def robot_entry(name: str, **extra) -> dict:
    """The scene entry of published robot ``name`` (absolute paths)."""
    urdf, flange, srdf = PUBLISHED[name]
    entry = {"name": name, "urdf": str(urdf), "flange_link": flange, "srdf": str(srdf)}
    return {**entry, **extra}


def table_cell(name: str, **robot_extra) -> dict:
    """A scene: robot ``name`` standing on a table top (z = 0), a small task on it."""
    return {
        "name": f"{name} on a table",
        "camera": {
            "robot": name,
            "horizontal_fov": 0.9,
            "camera_to_flange": {"xyz": [0, 0, CAMERA_OFFSET[name]]},
        },
        "robots": [robot_entry(name, **robot_extra)],
        "obstacles": [
            {
                "name": "table",
                "pose": {"xyz": [0.3, 0.0, -0.025]},
                "box": {"size": [1.6, 1.2, 0.05]},
                "occludes": False,
            }
        ],
        "task": {"frame": {"xyz": [0.5, 0.0, 0.05]}, "box": [0.08, 0.08, 0.06]},
    }
