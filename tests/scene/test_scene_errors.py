"""Bad scene input: each case must raise SceneError naming the file and the field in
one line (no traceback, no raw pydantic dump)."""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import pytest
import yaml

from viewplan.errors import SceneError, ViewplanError
from viewplan.scene import load_scene, scene_from_dict
from viewplan.scene.io import closest_key


def load_error(path: Path) -> SceneError:
    with pytest.raises(SceneError) as info:
        load_scene(path)
    error = info.value
    assert "\n" not in str(error)
    assert "Traceback" not in str(error) and "pydantic" not in str(error)
    return error


def write(path: Path, data: dict) -> Path:
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


# --- the file itself --------------------------------------------------------------------


def test_missing_file(tmp_path):
    path = tmp_path / "nope.yaml"
    error = load_error(path)
    assert (error.file, error.field) == (str(path), None)
    assert "not found" in error.message


def test_directory_instead_of_a_file(tmp_path):
    error = load_error(tmp_path)
    assert (error.file, error.field) == (str(tmp_path), None)
    assert "directory" in error.message


@pytest.mark.parametrize("text", ["", "   \n# only a comment\n"])
def test_empty_file(tmp_path, text):
    path = tmp_path / "empty.yaml"
    path.write_text(text)
    error = load_error(path)
    assert error.file == str(path) and "empty" in error.message


