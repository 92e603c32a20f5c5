"""The command line end to end: outputs, summaries, and one-line errors for bad input."""

from __future__ import annotations

import errno
import json
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml

import viewplan
from contract import RESULT_KEYS
from viewplan.cli import main
from viewplan.evaluation.registry import CASCADE as TEST_NAMES
from viewplan.render.outputs import OUTPUT_FILES
from viewplan.scene.io import dump_scene

FAST = ["--method", "sobol", "--max-evals", "20"]


def demo_data() -> dict:
    return yaml.safe_load(dump_scene(viewplan.demo_scene()))


def write_scene(path: Path, data) -> Path:
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False))
    return path


def test_demo_writes_the_four_outputs_and_a_contract_result(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["demo", "--out", str(out), *FAST]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted(OUTPUT_FILES)  # nothing staged left
    result = json.loads((out / "result.json").read_text())
    assert tuple(result) == RESULT_KEYS
    assert result["evaluations"] == 20 and result["method"] == "sobol"
    for picture in ("predicted.png", "scene.png", "convergence.png"):
        assert (out / picture).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    printed = capsys.readouterr().out
    assert "camera position" in printed and "joints (rad)" in printed
    assert all(name in printed for name in TEST_NAMES)


def test_html_report_names_the_pictures_and_every_test(tmp_path):
    out = tmp_path / "out"
    assert main(["demo", "--out", str(out), "--html", *FAST]) == 0
    page = (out / "report.html").read_text()
    # The pictures are embedded (the page works moved away from them).
    assert page.count('src="data:image/png;base64,') == 3
    assert all(
        (out / picture).exists() for picture in ("predicted.png", "scene.png", "convergence.png")
    )
    assert all(f"<td>{name}</td>" in page for name in TEST_NAMES)


def test_python_dash_m_runs_the_demo_in_a_fresh_process(tmp_path):
    out = tmp_path / "out"
    run = subprocess.run(
        [sys.executable, "-m", "viewplan", "demo", "--out", str(out), *FAST],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "MPLBACKEND": "Agg"},
    )
    assert run.returncode == 0, run.stderr
    assert json.loads((out / "result.json").read_text())["feasible"] is True
    assert "\r" not in run.stderr  # no progress line when stderr is not a terminal


def test_plan_reads_a_scene_file(tmp_path, capsys):
    scene = write_scene(tmp_path / "cell.yaml", demo_data())
    assert main(["plan", str(scene), *FAST, "--seed", "3"]) == 0
    assert "seed 3" in capsys.readouterr().out


def test_the_scene_search_section_applies_unless_a_flag_overrides_it(tmp_path):
    data = demo_data()
    data["search"] = {"method": "random", "max_evals": 6, "seed": 3, "space": "pose"}
    scene = write_scene(tmp_path / "cell.yaml", data)
    assert main(["plan", str(scene), "--out", str(tmp_path / "a")]) == 0
    result = json.loads((tmp_path / "a" / "result.json").read_text())
    assert (result["method"], result["evaluations"], result["seed"], result["space"]) == (
        "random",
        6,
        3,
        "pose",
    )
    flags = ["--method", "sobol", "--max-evals", "4", "--seed", "0", "--space", "upright"]
    assert main(["plan", str(scene), "--out", str(tmp_path / "b"), *flags]) == 0
    result = json.loads((tmp_path / "b" / "result.json").read_text())
    assert (result["method"], result["evaluations"], result["seed"], result["space"]) == (
        "sobol",
        4,
        0,
        "upright",
    )


def test_evaluate_prints_the_breakdown_and_json(tmp_path, capsys):
    assert main(["evaluate", "demo", "--camera", "0.1", "-0.5", "0.6"]) == 0
    printed = capsys.readouterr().out
    assert all(name in printed for name in TEST_NAMES) and "total" in printed
    assert main(["evaluate", "demo", "--camera", "0.1", "-0.5", "0.6", "--json"]) == 0
    evaluation = json.loads(capsys.readouterr().out)
    assert set(evaluation["breakdown"]) == set(TEST_NAMES)
    assert evaluation["cam2world"][0][3] == pytest.approx(0.1)
    out = tmp_path / "eval"
    assert main(["evaluate", "demo", "--camera", "0.1", "-0.5", "0.6", "--out", str(out)]) == 0
    assert {p.name for p in out.iterdir()} == {"evaluation.json", "predicted.png", "scene.png"}


