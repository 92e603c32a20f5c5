"""The default flange rule, and a URDF whose root is a literal ``world`` link."""

from __future__ import annotations

import numpy as np
import pytest
from tests.robots.helpers import ARM6_URDF, DATA
from tests.robots.published import PUBLISHED

from viewplan.evaluation.evaluator import Evaluator
from viewplan.planner import plan
from viewplan.robots.urdf import UrdfRobot
from viewplan.scene.io import scene_from_dict


@pytest.mark.parametrize(
    ("name", "flange", "dof"),
    [
        # wrist_3_link carries ee_link (first in the file) and tool0: tool0 is taken.
        ("ur5", "tool0", 6),
        # link7 -> link8 -> panda_hand by fixed joints, then two finger joints (a
        # hand): the flange is the hand, and the finger slide is not a chain joint.
        ("panda", "panda_hand", 7),
        # link_6 -> tool0 (fixed).
        ("irb2400", "tool0", 6),
    ],
)
def test_default_flange_of_the_published_arms(name, flange, dof):
    robot = UrdfRobot(PUBLISHED[name][0])
    assert robot.link_names[-1] == flange
    assert robot.dof == dof


def test_default_flange_follows_a_single_fixed_tool_plate(tmp_path):
    # arm6 ends in tool0; renamed, the plate chain wrist_3_link -> plate is followed
    # (one fixed child), and a bracket hanging beside a camera link stops it.
    text = ARM6_URDF.read_text().replace('"tool0"', '"plate"')
    path = tmp_path / "plate.urdf"
    path.write_text(text)
    assert UrdfRobot(path).link_names[-1] == "plate"
    branch = """
  <link name="bracket"/><link name="lamp"/>
  <joint name="to_bracket" type="fixed"><parent link="plate"/><child link="bracket"/></joint>
  <joint name="to_lamp" type="fixed"><parent link="plate"/><child link="lamp"/></joint>
</robot>"""
    path.write_text(text.replace("</robot>", branch))
    assert UrdfRobot(path).link_names[-1] == "plate"
    assert UrdfRobot(DATA / "slider_tree.urdf").link_names[-1] == "tip"


WORLD_ROOT = """<robot name="arm6">
  <link name="world"/>
  <joint name="world_to_base" type="fixed">
    <parent link="world"/>
    <child link="base_link"/>
    <origin xyz="0 0 -0.005" rpy="0 0 0"/>
  </joint>"""


def test_a_literal_world_root_plans_feasibly_on_a_table(tmp_path):
    # world -> base_link (fixed, 5 mm into the table top), then arm6's chain: the base
    # box (0.24 x 0.24 x 0.04 m from z = 0) overlaps the table, yet it is static with
    # the root and takes part in no collision test.
    path = tmp_path / "world_arm6.urdf"
    path.write_text(ARM6_URDF.read_text().replace('<robot name="arm6">', WORLD_ROOT))
    robot = UrdfRobot(path)
    assert robot.link_names[:2] == ["world", "base_link"] and robot.n_static_links == 2
    cell = {
        "camera": {
            "robot": "arm",
            "horizontal_fov": 0.9,
            "camera_to_flange": {"xyz": [0, 0, 0.05]},
        },
        "robots": [{"name": "arm", "urdf": str(path)}],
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
    result = plan(scene_from_dict(cell), max_evals=60, seed=0)
    assert result.feasible
    evaluator = Evaluator(scene_from_dict(cell))
    assert not any("base_link" in name for name in evaluator.workcell.moving_names)
    rng = np.random.default_rng(0)
    for joints in rng.uniform(robot.joint_limits[:, 0], robot.joint_limits[:, 1], (30, 6)):
        pair = (
            evaluator.evaluate(joints=joints, full=True)
            .details["collision"]
            .get("colliding_pair", ())
        )
        assert not any(name in ("arm.base_link", "arm.world") for name in pair)
