"""viewplan batch: many scenes or task poses, one row per plan, failures as rows; the
local pool, a Dask LocalCluster and a real `dask scheduler` + `dask worker` pair give the
same plans as serial runs for the same seed."""

from __future__ import annotations

import json
import os
import pickle
import select
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

import pytest

import viewplan
from viewplan import batch
from viewplan.batch import SUMMARY_FIELDS, run_batch, scene_jobs, task_pose_jobs
from viewplan.cli import main
from viewplan.errors import SceneError
from viewplan.render.outputs import OUTPUT_FILES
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
        got = json.loads(results[row["name"]]["result.json"])
        assert got["camera_to_world"] == expected["camera_to_world"]


def _collect():
    results = {}

    def done(row, files):
        if files is not None:
            results[row["name"]] = files

    return results, done


def test_a_local_pool_gives_the_serial_plans_and_reports_a_failing_scene(folder, serial):
    results, done = _collect()
    rows = run_batch(scene_jobs([str(folder)]), OPTIONS, workers=2, on_done=done)
    _check(rows, results, serial)


def test_pool_workers_hand_back_a_path_small_enough_for_one_pipe_write(folder, tmp_path):
    # A result with its pictures is ~0.5 MB: sent through the pool's pipe it took many
    # writes, and a worker stopped between two (Ctrl-C) hung the pool's reader thread.
    (job,) = scene_jobs([str(folder / "a.yaml")])
    path = batch._spooled_job(job, OPTIONS, True, str(tmp_path))
    assert len(pickle.dumps(path)) + 200 < select.PIPE_BUF  # 200: the pool's own wrapper
    assert os.path.getsize(path) > select.PIPE_BUF  # the result went to the file
    row, files = batch._unspooled(path)
    assert not os.path.exists(path)
    assert row == batch.run_job(job, OPTIONS, True)[0] | {"seconds": row["seconds"]}
    assert sorted(files) == sorted(OUTPUT_FILES)


def test_a_pool_batch_leaves_no_spooled_results(folder, tmp_path, monkeypatch):
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    rows = run_batch(scene_jobs([str(folder)]), OPTIONS, workers=2, pictures=False)
    assert [row["name"] for row in rows] == ["a", "b", "broken"]
    assert list(tmp_path.iterdir()) == []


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


def test_the_batch_command_writes_results_pictures_and_the_summary(folder, tmp_path, capsys):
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
    for name in ("a", "b"):
        assert sorted(p.name for p in (out / name).iterdir()) == sorted(OUTPUT_FILES)
        assert (out / name / "scene.png").read_bytes()[:4] == b"\x89PNG"


def test_no_pictures_writes_only_the_results(folder, tmp_path, capsys):
    out = tmp_path / "out"
    flags = ["--method", "sobol", "--max-evals", "8", "--workers", "1", "--no-pictures"]
    assert main(["batch", str(folder), *flags, "--out", str(out), "--quiet"]) == 0
    assert "2 of 3 plans feasible" in capsys.readouterr().out
    assert [p.name for p in (out / "a").iterdir()] == ["result.json"]


def test_an_unexpected_error_in_one_plan_is_its_row(folder, monkeypatch):
    import viewplan.batch as batch

    def plan(scene, **options):
        if scene.task.frame.xyz[0] > 0.305:  # scene b only
            raise ZeroDivisionError("division by zero")
        return viewplan.planner.plan(scene, **options)

    monkeypatch.setattr(viewplan, "plan", plan)
    rows = batch.run_batch(scene_jobs([str(folder)]), OPTIONS, pictures=False)
    assert [row["feasible"] for row in rows] == [True, False, False]
    assert rows[1]["reason"] == "unexpected ZeroDivisionError: division by zero"


@pytest.mark.parametrize("name", ["../up", "a/b", "", ".."])
def test_a_pose_name_that_is_no_plain_folder_name_is_refused(folder, tmp_path, name):
    poses = tmp_path / "poses.yaml"
    poses.write_text(f"- {{name: {json.dumps(name)}, xyz: [0.3, -0.2, 0.08]}}\n")
    with pytest.raises(SceneError, match="plain file name"):
        task_pose_jobs(viewplan.load_scene(folder / "a.yaml"), str(poses))


