"""One-line errors (exit 2) for bad or hostile robot description files."""

from __future__ import annotations

import shutil

import pytest
import yaml
from tests.robots.published import PUBLISHED, table_cell

from viewplan.cli import main
from viewplan.errors import SceneError
from viewplan.evaluation.evaluator import Evaluator
from viewplan.robots.urdf import UrdfRobot
from viewplan.scene.io import scene_from_dict

TWO_LINKS = '<link name="a"/><link name="b"/>'
REVOLUTE = (
    '<joint name="j1" type="revolute"><parent link="a"/><child link="b"/>'
    '<axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint>'
)
HOSTILE = {
    "empty": ("", "URDF file is empty"),
    "truncated": (f'<robot name="r">{TWO_LINKS}<joint name="j1" type="revolute">', "well-formed"),
    "cyclic": (
        f'<robot name="r">{TWO_LINKS}{REVOLUTE}'
        '<joint name="j2" type="revolute"><parent link="b"/><child link="a"/>'
        '<axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint></robot>',
        "do not form one tree",
    ),
    "undefined entity": ('<robot name="&undefined;"><link name="a"/></robot>', "well-formed"),
    "entity definition": (
        '<!DOCTYPE robot [<!ENTITY x "xxxxxxxx">]><robot name="&x;"><link name="a"/></robot>',
        "DOCTYPE",
    ),
    "bad box size": (
        f'<robot name="r"><link name="a"><collision><geometry><box size="-1 0 nan"/>'
        f'</geometry></collision></link><link name="b"/>{REVOLUTE}</robot>',
        "box size must be finite and positive",
    ),
    "infinite joint origin": (
        f'<robot name="r">{TWO_LINKS}<joint name="j1" type="revolute"><origin xyz="inf 0 0"/>'
        '<parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="-1" upper="1"/>'
        "</joint></robot>",
        "origin must be finite",
    ),
    "undefined link": (
        f'<robot name="r">{TWO_LINKS}<joint name="j1" type="revolute"><parent link="a"/>'
        '<child link="c"/><axis xyz="0 0 1"/><limit lower="-1" upper="1"/></joint></robot>',
        "undefined link 'c'",
    ),
    "no movable joint": (
        f'<robot name="r">{TWO_LINKS}<joint name="j1" type="fixed"><parent link="a"/>'
        '<child link="b"/></joint></robot>',
        "no movable joint",
    ),
    "not a robot": ("<scene/>", "not <robot>"),
}


@pytest.mark.parametrize("case", sorted(HOSTILE))
def test_a_bad_urdf_is_one_scene_error_line_naming_the_file(tmp_path, case):
    text, expected = HOSTILE[case]
    path = tmp_path / "robot.urdf"
    path.write_text(text)
    with pytest.raises(SceneError) as caught:
        UrdfRobot(path, n_seeds=1)
    message = str(caught.value)
    assert expected in message and "\n" not in message
    assert caught.value.file == str(path)


def test_a_collision_mesh_beyond_the_coordinate_bound_is_one_line(tmp_path):
    # A vertex at 1e308 m is finite but overflows fcl natively (a crash, not an error).
    (tmp_path / "huge.stl").write_text(
        "solid huge\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1e308 0 0\n"
        "vertex 0 1 0\nendloop\nendfacet\nendsolid huge\n"
    )
    path = tmp_path / "robot.urdf"
    path.write_text(
        '<robot name="r"><link name="a"/><link name="b"><collision><geometry>'
        f'<mesh filename="huge.stl"/></geometry></collision></link>{REVOLUTE}</robot>'
    )
    with pytest.raises(SceneError) as caught:
        UrdfRobot(path, n_seeds=1)
    assert "at most 10000 m" in str(caught.value) and "\n" not in str(caught.value)
    assert caught.value.file == str(path)


def write_scene(tmp_path, scene: dict):
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(scene))
    return path


def evaluate_exit(path, capsys) -> tuple[int, str]:
    status = main(["evaluate", str(path), "--camera", "0.6", "0.3", "0.6"])
    return status, capsys.readouterr().err


