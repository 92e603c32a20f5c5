"""SIGINT and SIGTERM end the CLI in one line with exit 130 (or the best plan during the
search); a staging folder left by a killed run is removed by the next run (issue 13)."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

SRC = str(Path(__file__).resolve().parent.parent / "src")


#: The children started by the running test.
STARTED: list[subprocess.Popen] = []


@pytest.fixture(autouse=True)
def _no_child_left():
    """Kill what a test started, if it still runs (a failed or timed-out test)."""
    yield
    while STARTED:
        process = STARTED.pop()
        if process.poll() is None:
            process.kill()
            process.communicate()


def start(*args, cwd, hook=None):
    path = SRC if hook is None else f"{hook}{os.pathsep}{SRC}"
    env = {**os.environ, "PYTHONPATH": path}
    process = subprocess.Popen(
        [sys.executable, "-m", "viewplan", *args],
        cwd=cwd,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    STARTED.append(process)
    return process


def wait_for_handlers(process, timeout=60.0):
    """Wait until ``process`` has viewplan's signal handlers: it catches SIGTERM (Linux:
    SigCgt in /proc; Python itself catches only SIGINT, and the CLI sets SIGTERM's
    handler after SIGINT's). Before that a signal meets Python's own start-up (the
    site module), which is not viewplan's to handle."""
    status = Path(f"/proc/{process.pid}/status")
    deadline = time.monotonic() + timeout
    while process.poll() is None and time.monotonic() < deadline:
        if not status.exists():
            time.sleep(0.3)  # no /proc: a generous wait instead
            return
        caught = next(line for line in status.read_text().splitlines() if line.startswith("SigCgt"))
        if int(caught.split()[1], 16) >> (signal.SIGTERM - 1) & 1:
            return
        time.sleep(0.005)


@pytest.mark.parametrize("number", [signal.SIGINT, signal.SIGTERM])
def test_signal_at_start_up_gives_one_line_and_130(number, tmp_path):
    process = start("demo", "--max-evals", "100000", "--quiet", cwd=tmp_path)
    wait_for_handlers(process)  # then the signal lands in the imports or the scene load
    process.send_signal(number)
    out, err = process.communicate(timeout=120)
    assert process.returncode in (0, 130), err
    lines = err.splitlines()
    assert "Traceback" not in err
    if process.returncode == 130:
        assert len(lines) == 1 and lines[0].startswith("viewplan: interrupted")


def test_sigterm_mid_search_reports_the_best_plan_and_writes_out(tmp_path):
    out = tmp_path / "out"
    process = start("demo", "--max-evals", "100000", "--quiet", "--out", str(out), cwd=tmp_path)
    time.sleep(8.0)  # well into the search
    process.send_signal(signal.SIGTERM)
    stdout, err = process.communicate(timeout=180)
    assert "Traceback" not in err
    assert process.returncode in (0, 130), err
    if process.returncode == 0:
        assert "interrupted" in err
        assert (out / "result.json").is_file()
    assert not list(tmp_path.glob(".out.viewplan-*"))


#: sitecustomize for the child: the first picture written announces itself in the file
#: READY, then waits, so the signal surely lands while the outputs are being written.
SLOW_WRITE = """
import pathlib, time
import viewplan.render.outputs as outputs
_save = outputs.save_figure
def save_figure(figure, path):
    pathlib.Path({ready!r}).write_text("writing")
    time.sleep(60)
    return _save(figure, path)
outputs.save_figure = save_figure
"""


def test_sigterm_mid_write_keeps_the_previous_out_and_leaves_no_staging(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "result.json").write_text("previous run")
    hook, ready = tmp_path / "hook", tmp_path / "READY"
    hook.mkdir()
    (hook / "sitecustomize.py").write_text(textwrap.dedent(SLOW_WRITE.format(ready=str(ready))))
    process = start(
        "demo", "--method", "sobol", "--max-evals", "20", "--quiet", "--out", str(out),
        cwd=tmp_path, hook=hook,
    )  # fmt: skip
    deadline = time.monotonic() + 120
    while not ready.exists() and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    assert ready.exists(), process.communicate(timeout=5)
    process.send_signal(signal.SIGTERM)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130, err
    assert err.splitlines() == [f"viewplan: interrupted writing {out}; left as it was"]
    assert sorted(path.name for path in out.iterdir()) == ["result.json"]
    assert (out / "result.json").read_text() == "previous run"
    assert not list(tmp_path.glob(".out.viewplan-*"))


def test_stale_staging_folder_of_a_killed_run_is_removed(tmp_path):
    from viewplan.render.outputs import OWNER_FILE, remove_stale_staging

    out = tmp_path / "out"
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp_path / ".out.viewplan-abc123"
    (stale / "new").mkdir(parents=True)
    (stale / OWNER_FILE).write_text(f"{dead.pid}\n")
    live = tmp_path / ".out.viewplan-live"
    live.mkdir()
    (live / OWNER_FILE).write_text(f"{os.getpid()}\n")
    other = tmp_path / ".other.viewplan-x"
    other.mkdir()
    assert remove_stale_staging(out) == [stale]
    assert not stale.exists() and live.exists() and other.exists()