def test_plan_names_never_take_the_summary_file_names(tmp_path):
    (tmp_path / "summary.json.yaml").write_text("")
    (tmp_path / "x.yaml").write_text("")
    assert [job.name for job in scene_jobs([str(tmp_path)])] == ["summary.json-2", "x"]


def test_an_unreachable_scheduler_is_one_line_exit_2(folder, capsys, monkeypatch):
    monkeypatch.setattr("viewplan.batch.CONNECT_TIMEOUT", 2)
    start = time.perf_counter()
    address = f"tcp://127.0.0.1:{_free_port()}"
    assert main(["batch", str(folder), "--scheduler", address, "--max-evals", "5"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "--scheduler" in line and time.perf_counter() - start < 120


@pytest.mark.parametrize("workers", ["1", "2"])
def test_sigint_mid_batch_is_one_line_130_and_only_whole_plan_folders(tmp_path, workers):
    scenes, out = tmp_path / "scenes", tmp_path / "out"
    scenes.mkdir()
    text = dump_scene(viewplan.demo_scene())
    for i in range(8):
        x = f"{0.3 + 0.01 * i:.2f}"
        (scenes / f"cell{i}.yaml").write_text(text.replace("xyz: [0.3,", f"xyz: [{x},", 1))
    scratch = tmp_path / "tmp"  # the batch's temporary folders: none may be left
    scratch.mkdir()
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path), "TMPDIR": str(scratch)}
    flags = ["--method", "sobol", "--max-evals", "150", "--workers", workers, "--quiet"]
    process = subprocess.Popen(
        [sys.executable, "-m", "viewplan", "batch", str(scenes), *flags, "--out", str(out)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
        cwd=tmp_path,
    )
    deadline = time.monotonic() + 240
    while process.poll() is None and time.monotonic() < deadline:
        if out.is_dir() and any(p.name.startswith("cell") for p in out.iterdir()):
            break  # the first plan's folder is in place: mid-batch
        time.sleep(0.02)
    process.send_signal(signal.SIGINT)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 130, err
    (line,) = err.splitlines()
    assert line.startswith("viewplan: batch interrupted; ") and "of 8 plans finished" in line
    entries = sorted(p.name for p in out.iterdir())
    assert not [name for name in entries if name.startswith(".")]  # nothing staged is left
    folders = [name for name in entries if not name.startswith("summary.")]
    assert 1 <= len(folders) < 8
    rows = json.loads((out / "summary.json").read_text())
    assert [row["name"] for row in rows] == folders  # the summary lists what finished
    for name in folders:
        assert sorted(p.name for p in (out / name).iterdir()) == sorted(OUTPUT_FILES)
        assert json.loads((out / name / "result.json").read_text())["evaluations"] == 150
    assert not [p.name for p in scratch.iterdir() if p.name.startswith("viewplan-")]


def test_a_signal_just_after_a_plan_folder_is_written_still_lists_that_plan(
    folder, tmp_path, monkeypatch, capsys
):
    """The race the subprocess test above can hit: the signal lands after a plan's
    folder is in place but before its row is recorded; the summary must still list it."""
    import viewplan.render.outputs as outputs
    from viewplan.entry import main as entry_main

    write_files = outputs.write_files

    def write_then_signal(files, out):
        written = write_files(files, out)
        os.kill(os.getpid(), signal.SIGINT)
        return written

    monkeypatch.setattr(outputs, "write_files", write_then_signal)
    out = tmp_path / "out"
    flags = ["--method", "sobol", "--max-evals", "8", "--workers", "1", "--no-pictures"]
    assert entry_main(["batch", str(folder), *flags, "--out", str(out), "--quiet"]) == 130
    assert "1 of 3 plans finished" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["a", "summary.csv", "summary.json"]
    assert [row["name"] for row in json.loads((out / "summary.json").read_text())] == ["a"]
