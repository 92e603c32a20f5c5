"""Full-evaluation cost of URDF arms against the built-in arm (one core, CPU time).

Cell: the arm standing on a table (z = 0) with a small inspection task on it
(tests/robots/published.table_cell); candidates are look-at views of the task from
0.3-1.2 m above the table. Each arm gets the same candidates; ``evaluate(full=True)``
one at a time, best of ``--repeat`` runs, CPU seconds (``time.process_time``). Then
the CPU time per test (mean per full evaluation, best run; as benchmarks/evaluator.py
measures it), and ``ik_batch`` alone on one pose at a time (FK of random joints): the
built-in arm, the UR5 and the Panda with their closed forms and with numerical IK
forced.

    taskset -c 1 python benchmarks/urdf_arms.py [--evaluations N] [--repeat R]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from benchmarks.evaluator import candidates, time_per_test  # noqa: E402
from tests.robots.published import table_cell  # noqa: E402

from viewplan.evaluation.evaluator import Evaluator  # noqa: E402
from viewplan.scene.io import scene_from_dict  # noqa: E402

ARMS = ("ur5", "panda", "irb2400")


def builtin_cell() -> dict:
    scene = table_cell("ur5")
    scene["robots"] = [{"name": "puma560", "model": "puma560"}]
    scene["camera"]["robot"] = "puma560"
    return scene


def ik_table(n_poses: int, rng: np.random.Generator) -> None:
    """Print the CPU cost of ``ik_batch`` on one pose at a time."""
    from tests.robots.helpers import random_joints
    from tests.robots.published import PUBLISHED

    from viewplan.robots.puma import puma560
    from viewplan.robots.urdf import UrdfRobot

    robots: dict = {"puma560 (built-in, closed form)": puma560()}
    for arm, form in (("ur5", "closed form"), ("panda", "closed form (q7 sampled)")):
        urdf, flange, srdf = PUBLISHED[arm]
        robots[f"{arm} {form}"] = UrdfRobot(urdf, flange_link=flange, srdf=srdf)
        robots[f"{arm} numerical (closed_form=False)"] = UrdfRobot(
            urdf, flange_link=flange, srdf=srdf, closed_form=False
        )
    print("\n| IK of | us per pose (CPU) |\n|-------|-------------------|")
    for name, robot in robots.items():
        poses = robot.flange2world(random_joints(robot, n_poses, rng))
        robot.ik_batch(poses[:1])  # compiled kernels loaded
        start = time.process_time()
        for pose in poses:
            robot.ik_batch(pose[None])
        print(f"| {name} | {1e6 * (time.process_time() - start) / n_poses:,.0f} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--evaluations", type=int, default=200)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    cells = {"puma560 (built-in)": builtin_cell()} | {arm: table_cell(arm) for arm in ARMS}
    print("| arm | us per full evaluation (CPU) | ratio to built-in | feasible |")
    print("|-----|------------------------------|-------------------|----------|")
    base, per_test = None, {}
    for name, cell in cells.items():
        evaluator = Evaluator(scene_from_dict(cell))
        poses = candidates(evaluator, args.evaluations, rng)
        evaluator.evaluate(poses[0], full=True)  # compiled kernels loaded
        best = np.inf
        for _ in range(args.repeat):
            start = time.process_time()
            results = [evaluator.evaluate(pose, full=True) for pose in poses]
            best = min(best, time.process_time() - start)
        cost = 1e6 * best / args.evaluations
        base = cost if base is None else base
        feasible = sum(result.feasible for result in results)
        print(f"| {name} | {cost:,.0f} | {cost / base:.1f}x | {feasible}/{args.evaluations} |")
        runs = [time_per_test(evaluator, poses) for _ in range(args.repeat)]
        per_test[name] = {test: min(run[test] for run in runs) for test in runs[0]}
    names = list(per_test)
    print("\nCPU us per full evaluation spent in each test (mean, best run):\n")
    print("| test | " + " | ".join(names) + " |")
    print("|------|" + "|".join("-" * (len(n) + 2) for n in names) + "|")
    tests = dict.fromkeys(test for costs in per_test.values() for test in costs)
    for test in [*tests, "sum"]:
        cells_us = [
            sum(per_test[n].values()) if test == "sum" else per_test[n].get(test, 0.0)
            for n in names
        ]
        print(f"| {test} | " + " | ".join(f"{1e6 * c:,.0f}" for c in cells_us) + " |")
    ik_table(args.evaluations, rng)


if __name__ == "__main__":
    main()
