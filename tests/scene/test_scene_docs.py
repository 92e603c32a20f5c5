"""docs/scene-format.md stays in step with the model."""

from __future__ import annotations

import re
from pathlib import Path

import yaml
from conftest import SCENES
from pydantic import BaseModel

from viewplan.evaluation.registry import CASCADE
from viewplan.scene import load_scene, scene_from_dict
from viewplan.scene import model as scene_model
from viewplan.scene.presets import PRESETS

DOC = (Path(__file__).resolve().parents[2] / "docs" / "scene-format.md").read_text()


def yaml_blocks() -> list[str]:
    return re.findall(r"```yaml\n(.*?)```", DOC, flags=re.DOTALL)


def test_every_model_field_is_documented():
    models = [
        value
        for value in vars(scene_model).values()
        if isinstance(value, type) and issubclass(value, BaseModel) and value is not BaseModel
    ]
    missing = [
        f"{model.__name__}.{field.alias or name}"
        for model in models
        for name, field in model.model_fields.items()
        if f"`{field.alias or name}`" not in DOC
    ]
    assert not missing


def test_every_test_name_and_task_type_is_documented():
    for name in (*CASCADE, *PRESETS):
        assert f"`{name}`" in DOC
    listed = DOC.split("The test names, in evaluation order:")[1].split("(declared")[0]
    assert re.findall(r"`(\w+)`", listed) == list(CASCADE)


def test_the_annotated_example_loads_next_to_the_fixture_files():
    example = next(block for block in yaml_blocks() if "fixture-workcell" in block)
    scene = scene_from_dict(yaml.safe_load(example), source=SCENES / "full.yaml")
    full = load_scene(SCENES / "full.yaml")
    # the doc is the fixture condensed: the same scene except the interior task vertex
    assert scene.model_copy(update={"task": full.task}) == full
    assert len(scene.task.vertices) == len(full.task.vertices) - 1


def test_the_minimal_example_is_the_minimal_fixture():
    minimal = scene_from_dict(yaml.safe_load(yaml_blocks()[0]), source=SCENES / "minimal.yaml")
    assert minimal == load_scene(SCENES / "minimal.yaml")
