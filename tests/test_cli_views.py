"""`viewplan plan --views / --coverage` and several tasks on the command line."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from viewplan.cli import main

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_views_writes_a_result_and_one_picture_per_view(tmp_path, capsys):
    out = tmp_path / "out"
    scene = str(EXAMPLES / "multi_task.yaml")
    assert (
        main(["plan", scene, "--views", "2", "--max-evals", "20", "--quiet", "--out", str(out)])
        == 0
    )
    text = capsys.readouterr().out
    assert "view 1:" in text and "view 2:" in text and "served by" in text
    assert sorted(p.name for p in out.iterdir()) == ["result.json", "view1.png", "view2.png"]
    data = json.loads((out / "result.json").read_text())
    assert len(data["views"]) == 2
    for view in data["views"]:
        assert np.asarray(view["camera_to_world"]).shape == (4, 4)
        assert set(view["tasks"]) == {"peg", "tray_part", "fixture"}


def test_coverage_set_writes_the_coverage_picture(tmp_path, capsys):
    out = tmp_path / "out"
    scene = str(EXAMPLES / "inspection_coverage.yaml")
    argv = ["plan", scene, "--views", "2", "--max-evals", "20", "--quiet", "--json"]
    assert main([*argv, "--out", str(out)]) == 0
    data = json.loads(capsys.readouterr().out)
    coverage = data["tasks"]["channel"]["coverage"]
    assert len(coverage["per_view"]) == 2 and 0 <= coverage["total"] <= 1
    assert (out / "coverage.png").stat().st_size > 0
    # a rerun with one view leaves no stale view2.png behind
    assert (
        main(["plan", scene, "--views", "1", "--max-evals", "10", "--quiet", "--out", str(out)])
        == 0
    )
    assert not (out / "view2.png").exists()


def test_bad_set_requests_fail_in_one_line(capsys):
    scene = str(EXAMPLES / "multi_task.yaml")
    assert main(["plan", scene, "--views", "0"]) == 2
    assert main(["plan", scene, "--coverage", "1.5"]) == 2
    assert main(["plan", scene, "--coverage", "0.9", "--quiet"]) == 2
    errors = capsys.readouterr().err.strip().splitlines()
    assert len(errors) == 3 and "mesh" in errors[-1]


def test_evaluate_picks_one_of_several_tasks(capsys):
    scene = str(EXAMPLES / "multi_task.yaml")
    assert main(["evaluate", scene, "--camera", "-0.2", "-0.5", "0.6", "--task", "fixture"]) == 0
    assert main(["evaluate", scene, "--camera", "-0.2", "-0.5", "0.6", "--task", "nope"]) == 2
    assert "tray_part" in capsys.readouterr().err
