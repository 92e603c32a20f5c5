"""The flow plan --require-path -> result.json -> viewplan export -> report.html, through
the command line: the result's poses agree with forward kinematics, the path runs from
the current joints to the planned ones, the export round-trips, bad result files exit 2
in one line, and the 3-D page, loaded from disk in a real headless Chromium with the
network off, draws (not blank, the frustum's colour on screen) without console errors
and references nothing outside itself."""

from __future__ import annotations

import json
import re
import shutil
import subprocess

import numpy as np
import pytest
import yaml
from PIL import Image

import viewplan
from contract import RESULT_KEYS
from viewplan.cli import main
from viewplan.render.viewer import FRUSTUM_COLOUR
from viewplan.robots import build_robot


@pytest.fixture(scope="module")
def demo_with_path(tmp_path_factory):
    """An --out directory of ``viewplan demo --require-path --html`` (30 evaluations)."""
    out = tmp_path_factory.mktemp("demo_with_path") / "out"
    argv = ["demo", "--max-evals", "30", "--require-path", "--html", "--quiet", "--out", str(out)]
    assert main(argv) == 0
    return out


def quaternion_matrix(x, y, z, w) -> np.ndarray:
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def pose_matrix(pose) -> np.ndarray:
    matrix = np.eye(4)
    matrix[:3, :3] = quaternion_matrix(*pose["quaternion"])
    matrix[:3, 3] = pose["position"]
    return matrix


@pytest.fixture(scope="module")
def result(demo_with_path):
    return json.loads((demo_with_path / "result.json").read_text())


def test_result_is_robot_ready(result):
    assert tuple(result) == RESULT_KEYS
    scene = viewplan.demo_scene()
    robot = build_robot(scene.camera_robot(), scene)
    joints = np.array(result["joints"])
    assert result["robot"] == "left" and len(result["joint_names"]) == 6
    flange2world = robot.flange2world(joints)
    np.testing.assert_allclose(pose_matrix(result["flange_pose"]), flange2world, atol=1e-9)
    cam2world = flange2world @ scene.camera.camera_to_flange.matrix()
    np.testing.assert_allclose(pose_matrix(result["camera_pose"]), cam2world, atol=1e-9)
    np.testing.assert_allclose(result["camera_to_world"], cam2world, atol=1e-9)
    # The IK branch index names the joints among the pose's solutions, nearest home first.
    solutions = robot.ik(flange2world)
    np.testing.assert_allclose(solutions[result["ik_branch"]], joints, atol=1e-6)
    path = result["path"]
    waypoints = np.array(path["waypoints"])
    np.testing.assert_array_equal(waypoints[0], robot.home)  # the scene gives no joints
    np.testing.assert_array_equal(waypoints[-1], joints)
    steps = np.linalg.norm(np.diff(waypoints, axis=0), axis=1).sum()
    assert path["length"] == pytest.approx(steps)
    assert path["planner"] == "RRTConnect" and path["units"]["waypoints"] == "rad"


@pytest.mark.parametrize("fmt", ["ros", "moveit"])
def test_export_writes_yaml_that_round_trips(demo_with_path, result, tmp_path, fmt, capsys):
    out = tmp_path / f"{fmt}.yaml"
    assert (
        main(["export", str(demo_with_path / "result.json"), "--format", fmt, "--out", str(out)])
        == 0
    )
    document = yaml.safe_load(out.read_text())
    if fmt == "ros":
        assert document["joint_state"]["position"] == result["joints"]
        pose = document["camera_pose"]["pose"]
        position = [pose["position"][k] for k in "xyz"]
        quaternion = [pose["orientation"][k] for k in "xyzw"]
        cam2world = pose_matrix({"position": position, "quaternion": quaternion})
        np.testing.assert_allclose(cam2world, result["camera_to_world"], atol=1e-12)
    else:
        constraints = document["goal_constraints"][0]["joint_constraints"]
        assert [c["position"] for c in constraints] == result["joints"]
    assert main(["export", str(demo_with_path / "result.json"), "--format", fmt]) == 0
    assert yaml.safe_load(capsys.readouterr().out) == document


