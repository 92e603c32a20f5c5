from __future__ import annotations

import shutil
from pathlib import Path

import pytest
import yaml

SCENES = Path(__file__).resolve().parents[1] / "data" / "scenes"


@pytest.fixture
def scene_dir(tmp_path: Path) -> Path:
    """A private copy of tests/data/scenes (scenes, meshes, URDF) to write into."""
    target = tmp_path / "scenes"
    shutil.copytree(SCENES, target)
    return target


@pytest.fixture
def full_data() -> dict:
    """tests/data/scenes/full.yaml as a plain mapping."""
    return yaml.safe_load((SCENES / "full.yaml").read_text())
