"""viewplan batch: many scenes or task poses, one row per plan, failures as rows; the
local pool, a Dask LocalCluster and a real `dask scheduler` + `dask worker` pair give the
same plans as serial runs for the same seed."""

from __future__ import annotations

import json
import os
import shutil
import socket
import subprocess
import sys
import time

import pytest

import viewplan
from viewplan.batch import SUMMARY_FIELDS, run_batch, scene_jobs, task_pose_jobs
from viewplan.cli import main
from viewplan.scene.io import dump_scene

OPTIONS = dict(method="sobol", max_evals=8, seed=0)


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    path = tmp_path_factory.mktemp("scenes")
    text = dump_scene(viewplan.demo_scene())
    (path / "a.yaml").write_text(text)
    (path / "b.yaml").write_text(text.replace("xyz: [0.3, -0.2, 0.08]", "xyz: [0.31, -0.2, 0.08]"))
    (path / "broken.yaml").write_text("camera: [unclosed\n")
    return path


@pytest.fixture(scope="module")
def serial(folder):
    """The serial plans of the two good scenes: result.json mappings by name."""
    return {
        name: viewplan.plan(viewplan.load_scene(folder / f"{name}.yaml"), **OPTIONS).to_dict()
        for name in ("a", "b")
    }


def _check(rows, results, serial):
    assert [row["name"] for row in rows] == ["a", "b", "broken"]
    assert all(tuple(row) == SUMMARY_FIELDS for row in rows)
    broken = rows[2]
    assert broken["feasible"] is False and "broken.yaml" in broken["reason"]
    for row in rows[:2]:
        expected = serial[row["name"]]
        assert row["feasible"] == expected["feasible"] and row["reason"] is None
        assert row["badness"] == expected["badness"] and row["evaluations"] == 8
        got = json.loads(results[row["name"]])
        assert got["camera_to_world"] == expected["camera_to_world"]


def _collect():
    results = {}

    def done(row, result):
        if result is not None:
            results[row["name"]] = result

    return results, done


def test_a_local_pool_gives_the_serial_plans_and_reports_a_failing_scene(folder, serial):
    results, done = _collect()
    rows = run_batch(scene_jobs([str(folder)]), OPTIONS, workers=2, on_done=done)
    _check(rows, results, serial)


def test_task_poses_plan_one_scene_per_pose(folder, tmp_path):
    poses = tmp_path / "poses.yaml"
    poses.write_text("- {name: s1, xyz: [0.3, -0.2, 0.08]}\n- {xyz: [0.31, -0.2, 0.08]}\n")
    jobs = task_pose_jobs(viewplan.load_scene(folder / "a.yaml"), str(poses))
    assert [job.name for job in jobs] == ["s1", "pose2"]
    rows = run_batch(jobs, OPTIONS)
    for row, scene in zip(rows, ("a", "b"), strict=True):  # same task frames as a and b
        expected = viewplan.plan(viewplan.load_scene(folder / f"{scene}.yaml"), **OPTIONS)
        assert row["badness"] == expected.badness


def test_a_dask_local_cluster_gives_the_serial_plans(folder, serial):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None
    ) as cluster:
        results, done = _collect()
        rows = run_batch(
            scene_jobs([str(folder)]), OPTIONS, scheduler=cluster.scheduler_address, on_done=done
        )
    _check(rows, results, serial)


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def test_a_real_dask_scheduler_and_worker_give_the_serial_plans(folder, serial, tmp_path):
    if shutil.which("dask") is None:
        pytest.skip("the dask command is not installed")
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env, cwd=tmp_path)
    scheduler = subprocess.Popen(
        [
            "dask",
            "scheduler",
            "--host",
            "127.0.0.1",
            "--port",
            str(port),
            "--dashboard-address",
            ":0",
        ],
        **quiet,
    )
    worker = subprocess.Popen(
        ["dask", "worker", address, "--nworkers", "1", "--nthreads", "1", "--no-dashboard"], **quiet
    )
    try:
        from distributed import Client

        with Client(address, timeout=60) as client:
            client.wait_for_workers(1, timeout=120)
        results, done = _collect()
        rows = run_batch(scene_jobs([str(folder)]), OPTIONS, scheduler=address, on_done=done)
    finally:
        for process in (worker, scheduler):
            process.terminate()
        for process in (worker, scheduler):
            try:
                process.wait(timeout=30)
            except subprocess.TimeoutExpired:
                process.kill()
    _check(rows, results, serial)


def test_the_batch_command_writes_results_and_the_summary(folder, tmp_path, capsys):
    out = tmp_path / "out"
    flags = ["--method", "sobol", "--max-evals", "8", "--workers", "1"]
    assert main(["batch", str(folder), *flags, "--out", str(out), "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert [row["name"] for row in rows] == ["a", "b", "broken"]
    assert sorted(p.name for p in out.iterdir()) == ["a", "b", "summary.csv", "summary.json"]
    assert json.loads((out / "summary.json").read_text()) == rows
    header, *lines = (out / "summary.csv").read_text().splitlines()
    assert header == ",".join(SUMMARY_FIELDS) and len(lines) == 3
    assert json.loads((out / "a" / "result.json").read_text())["evaluations"] == 8


def test_an_unreachable_scheduler_is_one_line_exit_2(folder, capsys, monkeypatch):
    monkeypatch.setattr("viewplan.batch.CONNECT_TIMEOUT", 2)
    start = time.perf_counter()
    address = f"tcp://127.0.0.1:{_free_port()}"
    assert main(["batch", str(folder), "--scheduler", address, "--max-evals", "5"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "--scheduler" in line and time.perf_counter() - start < 120