def test_methods_schema_and_version(capsys):
    assert main(["methods"]) == 0
    listing = capsys.readouterr().out
    assert "probabilistic" in listing and "upright" in listing and "joints" in listing
    assert main(["schema"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert {"camera", "search"} <= set(schema["properties"])
    assert "max_evals" in schema["$defs"]["SearchSettings"]["properties"]
    assert main(["--version"]) == 0
    assert viewplan.__version__ in capsys.readouterr().out


@pytest.mark.parametrize("command", [[], ["demo"], ["plan"], ["evaluate"], ["methods"], ["schema"]])
def test_help_everywhere(command, capsys):
    assert main([*command, "--help"]) == 0
    assert "usage: viewplan" in capsys.readouterr().out


def _sealed(data):
    data["obstacles"].append(
        {"name": "lid", "pose": {"xyz": [0.3, -0.2, 0.175]}, "box": {"size": [0.32, 0.32, 0.01]}}
    )
    return data


def _far_robot(data):
    data["robots"][0]["base"] = {"xyz": [-4.0, 0.0, 0.0]}
    return data


def _unknown_key(data):
    data["colour"] = "red"
    return data


def _wrong_type(data):
    data["camera"]["horizontal_fov"] = "wide"
    return data


def _search(**search):
    def apply(data):
        data["search"] = search
        return data

    return apply


def _old_mounting_key(data):
    data["camera"]["flange_to_camera"] = data["camera"].pop("camera_to_flange")
    return data


# (scene content or editor, extra options, words the one error line must contain)
BAD_INPUTS = {
    "missing file": (None, [], ["missing.yaml", "not found"]),
    "malformed yaml": ("camera: [unclosed\n", [], ["cell.yaml"]),
    "unknown key": (_unknown_key, [], ["cell.yaml", "colour"]),
    "wrong type": (_wrong_type, [], ["cell.yaml", "camera.horizontal_fov"]),
    "unknown method": (lambda d: d, ["--method", "hillclimb"], ["--method", "hillclimb"]),
    "unknown space": (lambda d: d, ["--space", "sphere"], ["--space", "sphere"]),
    "negative max-evals": (lambda d: d, ["--max-evals", "-5"], ["--max-evals", "positive"]),
    "task nowhere visible": (_sealed, [], ["cell.yaml", "task", "visible from none"]),
    "unreachable camera robot": (_far_robot, [], ["cell.yaml", "camera.robot"]),
    "negative seed": (lambda d: d, ["--seed", "-1"], ["--seed", "non-negative"]),
    "old mounting key": (
        _old_mounting_key,
        [],
        ["cell.yaml", "camera.flange_to_camera", "did you mean 'camera_to_flange'?"],
    ),
    "unknown method in the scene": (
        _search(method="hillclimb"),
        [],
        ["cell.yaml", "search.method", "unknown method 'hillclimb'"],
    ),
    "zero budget in the scene": (_search(max_evals=0), [], ["cell.yaml", "search.max_evals"]),
    "scene bounds of the wrong length": (
        _search(bounds=[[0.0, 0.2]]),
        [],
        ["cell.yaml", "search.bounds", "upright space has 3 parameters"],
    ),
}


def _bad_scene(case, tmp_path) -> tuple[Path, list[str], list[str]]:
    content, options, words = BAD_INPUTS[case]
    scene = tmp_path / ("missing.yaml" if content is None else "cell.yaml")
    if content is not None:
        write_scene(scene, content if isinstance(content, str) else content(demo_data()))
    return scene, options, words


@pytest.mark.parametrize("case", list(BAD_INPUTS))
def test_bad_input_exits_2_with_one_line_and_no_result(case, tmp_path, capsys):
    scene, options, words = _bad_scene(case, tmp_path)
    out = tmp_path / "out"
    assert main(["plan", str(scene), "--out", str(out), *options]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1, lines
    assert all(word in lines[0] for word in words), lines[0]
    assert not (out / "result.json").exists()


@pytest.mark.parametrize(
    "case", ["missing file", "task nowhere visible", "unknown method in the scene"]
)
def test_bad_input_in_a_fresh_process_shows_no_traceback(case, tmp_path):
    scene, options, words = _bad_scene(case, tmp_path)
    run = subprocess.run(
        [sys.executable, "-m", "viewplan", "plan", str(scene), *options],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 2
    assert "Traceback" not in run.stderr
    (line,) = run.stderr.strip().splitlines()
    assert all(word in line for word in words), line


def test_unwritable_out_is_one_line_exit_2(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    assert main(["demo", "--out", str(blocker / "out"), *FAST]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and str(blocker) in error[0]


@pytest.mark.parametrize("out", ["", "/", "//"])
def test_out_empty_or_root_is_refused_before_the_search(out, monkeypatch, capsys):
    def searched(*args, **kwargs):
        raise AssertionError("the search ran although --out is refused")

    monkeypatch.setattr("viewplan.planner.run_search", searched)
    assert main(["demo", "--out", out, *FAST]) == 2
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and "--out" in error[0]


def test_ctrl_c_before_any_result_exits_130(monkeypatch, capsys):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr("viewplan.planner.run_search", interrupted)
    assert main(["demo", *FAST]) == 130
    assert "interrupted" in capsys.readouterr().err


def test_progress_bar_shows_evaluations_best_gain_and_rate():
    import io

    from rich.console import Console

    from viewplan.optimize import OptimizeResult
    from viewplan.progress import SearchProgress

    screen = io.StringIO()
    progress = SearchProgress(100, console=Console(file=screen, force_terminal=True, width=160))
    result = OptimizeResult(
        x=np.zeros(3),
        fun=2.5,
        nfev=5,
        nit=5,
        success=True,
        message="running",
        seconds=0.2,
        info={"max_gain": 0.0123},
    )
    progress(result)
    progress.close()
    shown = screen.getvalue()
    assert "evaluations 5/100" in shown and "best badness 2.5" in shown
    assert "max expected gain 0.0123" in shown
    assert "25 evals/s" in shown  # 5 evaluations in 0.2 s
    assert shown.rstrip("\x1b[?25h").endswith("\n")  # the bar's line is ended


def test_ctrl_c_mid_search_still_writes_the_best_so_far(tmp_path, monkeypatch, capsys):
    from viewplan.objective import BatchObjective

    evaluate = BatchObjective.__call__

    def interrupt_at_the_eighth(self, params):
        if len(self.seconds) == 7:
            raise KeyboardInterrupt
        return evaluate(self, params)

    monkeypatch.setattr(BatchObjective, "__call__", interrupt_at_the_eighth)
    out = tmp_path / "out"
    assert main(["demo", "--out", str(out), *FAST]) == 0
    assert json.loads((out / "result.json").read_text())["evaluations"] == 7
    assert "interrupted" in capsys.readouterr().err


@pytest.mark.parametrize("value", ["nan", "inf"])
def test_a_non_finite_camera_is_one_usage_line_without_a_warning(value, capsys):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert main(["evaluate", "demo", "--camera", "0.1", value, "0.6"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "--camera" in line and "finite" in line and value in line


def test_an_error_mid_search_starts_on_its_own_line_after_the_progress(monkeypatch, capsys):
    from viewplan.errors import ViewplanValueError
    from viewplan.objective import BatchObjective

    evaluate = BatchObjective.__call__

    def fail_at_the_third(self, params):
        if len(self.seconds) == 2:
            raise ViewplanValueError("broken evaluator")
        return evaluate(self, params)

    monkeypatch.setattr(BatchObjective, "__call__", fail_at_the_third)
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)
    assert main(["demo", *FAST]) == 2
    err = capsys.readouterr().err
    assert "evaluations 2/20" in err  # the progress bar was drawn ...
    last = err.splitlines()[-1].replace("\x1b[?25h", "")  # rich shows the cursor again
    assert last == "viewplan: error: broken evaluator"  # ... and its line was ended


def _fail_rendering(error):
    def render(*args, **kwargs):
        raise error

    return render


def test_a_failed_write_leaves_no_out_directory_and_no_staging(tmp_path, monkeypatch, capsys):
    broken = OSError(errno.ENOSPC, "No space left on device", "predicted.png")
    monkeypatch.setattr("viewplan.render.outputs.write_pictures", _fail_rendering(broken))
    assert main(["demo", "--out", str(tmp_path / "out"), *FAST]) == 2
    assert "No space left" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_ctrl_c_while_writing_after_the_plan_is_not_before_any_result(
    tmp_path, monkeypatch, capsys
):
    monkeypatch.setattr(
        "viewplan.render.outputs.write_pictures", _fail_rendering(KeyboardInterrupt())
    )
    assert main(["demo", "--out", str(tmp_path / "out"), *FAST]) == 130
    captured = capsys.readouterr()
    assert "camera position" in captured.out  # the plan was printed
    assert "before any result" not in captured.err and "interrupted writing" in captured.err
    assert list(tmp_path.iterdir()) == []


def test_a_later_run_replaces_the_whole_set_and_drops_a_stale_report(tmp_path):
    out = tmp_path / "out"
    (out / "notes.txt").parent.mkdir()
    (out / "notes.txt").write_text("mine")
    assert main(["demo", "--out", str(out), "--html", *FAST]) == 0
    assert (out / "report.html").exists()
    assert main(["demo", "--out", str(out), *FAST]) == 0
    assert sorted(p.name for p in out.iterdir()) == sorted([*OUTPUT_FILES, "notes.txt"])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no staging left


def test_a_failure_while_replacing_puts_the_previous_set_back(tmp_path, monkeypatch):
    out = tmp_path / "out"
    assert main(["demo", "--out", str(out), "--html", *FAST]) == 0
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    replace = os.replace

    def fail_on_the_third_new_file(src, dst):
        if Path(src).parent.name == "new" and Path(dst).name == "scene.png":
            raise OSError(errno.EIO, "I/O error", str(dst))
        replace(src, dst)

    monkeypatch.setattr("viewplan.render.outputs.os.replace", fail_on_the_third_new_file)
    assert main(["demo", "--out", str(out), "--seed", "5", *FAST]) == 2
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_results_go_to_stdout_and_diagnostics_to_stderr_for_every_command(tmp_path, capsys):
    assert main(["demo", *FAST, "--json", "--out", str(tmp_path / "p")]) == 0
    streams = capsys.readouterr()
    assert tuple(json.loads(streams.out)) == RESULT_KEYS  # stdout is the JSON alone
    assert streams.err.startswith("wrote ") and "result.json" in streams.err
    camera = ["--camera", "0.1", "-0.5", "0.6"]
    assert main(["evaluate", "demo", *camera, "--json", "--out", str(tmp_path / "e")]) == 0
    streams = capsys.readouterr()
    assert "breakdown" in json.loads(streams.out)
    assert streams.err.startswith("wrote ") and "evaluation.json" in streams.err


def test_quiet_leaves_stderr_empty_on_success(tmp_path, capsys):
    assert main(["demo", *FAST, "--quiet", "--out", str(tmp_path / "p")]) == 0
    assert capsys.readouterr().err == ""
    camera = ["--camera", "0.1", "-0.5", "0.6"]
    assert main(["evaluate", "demo", *camera, "--quiet", "--out", str(tmp_path / "e")]) == 0
    assert capsys.readouterr().err == ""


def test_target_and_gain_tol_stop_the_search_and_say_so(capsys):
    assert (
        main(["demo", "--method", "sobol", "--max-evals", "200", "--target", "50", "--json"]) == 0
    )
    result = json.loads(capsys.readouterr().out)
    assert result["stop"] == "target" and result["badness"] <= 50 and result["evaluations"] < 200
    assert main(["demo", "--gain-tol", "0.5", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["stop"] == "converged"


@pytest.mark.parametrize(
    ("options", "words"),
    [
        (["--gain-tol", "-1"], ["--gain-tol", ">= 0"]),
        (["--target", "nan"], ["--target", "finite"]),
        (["--method", "sobol", "--gain-tol", "0.1"], ["gain_tol", "sobol"]),
    ],
)
def test_bad_stop_options_are_one_line_exit_2(options, words, capsys):
    assert main(["demo", *options]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert all(word in line for word in words), line


def test_a_scene_on_stdin_plans_like_the_file(tmp_path):
    text = dump_scene(viewplan.demo_scene())
    run = subprocess.run(
        [sys.executable, "-m", "viewplan", "plan", "-", *FAST, "--json"],
        input=text,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert run.returncode == 0, run.stderr
    from_stdin = json.loads(run.stdout)
    scene = write_scene(tmp_path / "cell.yaml", text)
    from_file = viewplan.plan(viewplan.load_scene(scene), method="sobol", max_evals=20)
    assert from_stdin["camera_to_world"] == from_file.to_dict()["camera_to_world"]
    assert from_stdin["scene"]["file"] is None


def test_a_bad_scene_on_stdin_names_stdin(monkeypatch, capsys):
    import io

    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(b"camera: [unclosed\n")))
    assert main(["plan", "-", *FAST]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "<stdin>" in line


def test_a_closed_stdout_still_writes_the_out_folder(tmp_path):
    """`viewplan demo --out DIR | head -0`: the reader is gone before the summary."""
    out = tmp_path / "out"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    command = [sys.executable, "-m", "viewplan", "demo", *FAST, "--out", str(out), "--quiet"]
    process = subprocess.Popen(
        command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env
    )
    process.stdout.close()  # before anything is printed
    err = process.stderr.read()
    assert process.wait(timeout=300) == 0, err
    assert err == ""
    assert sorted(p.name for p in out.iterdir()) == sorted(OUTPUT_FILES)


@pytest.mark.parametrize(
    "left_running",
    [
        "",
        "threading.Thread(target=time.sleep, args=(0.2,)).start()",
        "subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(0.2)'])",
    ],
    ids=["nothing", "a thread", "a child process"],
)
def test_the_console_script_exits_with_the_status_of_main(left_running):
    # run() ends the process itself (os._exit when nothing else runs, else sys.exit), so
    # it runs in a child: the status, the buffered stdout (a pipe) and the atexit
    # handlers must all survive either way out.
    code = (
        "import atexit, subprocess, sys, threading, time, viewplan.entry as entry\n"
        "atexit.register(print, 'atexit ran')\n"
        f"{left_running}\n"
        "entry.main = lambda: print('x' * 100000) or 3\n"
        "entry.run()\n"
    )
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=120
    )
    assert result.returncode == 3, result.stderr
    assert result.stdout == "x" * 100000 + "\natexit ran\n"
    assert result.stderr == ""
