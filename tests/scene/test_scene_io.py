from __future__ import annotations

from importlib.resources import files
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import SCENES
from hypothesis import given, settings
from hypothesis import strategies as st

import viewplan
from viewplan.geometry.transforms import rpy_to_matrix
from viewplan.scene import demo_scene, dump_scene, load_scene, scene_from_dict, scene_schema
from viewplan.scene.model import Pose


@pytest.mark.parametrize("name", ["minimal.yaml", "full.yaml"])
def test_dump_then_load_gives_the_same_scene(name):
    scene = load_scene(SCENES / name)
    text = dump_scene(scene)
    assert scene_from_dict(yaml.safe_load(text), source=scene.source) == scene


def test_dumped_file_loads_equal_next_to_its_meshes(scene_dir):
    scene = load_scene(scene_dir / "full.yaml")
    copy = scene_dir / "copy.yaml"
    copy.write_text(dump_scene(scene))
    assert load_scene(copy) == scene.with_source(copy)


def test_dump_omits_defaults():
    data = yaml.safe_load(dump_scene(load_scene(SCENES / "minimal.yaml")))
    assert data == yaml.safe_load((SCENES / "minimal.yaml").read_text())


def test_relative_paths_resolve_against_the_scene_file_not_the_cwd(scene_dir, monkeypatch):
    monkeypatch.chdir(scene_dir.parent)
    scene = load_scene(Path("scenes") / "full.yaml")
    monkeypatch.chdir("/")
    path = scene.resolve_path("meshes/wedge.stl")
    assert path.is_file()
    assert path.resolve() == (scene_dir / "meshes" / "wedge.stl").resolve()


def test_resolve_path_keeps_absolute_paths_and_accepts_a_directory_source(scene_dir):
    scene = load_scene(scene_dir / "minimal.yaml")
    assert scene.source == scene_dir / "minimal.yaml"
    absolute = scene_dir / "robots" / "two_link.urdf"
    assert scene.resolve_path(str(absolute)) == absolute
    in_dir = scene.with_source(scene_dir / "meshes")
    assert in_dir.resolve_path("wedge.stl") == scene_dir / "meshes" / "wedge.stl"


def test_scene_without_source_resolves_against_the_cwd(full_data, scene_dir, monkeypatch):
    monkeypatch.chdir(scene_dir)
    scene = scene_from_dict(full_data)
    assert scene.source is None
    assert scene.resolve_path("meshes/wedge.stl") == Path("meshes/wedge.stl")


def test_package_level_load_scene_is_the_same_loader():
    assert viewplan.load_scene(SCENES / "full.yaml") == load_scene(SCENES / "full.yaml")


def test_demo_scene_resolves_against_the_builtin_directory():
    assert files("viewplan.scene").joinpath("builtin/demo.yaml").is_file()
    scene = demo_scene()
    assert scene.source.parent.name == "builtin"
    assert scene.resolve_path("x.stl").parent == scene.source.parent


def test_loaded_values_and_conventions():
    scene = load_scene(SCENES / "full.yaml")
    assert scene.camera_robot().name == "left"
    assert scene.robots[0].dof == 6
    assert scene.robots[1].dof is None  # URDF without joint_limits: known once loaded
    base2world = scene.robots[1].base.matrix()
    np.testing.assert_allclose(base2world @ [1.0, 0.0, 0.0, 1.0], [0.6, 1.0, 0.0, 1.0])
    k = scene.camera.matrix()
    np.testing.assert_allclose(k, [[900, 0, 400], [0, 905, 300], [0, 0, 1]])


def test_horizontal_fov_gives_the_pinhole_focal_length():
    scene = load_scene(SCENES / "minimal.yaml")
    # 640 px wide, 1 rad horizontal field of view: f = 320 / tan(0.5)
    np.testing.assert_allclose(scene.camera.matrix()[0, 0], 320.0 / np.tan(0.5))


