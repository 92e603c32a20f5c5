"""The summary says why the best candidate is infeasible; plan exits with status 3."""

from __future__ import annotations

import numpy as np
import yaml
from tests.robots.published import table_cell

from viewplan.cli import EXIT_INFEASIBLE, format_evaluation, main
from viewplan.evaluation.evaluator import Evaluator
from viewplan.evaluation.why import infeasible_reason
from viewplan.scene.io import scene_from_dict

FAST = ["--max-evals", "8", "--method", "sobol"]
UP = np.array([0.0, -1.57, 0.0, -1.57, 0.0, 0.0])  # the UR5 arm pointing straight up


def collared_cell() -> dict:
    """The UR5 cell with a thin plate through its shoulder (0.089 m above the base, where
    the shoulder and upper-arm links turn): every pose collides."""
    scene = table_cell("ur5")
    collar = {
        "name": "collar",
        "pose": {"xyz": [0.0, 0.0, 0.09]},
        "box": {"size": [0.3, 0.3, 0.01]},
    }
    scene["obstacles"].append({**collar, "occludes": False})
    return scene


def test_plan_with_no_feasible_view_exits_3_and_says_why(tmp_path, capsys):
    path = tmp_path / "scene.yaml"
    path.write_text(yaml.safe_dump(collared_cell()))
    assert main(["plan", str(path), *FAST]) == EXIT_INFEASIBLE == 3
    out, err = capsys.readouterr()
    reason = infeasible_reason(
        Evaluator(scene_from_dict(collared_cell())).evaluate(joints=UP, full=True)
    )
    assert reason == "collision: ur5.upper_arm_link with collar"
    summary = next(line for line in out.splitlines() if line.startswith("feasible NO ("))
    assert summary.split("(", 1)[1].split(")")[0] in err


def test_the_summary_names_the_colliding_urdf_link_and_obstacle():
    evaluation = Evaluator(scene_from_dict(collared_cell())).evaluate(joints=UP, full=True)
    summary = format_evaluation(evaluation)
    assert "feasible NO (collision: ur5.upper_arm_link with collar)" in summary


def test_reasons_for_reach_limits_and_workspace():
    evaluator = Evaluator(scene_from_dict(table_cell("ur5", joint_limits=[[-1.0, 1.0]] * 6)))
    far = np.eye(4)
    far[:3, 3] = (3.0, 0.0, 0.5)
    reason = infeasible_reason(evaluator.evaluate(far, full=True))
    assert reason.startswith("out of reach by ") and float(reason.split()[4]) > 1.5
    outside = evaluator.evaluate(joints=np.array([0.0, 0.0, 1.5, 0.0, 0.0, 0.0]), full=True)
    assert infeasible_reason(outside) == "joint limits (elbow_joint by 0.5)"