def test_bad_result_exits_2_in_one_line(tmp_path, capsys):
    bad = tmp_path / "result.json"
    bad.write_text(json.dumps({"joints": [0.0]}))
    assert main(["export", str(bad), "--format", "ros"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("viewplan: error:") and "joint_names" in err
    assert main(["export", str(bad), "--format", "urdf"]) == 2
    assert "invalid choice" in capsys.readouterr().err


# -- the 3-D page in Chromium ----------------------------------------------------

BROWSERS = ("chromium", "chromium-browser", "google-chrome")
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--enable-logging=stderr",
    "--v=0",
    "--virtual-time-budget=5000",
)
#: Chromium's log line for a page's console message or uncaught exception.
CONSOLE = re.compile(r":(INFO|WARNING|ERROR):CONSOLE[^\]]*\]\s*(.*)")


def browser() -> str:
    found = next((shutil.which(name) for name in BROWSERS if shutil.which(name)), None)
    if found is None:
        pytest.skip("no Chromium on PATH (apt-get install -y chromium; .ci/run installs it)")
    return found


def screenshot(page, tmp_path, size=(1000, 1400)) -> tuple[np.ndarray, list[str]]:
    """(h, w, 3) screenshot of ``page`` and the console messages Chromium logged."""
    shot = tmp_path / "shot.png"
    command = [
        browser(),
        *FLAGS,
        f"--user-data-dir={tmp_path / 'profile'}",
        f"--window-size={size[0]},{size[1]}",
        f"--screenshot={shot}",
        page.resolve().as_uri(),
    ]
    run = subprocess.run(command, capture_output=True, text=True, timeout=120)
    assert shot.is_file(), run.stderr[-2000:]
    console = [m.group(2) for m in map(CONSOLE.search, run.stderr.splitlines()) if m]
    return np.asarray(Image.open(shot).convert("RGB"), dtype=int), console


def colour_pixels(image: np.ndarray, colour: str, tolerance: int = 40) -> int:
    rgb = np.array([int(colour[i : i + 2], 16) for i in (1, 3, 5)])
    return int(np.sum(np.abs(image - rgb).sum(axis=2) < tolerance))


@pytest.fixture(scope="module")
def report(demo_with_path):
    return demo_with_path / "report.html"


def test_report_is_self_contained(report):
    page = report.read_text()
    assert not re.search(r"""(src|href)\s*=\s*["']?(https?:)?//""", page)
    assert not re.search(r"""url\(\s*["']?(https?:)?//""", page)
    assert 'src="predicted.png"' not in page and page.count('src="data:image/png;base64,') == 3
    assert "<canvas" in page and "viewplan-scene" in page


def test_report_draws_in_headless_chromium(report, tmp_path):
    moved = tmp_path / "elsewhere" / "page.html"  # alone, away from its pictures
    moved.parent.mkdir()
    moved.write_text(report.read_text())
    image, console = screenshot(moved, tmp_path)
    assert console == [], console
    not_white = np.any(image < 245, axis=2).mean()
    assert not_white > 0.1, f"page looks blank ({not_white:.1%} non-white)"
    # The frustum is drawn only by the viewer's script, as 3 px lines hundreds of
    # pixels long; the legend's one coloured glyph is ~150 pixels.
    assert colour_pixels(image, FRUSTUM_COLOUR) > 1500


def test_console_errors_are_caught(tmp_path):
    """The check above would see a script error (so its empty list means something)."""
    page = tmp_path / "broken.html"
    page.write_text("<!DOCTYPE html><html><body><script>missing.call();</script></body></html>")
    _, console = screenshot(page, tmp_path, size=(200, 200))
    assert any("missing is not defined" in line for line in console), console