def test_yaml_syntax_error_names_the_line(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("camera:\n  robot: arm\n  horizontal_fov: [1.0\nrobots: []\n")
    error = load_error(path)
    assert error.file == str(path)
    assert "invalid YAML at line 4" in error.message


def test_duplicate_yaml_key_is_an_error_not_silently_the_last(tmp_path):
    path = tmp_path / "dup.yaml"
    path.write_text("camera:\n  robot: arm\n  robot: other\n")
    error = load_error(path)
    assert "duplicate key 'robot'" in error.message and "line 3" in error.message


def test_top_level_not_a_mapping(tmp_path):
    path = tmp_path / "list.yaml"
    path.write_text("- camera\n- robots\n")
    error = load_error(path)
    assert error.file == str(path) and "top level must be a mapping" in error.message


def test_not_utf8(tmp_path):
    path = tmp_path / "binary.yaml"
    path.write_bytes(b"\xff\xfe\x00garbage")
    assert "cannot read file" in load_error(path).message


def test_scene_error_is_a_viewplan_error_and_a_value_error(tmp_path):
    error = load_error(tmp_path / "nope.yaml")
    assert isinstance(error, ViewplanError) and isinstance(error, ValueError)


# --- fields, starting from tests/data/scenes/full.yaml -----------------------------------


def edit(path: str, value) -> Callable[[dict], None]:
    """Set the dotted ``path`` (list indices as digits) to ``value``."""

    def apply(data: dict) -> None:
        *parents, last = path.split(".")
        node = data
        for part in parents:
            node = node[int(part)] if part.isdigit() else node[part]
        node[int(last) if last.isdigit() else last] = value

    return apply


def remove(path: str) -> Callable[[dict], None]:
    def apply(data: dict) -> None:
        *parents, last = path.split(".")
        node = data
        for part in parents:
            node = node[int(part)] if part.isdigit() else node[part]
        del node[last]

    return apply


def rename(path: str, new_key: str) -> Callable[[dict], None]:
    """Move the value at the dotted ``path`` to ``new_key`` in the same mapping."""

    def apply(data: dict) -> None:
        *parents, last = path.split(".")
        node = data
        for part in parents:
            node = node[int(part)] if part.isdigit() else node[part]
        node[new_key] = node.pop(last)

    return apply


ROTATION_X90 = [[1, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]]
CASES = [
    # (id, edit, field named, text in the message)
    ("unknown key", edit("robots.1.colour", "red"), "robots.1.colour", "unknown key 'colour'"),
    ("unknown top key", edit("camras", {}), "camras", "allowed: name, camera"),
    ("missing key", remove("camera.robot"), "camera.robot", "exactly one of robot"),
    ("missing section", remove("task"), "task", "exactly one of task"),
    (
        "string for number",
        edit("robots.0.base.xyz", ["a", 0, 0]),
        "robots.0.base.xyz.0",
        "valid number, got 'a'",
    ),
    (
        "bool for number",
        edit("robots.0.base.xyz", [True, 0, 0]),
        "robots.0.base.xyz.0",
        "valid number",
    ),
    ("number for name", edit("name", 12), "name", "valid string"),
    (
        "xyz with 2 numbers",
        edit("robots.1.base", {"xyz": [1, 2]}),
        "robots.1.base.xyz",
        "3 numbers",
    ),
    ("xyz not a list", edit("obstacles.0.pose.xyz", 5), "obstacles.0.pose.xyz", "must be a list"),
    (
        "matrix 3 rows",
        edit("robots.1.base.matrix", ROTATION_X90[:3]),
        "robots.1.base.matrix",
        "4x4",
    ),
    (
        "matrix short row",
        edit("robots.1.base.matrix", [[1, 0, 0], *ROTATION_X90[1:]]),
        "robots.1.base.matrix",
        "4x4",
    ),
    (
        "non-rotation matrix",
        edit("robots.1.base.matrix", [[2, 0, 0, 0], *ROTATION_X90[1:]]),
        "robots.1.base.matrix",
        "not a rotation",
    ),
    (
        "reflection matrix",
        edit("robots.1.base.matrix", [[-1, 0, 0, 0], *ROTATION_X90[1:]]),
        "robots.1.base.matrix",
        "not a rotation",
    ),
    (
        "matrix bad last row",
        edit("robots.1.base.matrix", [*ROTATION_X90[:3], [0, 0, 1, 1]]),
        "robots.1.base.matrix",
        "last row",
    ),
    ("matrix and xyz", edit("robots.1.base.xyz", [0, 0, 1]), "robots.1.base", "not both"),
    (
        "NaN",
        edit("obstacles.0.pose.xyz", [0, 0, math.nan]),
        "obstacles.0.pose.xyz.2",
        "finite number",
    ),
    (
        "inf",
        edit("camera.lens.focus_distance", math.inf),
        "camera.lens.focus_distance",
        "finite number",
    ),
    ("NaN in a joint", edit("robots.1.joints", [math.nan, 0.0]), "robots.1.joints.0", "finite"),
    ("NaN in a vertex", edit("task.vertices.0", [0, math.nan, 0]), "task.vertices.0.1", "finite"),
    ("unknown model", edit("robots.0.model", "ur5"), "robots.0.model", "known: puma560"),
    (
        "model and urdf",
        edit("robots.0.urdf", "robots/two_link.urdf"),
        "robots.0",
        "exactly one of model or urdf",
    ),
    ("missing urdf", edit("robots.1.urdf", "robots/nope.urdf"), "robots.1.urdf", "not found"),
    ("urdf is a directory", edit("robots.1.urdf", "robots"), "robots.1.urdf", "not a file"),
    (
        "missing mesh",
        edit("obstacles.3.mesh.file", "meshes/nope.stl"),
        "obstacles.3.mesh.file",
        "not found",
    ),
    (
        "garbage mesh",
        edit("obstacles.3.mesh.file", "meshes/garbage.stl"),
        "obstacles.3.mesh.file",
        "no triangles",
    ),
    (
        "unsupported mesh format",
        edit("obstacles.3.mesh.file", "meshes/notes.xyzw"),
        "obstacles.3.mesh.file",
        "cannot be read",
    ),
    (
        "mesh vertices at 1e308",
        edit("obstacles.3.mesh.file", "meshes/huge.stl"),
        "obstacles.3.mesh.file",
        "at most 10000 m",
    ),
    (
        "mesh scaled beyond the coordinate bound",
        edit("obstacles.3.mesh.scale", 1.0e6),
        "obstacles.3.mesh.file",
        "after scale 1e+06",
    ),
    (
        "3 task vertices",
        edit("task.vertices", [[0, 0, 0], [1, 0, 0], [0, 1, 0]]),
        "task.vertices",
        "at least 4",
    ),
    (
        "coplanar task",
        edit("task.vertices", [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]),
        "task.vertices",
        "coplanar",
    ),
    (
        "collinear task",
        edit("task.vertices", [[0, 0, 0], [1, 1, 1], [2, 2, 2], [3, 3, 3]]),
        "task.vertices",
        "collinear",
    ),
    ("box and vertices", edit("task.box", [0.1, 0.1, 0.1]), "task", "exactly one of box"),
    ("camera robot missing", edit("camera.robot", "middle"), "camera.robot", "not one of"),
    ("duplicate robot", edit("robots.1.name", "left"), "robots.1.name", "duplicate name 'left'"),
    (
        "duplicate obstacle",
        edit("obstacles.2.name", "table"),
        "obstacles.2.name",
        "duplicate name 'table'",
    ),
    ("joints vs dof", edit("robots.0.joints", [0.0] * 5), "robots.0.joints", "has 6 joints"),
    (
        "limits vs dof",
        edit("robots.0.joint_limits", [[-1, 1]] * 7),
        "robots.0.joint_limits",
        "has 6 joints",
    ),
    (
        "joints vs urdf limits",
        edit("robots.1.joint_limits", [[-1, 1]] * 3),
        "robots.1.joints",
        "has 3 joints",
    ),
    (
        "home outside limits",
        edit("robots.0.home.1", 1.0),
        "robots.0.home.1",
        "outside the joint limits [-3.9, 0.7]",
    ),
    (
        "limit low > high",
        edit("robots.0.joint_limits.0", [2.8, -2.8]),
        "robots.0.joint_limits.0",
        "low < high",
    ),
    (
        "limit with 3 numbers",
        edit("robots.0.joint_limits.2", [0, 1, 2]),
        "robots.0.joint_limits.2",
        "2 numbers",
    ),
    ("zero plane normal", edit("workspace.0.normal", [0, 0, 0]), "workspace.0.normal", "nonzero"),
    (
        "zero view direction",
        edit("task.view.direction", [0, 0, 0]),
        "task.view.direction",
        "nonzero",
    ),
    (
        "distance low > high",
        edit("task.view.distance", [1.0, 0.5]),
        "task.view.distance",
        "low < high",
    ),
    (
        "distance near == far",
        edit("task.view.distance", [0.8, 0.8]),
        "task.view.distance",
        "low < high, got [0.8, 0.8]",
    ),
    (
        "fill above 1",
        edit("task.view.fill", [0.1, 1.5]),
        "task.view.fill.1",
        "less than or equal to 1",
    ),
    ("fill low > high", edit("task.view.fill", [0.5, 0.1]), "task.view.fill", "low <= high"),
    ("cone above pi", edit("task.view.cone", 4.0), "task.view.cone", "less than or equal"),
    ("unknown task type", edit("task.type", "painting"), "task.type", "'monitoring'"),
    (
        "negative box size",
        edit("obstacles.0.box.size", [-1, 1, 1]),
        "obstacles.0.box.size.0",
        "greater than or equal to 0.000001",
    ),
    ("two shapes", edit("obstacles.1.sphere", {"radius": 0.1}), "obstacles.1", "exactly one shape"),
    ("coincident task", edit("task.vertices", [[1, 1, 1]] * 5), "task.vertices", "coincident"),
    ("section not a mapping", edit("camera", 5), "camera", "must be a mapping"),
    ("robots not a list", edit("robots", {"name": "a"}), "robots", "must be a list"),
    ("no robots", edit("robots", []), "camera.robot", "is not one of []"),
    (
        "intrinsics and fov",
        edit("camera.horizontal_fov", 1.0),
        "camera",
        "exactly one of intrinsics or horizontal_fov",
    ),
    (
        "principal point outside",
        edit("camera.intrinsics.cx", 900.0),
        "camera.intrinsics.cx",
        "outside image width 800",
    ),
    (
        "focus inside the lens",
        edit("camera.lens.focus_distance", 0.01),
        "camera.lens.focus_distance",
        "must exceed the focal length",
    ),
    (
        "image size zero",
        edit("camera.image_size", [0, 480]),
        "camera.image_size.0",
        "greater than 0",
    ),
    (
        "unknown test weight",
        edit("evaluator.weights.speed", 1.0),
        "evaluator.weights.speed",
        "unknown view test 'speed'",
    ),
    (
        "negative weight",
        edit("evaluator.weights.clutter", -1.0),
        "evaluator.weights.clutter",
        "greater than or equal to 0",
    ),
    (
        "the old camera mounting key",
        rename("camera.camera_to_flange", "flange_to_camera"),
        "camera.flange_to_camera",
        "unknown key 'flange_to_camera'; did you mean 'camera_to_flange'?",
    ),
    ("misspelt search key", edit("search.max_eval", 9), "search.max_eval", "'max_evals'?"),
    ("zero budget", edit("search.max_evals", 0), "search.max_evals", "greater than or equal to 1"),
    ("fractional budget", edit("search.max_evals", 2.5), "search.max_evals", "valid integer"),
    ("budget as text", edit("search.max_evals", "many"), "search.max_evals", "valid integer"),
    ("boolean seed", edit("search.seed", True), "search.seed", "valid integer"),
    ("negative seed", edit("search.seed", -1), "search.seed", "greater than or equal to 0"),
    ("empty method", edit("search.method", ""), "search.method", "at least 1 character"),
    ("method not a name", edit("search.method", 3), "search.method", "valid string"),
    ("zero margin", edit("search.distance_margin", 0), "search.distance_margin", "greater than 0"),
    (
        "rotation above pi",
        edit("search.max_rotation", 4.0),
        "search.max_rotation",
        "less than or equal",
    ),
    ("empty bounds", edit("search.bounds", []), "search.bounds", "at least 1"),
    (
        "bound low > high",
        edit("search.bounds", [[0, 1], [1, 0], [0, 1]]),
        "search.bounds.1",
        "low < high",
    ),
    (
        "bound with 3 numbers",
        edit("search.bounds", [[0, 1, 2]]),
        "search.bounds.0",
        "2 numbers",
    ),
    ("NaN bound", edit("search.bounds", [[0, math.nan]]), "search.bounds.0.1", "finite number"),
]


#: One triangle with a vertex at 1e308 m: finite, but it overflows fcl and Qhull natively.
HUGE_STL = """solid huge
facet normal 0 0 1
outer loop
vertex 0 0 0
vertex 1e308 0 0
vertex 0 1 0
endloop
endfacet
endsolid huge
"""


@pytest.mark.parametrize(
    ("apply", "field", "text"), [c[1:] for c in CASES], ids=[c[0] for c in CASES]
)
def test_bad_field_names_file_and_field(scene_dir, full_data, apply, field, text):
    (scene_dir / "meshes" / "garbage.stl").write_bytes(b"solid nothing here\n")
    (scene_dir / "meshes" / "notes.xyzw").write_text("not a mesh\n")
    (scene_dir / "meshes" / "huge.stl").write_text(HUGE_STL)
    apply(full_data)
    path = write(scene_dir / "bad.yaml", full_data)
    error = load_error(path)
    assert error.file == str(path)
    assert error.field == field
    assert text in error.message
    assert str(error) == f"{path}: {field}: {error.message}"


def test_more_errors_are_counted_not_dumped(scene_dir, full_data):
    full_data["name"] = 3
    full_data["camera"]["min_resolution"] = "high"
    full_data["robots"][0]["colour"] = "red"
    error = load_error(write(scene_dir / "bad.yaml", full_data))
    assert error.field == "name"
    assert error.message.endswith("(and 2 more)")


def test_in_memory_scene_errors_have_no_file(full_data):
    full_data["camera"]["robot"] = "middle"
    with pytest.raises(SceneError) as info:
        scene_from_dict(full_data)
    assert info.value.file is None and info.value.field == "camera.robot"
    assert str(info.value).startswith("camera.robot: ")


def test_in_memory_top_level_not_a_mapping():
    with pytest.raises(SceneError, match="top level must be a mapping"):
        scene_from_dict([1, 2], source="x.yaml")


@pytest.mark.parametrize(
    ("key", "allowed", "expected"),
    [
        ("flange_to_camera", ["robot", "camera_to_flange", "body"], "camera_to_flange"),
        ("camras", ["name", "camera", "robots"], "camera"),
        ("max_eval", ["method", "max_evals", "seed"], "max_evals"),
        ("Max_Rotation", ["max_rotation", "bounds"], "max_rotation"),
        ("colour", ["name", "model", "urdf"], None),
        ("anything", [], None),
    ],
)
def test_unknown_keys_get_the_closest_allowed_key(key, allowed, expected):
    assert closest_key(key, allowed) == expected


def test_an_unknown_key_without_a_close_match_lists_the_allowed_keys_only(scene_dir, full_data):
    full_data["search"]["colour"] = "red"
    error = load_error(write(scene_dir / "bad.yaml", full_data))
    assert error.message == (
        "unknown key 'colour' (allowed: space, method, max_evals, seed, bounds, "
        "distance_margin, max_rotation)"
    )
