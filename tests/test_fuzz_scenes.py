"""Seeded scene fuzzer: mutants of every example scene and the demo, run in-process
through the console entry (``viewplan plan - --max-evals 1``), must end with exit 0,
2 or 3 (no feasible view), and exit 2 with exactly one stderr line naming the field --
never a traceback, a signal or a hang (issue 13)."""

from __future__ import annotations

import copy
import io
import math
import sys
from importlib.resources import files
from pathlib import Path

import numpy as np
import pytest
import yaml

from viewplan.entry import main

ROOT = Path(__file__).resolve().parent.parent
BASES = sorted((ROOT / "examples").glob("*.yaml"))
DEMO = Path(str(files("viewplan.scene").joinpath("builtin/demo.yaml")))
MUTANTS_PER_BASE = 300 // (len(BASES) + 1) + 1
NUMBERS = [math.nan, math.inf, -math.inf, 1e308, -1e308, 0, 0.0, -1, -1.5, 1e-12, 1e9]
GARBAGE = ["", "x", "\x00\x01", "1.0", True, None, [], {}, [[1, 2], [3]], {"a": {"b": 1}}]


def _paths(data, prefix=()):
    """Every (path, value) in nested mappings/lists."""
    yield prefix, data
    if isinstance(data, dict):
        for key, value in data.items():
            yield from _paths(value, (*prefix, key))
    elif isinstance(data, list):
        for index, value in enumerate(data):
            yield from _paths(value, (*prefix, index))


def _set(data, path, value):
    target = data
    for part in path[:-1]:
        target = target[part]
    target[path[-1]] = value


def _delete(data, path):
    target = data
    for part in path[:-1]:
        target = target[part]
    del target[path[-1]]


DEEP = "deep-nesting-goes-here"


def mutate(data, rng: np.random.Generator):
    """One random mutation of a copy of ``data`` (a parsed scene)."""
    data = copy.deepcopy(data)
    paths = [path for path, _ in _paths(data) if path]
    numeric = [p for p, v in _paths(data) if p and isinstance(v, (int, float))]
    kind = rng.integers(6)
    if kind == 0 or not numeric:  # delete a key or item
        path = paths[rng.integers(len(paths))]
        _delete(data, path)
    elif kind in (1, 2):  # a bad number in a numeric field
        _set(data, numeric[rng.integers(len(numeric))], NUMBERS[rng.integers(len(NUMBERS))])
    elif kind == 3:  # a wrong type or garbage anywhere
        value = GARBAGE[rng.integers(len(GARBAGE))]
        _set(data, paths[rng.integers(len(paths))], copy.deepcopy(value))
    elif kind == 4:  # wrong shape: a list one longer, one shorter, or a scalar
        lists = [p for p, v in _paths(data) if p and isinstance(v, list) and v]
        path = lists[rng.integers(len(lists))] if lists else paths[0]
        value = copy.deepcopy(_get(data, path))
        choice = rng.integers(3)
        new = value + value[:1] if choice == 0 else value[:-1] if choice == 1 else 1.0
        _set(data, path, new)
    else:  # deep nesting, under a known key or a new one
        key = ("task", "zz_unknown", "obstacles")[rng.integers(3)]
        data[key] = DEEP
    return data


def _get(data, path):
    for part in path:
        data = data[part]
    return data


def run_cli(monkeypatch, capsys, text: str, folder: Path):
    monkeypatch.chdir(folder)  # relative URDF / mesh paths resolve from the scene's folder
    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(text.encode())))
    status = main(["plan", "-", "--max-evals", "1", "--quiet"])
    captured = capsys.readouterr()
    return status, captured.err


@pytest.mark.parametrize("base", [*BASES, DEMO], ids=lambda path: path.stem)
def test_mutants_end_in_one_line_or_success(base, monkeypatch, capsys):
    original = yaml.safe_load(base.read_text())
    rng = np.random.default_rng(sum(base.stem.encode()))  # seeded per base scene
    failures = []
    for index in range(MUTANTS_PER_BASE):
        mutant = mutate(original, rng)
        text = yaml.safe_dump(mutant, sort_keys=False)
        levels = int(rng.integers(20, 3000))
        text = text.replace(DEEP, "[" * levels + "1" + "]" * levels)
        status, err = run_cli(monkeypatch, capsys, text, base.parent)
        lines = err.splitlines()
        # 3: planned, but no feasible view (cli.EXIT_INFEASIBLE, a documented result).
        ok = status in (0, 2, 3) and "Traceback" not in err
        ok = ok and (
            len(lines) == 1 if status == 2 else all(x.startswith("viewplan") for x in lines)
        )
        if not ok:
            failures.append((index, status, err[-300:]))
    assert not failures, failures[:3]
