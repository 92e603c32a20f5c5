"""The README's examples run as written."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import yaml

import viewplan
from viewplan.scene.io import scene_from_dict

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()


def _block(language: str, after: str) -> str:
    section = README[README.index(after) :]
    return re.search(rf"```{language}\n(.*?)```", section, re.S).group(1)


def test_the_scene_example_loads_against_the_examples_directory():
    data = yaml.safe_load(_block("yaml", "## Scene files in brief"))
    scene = scene_from_dict(data, source=ROOT / "examples" / "readme.yaml")
    assert [robot.name for robot in scene.robots] == ["left", "right"]
    assert scene.resolve_path(scene.robots[1].urdf).is_file()
    assert scene.resolve_path(scene.obstacles[1].mesh.file).is_file()


def test_the_python_example_plans_the_demo(tmp_path, monkeypatch):
    code = _block("python", "## From Python").replace("max_evals=250", "max_evals=40")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    exec(compile(code, "README.md", "exec"), namespace)
    plan = namespace["plan"]
    assert plan.evaluations == 40
    assert np.isclose(sum(plan.breakdown.values()), plan.badness)
    assert (tmp_path / "result.json").read_text() == plan.to_json()
    assert isinstance(namespace["viewplan"], type(viewplan))