def test_pose_rpy_and_matrix_agree_and_typed_in_rotations_become_exact():
    rpy = (0.1, -0.4, 2.0)
    child2parent = Pose(xyz=(1, 2, 3), rpy=rpy).matrix()
    rounded = np.round(child2parent, 5)  # what a user types: 5 decimals
    from_matrix = Pose(matrix=rounded.tolist()).matrix()
    rotation = from_matrix[:3, :3]
    np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(from_matrix, child2parent, atol=2e-5)
    np.testing.assert_allclose(child2parent[:3, :3], rpy_to_matrix(rpy))


def test_numpy_arrays_are_accepted_in_python(full_data):
    full_data["task"]["vertices"] = np.array(full_data["task"]["vertices"])
    full_data["robots"][1]["base"] = {"matrix": np.eye(4)}
    scene = scene_from_dict(full_data, source=SCENES / "full.yaml")
    assert scene.task.vertices[4] == (0.0, 0.0, 0.08)


def test_schema_describes_the_scene_and_accepts_the_fixtures():
    schema = scene_schema()
    assert schema["title"] == "viewplan scene"
    assert schema["type"] == "object"
    assert schema["additionalProperties"] is False
    assert {"camera", "robots", "task", "obstacles", "workspace", "evaluator", "search"} <= set(
        schema["properties"]
    )
    assert set(schema["required"]) == {"camera"}  # task or tasks, robot or mount: validators
    search = schema["$defs"]["SearchSettings"]
    assert list(search["properties"]) == [
        "space",
        "method",
        "max_evals",
        "seed",
        "bounds",
        "distance_margin",
        "max_rotation",
    ]
    assert search["additionalProperties"] is False and "required" not in search
    jsonschema = pytest.importorskip("jsonschema")
    validator = jsonschema.Draft202012Validator(schema)
    validator.check_schema(schema)
    for name in ("minimal.yaml", "full.yaml"):
        validator.validate(yaml.safe_load((SCENES / name).read_text()))
    minimal = yaml.safe_load((SCENES / "minimal.yaml").read_text())
    assert not validator.is_valid(minimal | {"colour": "red"})
    for bad_search in ({"max_evals": 0}, {"seed": -1}, {"bounds": [[0, 1, 2]]}, {"budget": 9}):
        assert not validator.is_valid(minimal | {"search": bad_search}), bad_search
    assert validator.is_valid(minimal | {"search": {"bounds": [[0, 1], [0, 1], [0, 1]]}})


def test_search_section_values_load_and_default_to_unset():
    search = load_scene(SCENES / "full.yaml").search
    assert (search.space, search.method, search.max_evals, search.seed) == (
        "pose",
        "probabilistic",
        400,
        7,
    )
    assert (search.distance_margin, search.max_rotation, search.bounds) == (1.5, 0.2, None)
    unset = load_scene(SCENES / "minimal.yaml").search
    assert all(value is None for value in unset.model_dump().values())


finite = st.floats(-1e4, 1e4, allow_nan=False, allow_subnormal=True)  # MAX_COORDINATE
positive = st.floats(1e-6, 1e3)  # MIN_SIZE (1 um) and up


@settings(max_examples=40, deadline=None)
@given(
    xyz=st.tuples(finite, finite, finite),
    rpy=st.tuples(finite, finite, finite),
    size=st.tuples(positive, positive, positive),
    task_type=st.sampled_from(["inspection", "location", "servoing", "monitoring"]),
    fov=st.floats(1e-3, 3.14),
    joints=st.lists(finite, min_size=6, max_size=6),
)
def test_random_scenes_survive_the_yaml_round_trip_exactly(xyz, rpy, size, task_type, fov, joints):
    data = {
        "camera": {"robot": "arm", "horizontal_fov": fov, "camera_to_flange": {"rpy": rpy}},
        "robots": [{"name": "arm", "model": "puma560", "base": {"xyz": xyz}, "joints": joints}],
        "obstacles": [{"name": "block", "pose": {"xyz": xyz, "rpy": rpy}, "box": {"size": size}}],
        "task": {"type": task_type, "box": size, "frame": {"xyz": xyz, "rpy": rpy}},
    }
    scene = scene_from_dict(data)
    assert scene_from_dict(yaml.safe_load(dump_scene(scene))) == scene
