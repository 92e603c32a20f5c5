"""Published URDFs (UR5, Franka Panda, ABB IRB 2400) used exactly as shipped."""

from __future__ import annotations

import numpy as np
import pytest
import yourdfpy
from tests.robots.helpers import random_joints
from tests.robots.published import PUBLISHED, table_cell

from viewplan.evaluation.evaluator import Evaluator
from viewplan.planner import plan
from viewplan.robots.urdf import UrdfRobot
from viewplan.scene.io import scene_from_dict


@pytest.fixture(scope="module", params=sorted(PUBLISHED))
def published(request):
    urdf, flange, srdf = PUBLISHED[request.param]
    return request.param, UrdfRobot(urdf, flange_link=flange, srdf=srdf)


def test_forward_kinematics_matches_yourdfpy_on_every_chain_link(published):
    name, robot = published
    urdf = PUBLISHED[name][0]
    reference = yourdfpy.URDF.load(str(urdf), load_meshes=False, load_collision_meshes=False)
    joints = random_joints(robot, 10, np.random.default_rng(1))
    for config, frames in zip(joints, robot.link_frames(joints), strict=True):
        reference.update_cfg(dict(zip(robot.joint_names, config, strict=True)))
        for link_name, link2world in zip(robot.link_names, frames, strict=True):
            expected = reference.get_transform(link_name, robot.link_names[0])
            np.testing.assert_allclose(link2world[:3, 3], expected[:3, 3], atol=1e-5)  # 0.01 mm
            np.testing.assert_allclose(link2world[:3, :3], expected[:3, :3], atol=1e-9)


def test_ur5_fixed_links_at_the_root_are_static_and_tool_links_ride_along():
    robot = UrdfRobot(PUBLISHED["ur5"][0], flange_link="tool0")
    # base_link -> base_link_inertia (fixed) -> shoulder_pan_joint: two static frames.
    assert robot.link_names[:3] == ["base_link", "base_link_inertia", "shoulder_link"]
    assert robot.n_static_links == 2
    assert robot.link_names[-3:] == ["wrist_3_link", "flange", "tool0"]
    by_link = {shape.link_name: shape.link for shape in robot.shapes}
    assert by_link["base_link_inertia"] == 1 and by_link["shoulder_link"] == 2  # base mesh static
    # flange and tool0 are fixed to wrist_3_link: one rigid body.
    assert len(set(robot.link_bodies[-3:])) == 1


def test_panda_fingers_off_the_chain_ride_with_the_hand():
    urdf, _, _ = PUBLISHED["panda"]
    robot = UrdfRobot(urdf, flange_link="panda_link8")
    assert robot.dof == 7 and robot.link_names[-1] == "panda_link8"
    fingers = [s for s in robot.shapes if s.link_name in ("panda_leftfinger", "panda_rightfinger")]
    assert len(fingers) == 2 and {s.link for s in fingers} == {len(robot.link_names) - 1}
    hand = next(s for s in robot.shapes if s.link_name == "panda_hand")
    # panda_hand hangs from link8 by a fixed joint turned -45 deg about z.
    np.testing.assert_allclose(
        hand.shape2link[:3, :3] @ [1.0, 0.0, 0.0], [np.sqrt(0.5), -np.sqrt(0.5), 0.0], atol=1e-9
    )
    # A finger at its joint's value 0 (inside [0, 0.04]) sits 0.0584 m above the hand.
    np.testing.assert_allclose(fingers[0].shape2link[2, 3], 0.0584, atol=1e-9)


@pytest.mark.parametrize("name", sorted(PUBLISHED))
def test_no_adjacent_or_srdf_disabled_pair_is_checked(name):
    evaluator = Evaluator(scene_from_dict(table_cell(name)))
    workcell = evaluator.workcell
    robot = workcell.camera_robot
    names = workcell.moving_names
    links = list(workcell.moving_links)
    for i, j in workcell.collision_world.self_pairs:
        assert abs(robot.link_bodies[links[i]] - robot.link_bodies[links[j]]) > 1
        pair = frozenset(n.split(".", 1)[-1] for n in (names[i], names[j]))
        assert pair not in robot.allowed_pairs


@pytest.mark.parametrize("name", sorted(PUBLISHED))
def test_base_on_the_table_plans_feasibly(name):
    result = plan(scene_from_dict(table_cell(name)), max_evals=60, seed=0)
    assert result.feasible
    joints = np.asarray(result.joints)
    robot = Evaluator(scene_from_dict(table_cell(name))).workcell.camera_robot
    assert robot.within_limits(joints)


def test_a_colliding_pose_names_the_urdf_link_and_the_obstacle():
    scene = table_cell("ur5")
    robot = UrdfRobot(PUBLISHED["ur5"][0], flange_link="tool0")
    joints = np.array([0.0, -1.2, 1.2, -1.5, -1.5, 0.0])
    frames = robot.link_frames(joints)[0]
    elbow = frames[robot.link_names.index("forearm_link")][:3, 3]
    wrist = frames[robot.link_names.index("wrist_1_link")][:3, 3]
    middle = (elbow + wrist) / 2  # on the forearm's axis, away from its joints
    scene["obstacles"].append(
        {"name": "post", "pose": {"xyz": middle.tolist()}, "box": {"size": [0.01, 0.01, 0.6]}}
    )
    evaluation = Evaluator(scene_from_dict(scene)).evaluate(joints=joints, full=True)
    assert not evaluation.feasible
    assert tuple(evaluation.details["collision"]["colliding_pair"]) == ("ur5.forearm_link", "post")
