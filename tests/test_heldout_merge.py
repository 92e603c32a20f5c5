"""benchmarks/heldout.py --merge: raw files split by functions or by methods combine into
one table; overlapping, mismatched or incomplete files are refused with one line."""

from __future__ import annotations

import importlib.util
import pickle
import sys
from pathlib import Path

import numpy as np
import pytest

_path = Path(__file__).parents[1] / "benchmarks" / "heldout.py"
_spec = importlib.util.spec_from_file_location("heldout_bench", _path)
heldout = sys.modules["heldout_bench"] = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(heldout)

REGION, RANDOM = "region only (probabilistic, polish=False)", "random"


def _raw(tmp_path: Path, name: str, cells: dict, seeds: int = 2, budget: int = 50) -> Path:
    """A --raw file holding ``cells`` {method: {function: value}} (every run the same
    counts: to 1 %, to 0.01 %, spent, CPU seconds)."""
    rows = {
        method: {
            f: np.tile([value, value + 1.0, value + 1.0, 0.01], (seeds, 1))
            for f, value in per_function.items()
        }  # fmt: skip
        for method, per_function in cells.items()
    }
    path = tmp_path / name
    saved = {"rows": rows, "argv": ["--methods", *cells], "seeds": seeds, "budget": budget}
    path.write_bytes(pickle.dumps(saved))
    return path


def test_files_split_by_method_merge_into_one_table(tmp_path):
    a = _raw(tmp_path, "a.pkl", {REGION: {"booth": 10.0, "matyas": 30.0}})
    b = _raw(tmp_path, "b.pkl", {RANDOM: {"booth": 20.0, "matyas": 5.0}})
    out = tmp_path / "table.md"
    heldout.main(["--merge", str(a), str(b), "--out", str(out)])
    text = out.read_text()
    assert "Merged from 2 --raw files" in text
    assert "disjoint subsets (all methods of a function" not in text
    # fewest to 1 %: region on booth (10 < 20), random on matyas (5 < 30)
    assert "| booth | 2 | **10** | 20 |" in text
    assert "| matyas | 2 | 30 | **5** |" in text


def test_a_cell_in_two_files_is_refused(tmp_path):
    a = _raw(tmp_path, "a.pkl", {REGION: {"booth": 10.0}})
    b = _raw(tmp_path, "b.pkl", {REGION: {"booth": 12.0}})
    with pytest.raises(SystemExit, match="booth is in more than one file"):
        heldout.main(["--merge", str(a), str(b), "--out", str(tmp_path / "t.md")])


def test_files_of_different_budgets_are_refused(tmp_path):
    a = _raw(tmp_path, "a.pkl", {REGION: {"booth": 10.0}}, budget=50)
    b = _raw(tmp_path, "b.pkl", {RANDOM: {"booth": 12.0}}, budget=100)
    with pytest.raises(SystemExit, match=r"\(seeds, budget\) differ"):
        heldout.main(["--merge", str(a), str(b), "--out", str(tmp_path / "t.md")])


def test_methods_covering_different_functions_are_refused(tmp_path):
    a = _raw(tmp_path, "a.pkl", {REGION: {"booth": 10.0, "matyas": 3.0}})
    b = _raw(tmp_path, "b.pkl", {RANDOM: {"booth": 12.0}})
    with pytest.raises(SystemExit, match="random lacks matyas"):
        heldout.main(["--merge", str(a), str(b), "--out", str(tmp_path / "t.md")])


@pytest.mark.parametrize("content", [b"not a pickle", pickle.dumps({"rows": {}}), b""])
def test_a_file_that_is_not_a_raw_file_is_refused(tmp_path, content):
    bad = tmp_path / "bad.pkl"
    bad.write_bytes(content)
    with pytest.raises(SystemExit, match="not a --raw file"):
        heldout.main(["--merge", str(bad), "--out", str(tmp_path / "t.md")])
