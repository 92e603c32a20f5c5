"""Every script in benchmarks/ runs end to end on a tiny problem and writes what it
reports: a library change that breaks a benchmark (as e705ffb's new Polish.ask broke
heldout.py's polish-only column, unnoticed until the next re-run) fails here.

Left out: startup_batch.py (whole CLI runs, ~15 s CPU), and the peers that need nlopt
(the ``bench`` extra, not ``dev``) where it is missing."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).parents[1]
HAS_NLOPT = importlib.util.find_spec("nlopt") is not None


def run(script: str, *args: str | Path) -> str:
    """Run ``benchmarks/<script>`` from the repository root; its stdout (it must exit 0)."""
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    done = subprocess.run(
        [sys.executable, str(ROOT / "benchmarks" / script), *map(str, args)],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=600,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr[-3000:]
    return done.stdout


def _rows(text: str, first_cell: str) -> list[list[str]]:
    """The cells of the markdown table rows of ``text`` starting with ``first_cell``."""
    return [
        [cell.strip() for cell in line.strip("|").split("|")]
        for line in text.splitlines()
        if line.startswith(f"| {first_cell} ")
    ]


def test_heldout_runs_every_method_column(tmp_path):
    methods = [
        "region only (probabilistic, polish=False)",
        "polish only (multistart polish from Sobol)",
        "hybrid (probabilistic, defaults)",
        "tree",
        "scipy shgo (simplicial)",
        "scipy dual_annealing",
        "cma fmin2 (IPOP)",
        "random",
    ] + (["nlopt GN_DIRECT_L"] if HAS_NLOPT else [])
    out = tmp_path / "heldout.md"
    run("heldout.py", "--functions", "booth", "--methods", *methods, "--seeds", "2",
        "--budget", "60", "--out", out)  # fmt: skip
    text = out.read_text()
    for method in methods:
        assert len(_rows(text, method)) == 1, method  # its summary row
    booth = _rows(text, "booth")
    assert len(booth) == 3  # to 1 %, to 0.01 %, evaluations spent
    assert all(len(row) == 2 + len(methods) for row in booth)


def test_search_efficiency_runs_drivers_and_peers(tmp_path):
    out = tmp_path / "eff.md"
    run("search_efficiency.py", "--functions", "branin", "--methods", "probabilistic",
        "tree", "random", "--seeds", "1", "--budget", "60", "--out", out)  # fmt: skip
    text = out.read_text()
    assert all(_rows(text, m) for m in ("probabilistic", "tree", "random"))


def test_region_search_runs_on_the_demo(tmp_path):
    out, raw = tmp_path / "region.md", tmp_path / "runs.json"
    methods = ["region", "random"] + (["direct-l"] if HAS_NLOPT else [])
    run("region_search.py", "--scenes", "demo", "--seeds", "1", "--budgets", "15", "30",
        "--methods", *methods, "--out", out, "--raw", raw)  # fmt: skip
    rows = _rows(out.read_text(), "demo")
    assert [row[1] for row in rows] == ["15", "30"]
    assert all(float(row[2]) >= float(rows[1][2]) for row in rows)  # more budget, no worse


def test_batch_loss_runs(tmp_path):
    out = tmp_path / "batch.md"
    run("batch_loss.py", "--functions", "branin", "--seeds", "1", "--budget", "40",
        "--out", out)  # fmt: skip
    assert "branin" in out.read_text().lower()


def test_overhead_runs_every_part(tmp_path):
    out = tmp_path / "overhead.md"
    run("overhead.py", "--dims", "2", "--sizes", "40", "80", "--tree-dims", "2",
        "--tree-sizes", "80", "--memory-size", "60", "--memory-dims", "2",
        "--qhull-cap", "1", "--out", out)  # fmt: skip
    text = out.read_text()
    for method in ("probabilistic", "tree", "random", "viewplan insert", "qhull add_points"):
        assert f"| 2 | {method} |" in text, method


def test_plan_demo_and_spaces_run(tmp_path):
    out = tmp_path / "plan.md"
    run("plan_demo.py", "--seeds", "1", "--max-evals", "20", "--methods", "probabilistic",
        "random", "--out", out)  # fmt: skip
    assert "probabilistic" in out.read_text()
    out, runs = tmp_path / "spaces.md", tmp_path / "spaces.jsonl"
    run("spaces.py", "--scenes", "demo", "--spaces", "upright", "--budgets", "20",
        "--seeds", "1", "--runs", runs, "--out", out)  # fmt: skip
    assert runs.read_text().strip() and "upright" in out.read_text()


def test_evaluator_ik_and_geometry_scripts_print_their_tables():
    assert "/s" in run("evaluator.py", "--demo", "--evaluations", "20", "--batch", "200",
                       "--repeat", "1")  # fmt: skip
    assert len(run("ik_speed.py", "--poses", "5").splitlines()) >= 3
    assert len(run("true_geometry.py", "--poses", "2").splitlines()) >= 3


def test_urdf_arms_and_view_sets_run(tmp_path):
    tables = run("urdf_arms.py", "--evaluations", "5", "--repeat", "1")
    assert "ur5 closed form" in tables and "panda closed form" in tables
    out = tmp_path / "views.md"
    run("view_sets.py", "--views", "2", "--seeds", "1", "--out", out)
    assert len(_rows(out.read_text(), "0")) == 1  # seed 0's row
