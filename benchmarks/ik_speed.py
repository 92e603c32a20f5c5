"""IK of URDF arms: CPU cost per pose, success rate and accuracy.

Poses: FK of joint vectors uniform within the limits (so every pose is reachable
within the limits). ``ik_batch`` is called one pose at a time, as the evaluator does;
CPU seconds (``time.process_time``), best of ``--repeat`` runs. Success: at least one
valid solution; residual: the largest position (m) and rotation (rad) error of FK of
every valid solution against its pose.

    taskset -c 1 python benchmarks/ik_speed.py [--poses N] [--repeat R]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.robots.helpers import ARM6_URDF, random_joints  # noqa: E402
from tests.robots.published import PUBLISHED  # noqa: E402

from viewplan.robots.numerical_ik import pose_error  # noqa: E402
from viewplan.robots.urdf import UrdfRobot  # noqa: E402


def robots() -> dict[str, UrdfRobot]:
    """The arms measured: the Panda (7R) with numerical IK forced and with its closed
    form (joint 7 sampled), the UR5 with numerical IK forced, and the 6R closed forms
    (UR5, arm6: UR-type; IRB 2400: spherical wrist)."""
    panda, panda_flange, panda_srdf = PUBLISHED["panda"]
    ur5, ur5_flange, ur5_srdf = PUBLISHED["ur5"]
    irb, irb_flange, irb_srdf = PUBLISHED["irb2400"]
    return {
        "panda numerical (closed_form=False)": UrdfRobot(
            panda, flange_link=panda_flange, srdf=panda_srdf, closed_form=False
        ),
        "panda closed form (q7 sampled)": UrdfRobot(
            panda, flange_link=panda_flange, srdf=panda_srdf
        ),
        "ur5 numerical (closed_form=False)": UrdfRobot(
            ur5, flange_link=ur5_flange, srdf=ur5_srdf, closed_form=False
        ),
        "arm6 example (closed form)": UrdfRobot(ARM6_URDF),
        "ur5 closed form": UrdfRobot(ur5, flange_link=ur5_flange, srdf=ur5_srdf),
        "irb2400 closed form": UrdfRobot(irb, flange_link=irb_flange, srdf=irb_srdf),
    }


def measure(robot: UrdfRobot, poses: np.ndarray, repeat: int) -> tuple[float, int, float, float]:
    """(us per pose, successes, worst position error m, worst rotation error rad)."""
    best = np.inf
    for _ in range(repeat):
        start = time.process_time()
        results = [robot.ik_batch(pose[None]) for pose in poses]
        best = min(best, time.process_time() - start)
    successes, position, rotation = 0, 0.0, 0.0
    for pose, (solutions, valid) in zip(poses, results, strict=True):
        found = solutions[0][valid[0]]
        successes += bool(len(found))
        if len(found):
            error = pose_error(np.repeat(pose[None], len(found), 0), robot.flange2world(found))
            position = max(position, float(np.abs(error[:, :3]).max()))
            rotation = max(rotation, float(np.abs(error[:, 3:]).max()))
    return 1e6 * best / len(poses), successes, position, rotation


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=1000)
    parser.add_argument("--repeat", type=int, default=1)
    args = parser.parse_args()
    print("| arm | us per pose (CPU) | solved | worst position error (m) | worst rotation (rad) |")
    print("|-----|-------------------|--------|--------------------------|----------------------|")
    for name, robot in robots().items():
        rng = np.random.default_rng(0)
        poses = robot.flange2world(random_joints(robot, args.poses, rng))
        robot.ik_batch(poses[:1])  # compile / warm up (one-pose signature)
        cost, solved, position, rotation = measure(robot, poses, args.repeat)
        print(f"| {name} | {cost:,.0f} | {solved}/{len(poses)} | {position:.1e} | {rotation:.1e} |")


if __name__ == "__main__":
    main()