def test_missing_flange_link_exits_2_listing_the_chain(tmp_path, capsys):
    scene = table_cell("ur5", flange_link="camera_link")
    status, err = evaluate_exit(write_scene(tmp_path, scene), capsys)
    assert status == 2 and err.count("\n") == 1
    assert "flange_link 'camera_link' is not a link" in err and "wrist_3_link, flange, tool0" in err


def test_srdf_naming_unknown_links_exits_2(tmp_path, capsys):
    srdf = tmp_path / "bad.srdf"
    srdf.write_text(
        '<robot name="ur5"><disable_collisions link1="base_link" link2="gripper"/></robot>'
    )
    status, err = evaluate_exit(write_scene(tmp_path, table_cell("ur5", srdf=str(srdf))), capsys)
    assert status == 2 and err.count("\n") == 1
    assert str(srdf) in err and "'gripper'" in err


def test_urdf_without_movable_joint_exits_2(tmp_path, capsys):
    urdf = tmp_path / "still.urdf"
    urdf.write_text(HOSTILE["no movable joint"][0])
    scene = table_cell("ur5")
    scene["robots"][0] = {"name": "ur5", "urdf": str(urdf)}
    status, err = evaluate_exit(write_scene(tmp_path, scene), capsys)
    assert status == 2 and err.count("\n") == 1 and "no movable joint" in err


def copied_ur5(tmp_path):
    """The UR5 URDF alone in a folder with no package above it."""
    urdf = tmp_path / "alone" / "ur5.urdf"
    urdf.parent.mkdir()
    shutil.copy(PUBLISHED["ur5"][0], urdf)
    return urdf


def test_unresolvable_package_uri_exits_2_naming_urdf_and_uri(tmp_path, capsys, monkeypatch):
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    urdf = copied_ur5(tmp_path)
    scene = table_cell("ur5")
    scene["robots"][0] = {"name": "ur5", "urdf": str(urdf), "flange_link": "tool0"}
    status, err = evaluate_exit(write_scene(tmp_path, scene), capsys)
    assert status == 2 and err.count("\n") == 1
    uri = "package://ur_description/meshes/ur5/collision/base.stl"
    assert str(urdf) in err and repr(uri) in err


@pytest.mark.parametrize("how", ["package_dirs", "ROS_PACKAGE_PATH"])
def test_package_uris_resolve_through_package_dirs_and_ros_package_path(tmp_path, monkeypatch, how):
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    urdf = copied_ur5(tmp_path)
    packages = PUBLISHED["ur5"][0].parents[2]  # the folder holding ur_description
    if how == "ROS_PACKAGE_PATH":
        monkeypatch.setenv("ROS_PACKAGE_PATH", str(packages))
        robot = UrdfRobot(urdf, flange_link="tool0")
    else:
        robot = UrdfRobot(urdf, flange_link="tool0", package_dirs=[packages / "ur_description"])
    assert sum(shape.kind == "mesh" for shape in robot.shapes) == 7


def test_allowed_collisions_with_an_unknown_name_is_a_scene_error():
    scene = table_cell("ur5")
    scene["allowed_collisions"] = [["ur5.wrist_3_link", "camera bodyy"]]
    with pytest.raises(SceneError, match="'camera bodyy' is not a moving shape") as caught:
        Evaluator(scene_from_dict(scene))
    assert caught.value.field == "allowed_collisions.0"


def test_allowed_collisions_removes_the_pair_from_the_self_checks():
    scene = table_cell("ur5")
    checked = Evaluator(scene_from_dict(scene)).workcell
    names = checked.moving_names
    pair = next(
        (names[i], names[j]) for i, j in checked.collision_world.self_pairs if "camera" in names[j]
    )
    scene["allowed_collisions"] = [list(pair)]
    allowed = Evaluator(scene_from_dict(scene)).workcell
    remaining = {(names[i], names[j]) for i, j in allowed.collision_world.self_pairs}
    assert pair not in remaining
    assert len(remaining) == len(checked.collision_world.self_pairs) - 1
