"""Evaluator speed on a realistic workcell: full cascades per second, time per test,
and the vectorised cheap-stage batch path's candidates per second (one core).

Workcell: two puma560 arms (the camera on one, the other parked over the table), ten
obstacles (table, a four-walled tray, a fixture, two posts, a sphere, a cylinder and a
shelf), an inspection task on the table, a floor clipping plane. Candidates are
upright look-at views of the task from 0.3-1.2 m, so most pass the cheap stages and
run the image and collision tests.

Rates are per CPU second of this process (``time.process_time``), so other work on a
shared machine inflates them less than wall-clock rates would; each is the best of
``--repeat`` runs (as timeit does), and the wall-clock rate of that run is printed too.

    python benchmarks/evaluator.py [--demo] [--evaluations N] [--batch N] [--repeat R] [--seed S]
"""

from __future__ import annotations

import argparse
import cProfile
import functools
import pstats
import time
from collections import defaultdict

import numpy as np

from viewplan.evaluation.evaluator import Evaluator
from viewplan.geometry import polygons, projection
from viewplan.geometry.transforms import look_at
from viewplan.scene.io import demo_scene, scene_from_dict


def box(name, xyz, size, **extra):
    return {"name": name, "pose": {"xyz": xyz}, "box": {"size": size}, **extra}


WORKCELL = {
    "name": "benchmark workcell",
    "camera": {
        "robot": "left",
        "horizontal_fov": 0.8,
        "image_size": [640, 480],
        "camera_to_flange": {"xyz": [0.0, 0.0, 0.06]},
        "lens": {"focus_distance": 0.7},
    },
    "robots": [
        {"name": "left", "model": "puma560", "base": {"xyz": [-0.6, 0.0, 0.0]}},
        {
            "name": "right",
            "model": "puma560",
            "base": {"xyz": [0.9, 0.0, 0.0]},
            "joints": [2.6, 1.2, -2.6, 0.0, 0.6, 0.0],
        },
    ],
    "obstacles": [
        box("table", [0.0, 0.0, -0.025], [2.0, 1.2, 0.05], occludes=False),
        box("tray.wall_-x", [-0.05, 0.0, 0.06], [0.01, 0.3, 0.12]),
        box("tray.wall_+x", [0.25, 0.0, 0.06], [0.01, 0.3, 0.12]),
        box("tray.wall_-y", [0.1, -0.15, 0.06], [0.3, 0.01, 0.12]),
        box("tray.wall_+y", [0.1, 0.15, 0.06], [0.3, 0.01, 0.12]),
        box("fixture", [0.3, -0.35, 0.1], [0.15, 0.1, 0.2]),
        box("post", [-0.1, 0.4, 0.25], [0.04, 0.04, 0.5]),
        {"name": "lamp", "pose": {"xyz": [0.4, 0.35, 0.6]}, "sphere": {"radius": 0.06}},
        {
            "name": "drum",
            "pose": {"xyz": [-0.3, -0.4, 0.15]},
            "cylinder": {"radius": 0.1, "length": 0.3},
        },
        box("shelf", [0.1, 0.55, 0.45], [0.6, 0.1, 0.02]),
    ],
    "workspace": [{"normal": [0.0, 0.0, 1.0], "offset": 0.05}],
    "task": {"type": "inspection", "frame": {"xyz": [0.1, 0.0, 0.05]}, "box": [0.08, 0.08, 0.06]},
}


def candidates(evaluator: Evaluator, count: int, rng: np.random.Generator) -> np.ndarray:
    """(count, 4, 4) upright views of the task origin from 0.3-1.2 m, above the table."""
    origin = evaluator.workcell.task_origin
    direction = rng.normal(size=(count, 3))
    direction[:, 2] = np.abs(direction[:, 2]) + 0.3
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    eyes = origin + direction * rng.uniform(0.3, 1.2, (count, 1))
    return look_at(eyes, np.broadcast_to(origin, eyes.shape))


def timed(run, repeat: int = 1):
    """((CPU seconds, wall seconds), result) of the fastest of ``repeat`` ``run()``s."""
    best = None
    for _ in range(repeat):
        cpu, wall = time.process_time(), time.perf_counter()
        result = run()
        seconds = (time.process_time() - cpu, time.perf_counter() - wall)
        best = seconds if best is None or seconds[0] < best[0] else best
    return best, result


def time_per_test(evaluator: Evaluator, cam2world: np.ndarray) -> dict[str, float]:
    """Mean CPU seconds per call of each test over full evaluations of ``cam2world``."""
    spent: dict[str, float] = defaultdict(float)
    tests = evaluator.tests
    evaluator.tests = [_Timed(test, spent) for test in tests]
    try:
        for pose in cam2world:
            evaluator.evaluate(pose, full=True)
    finally:
        evaluator.tests = tests
    return {name: seconds / len(cam2world) for name, seconds in spent.items()}


def time_per_test_many(evaluator: Evaluator, cam2world: np.ndarray) -> dict[str, float]:
    """Mean CPU seconds per evaluation of ``evaluate_many(cam2world, full=True)`` in
    each test it calls per candidate (the image and collision tests), and the rest:
    the vectorised stages (IK and the cheap tests on the whole batch) plus the
    cascade's bookkeeping."""
    spent: dict[str, float] = defaultdict(float)
    tests = evaluator.tests
    evaluator.tests = [test if test.vectorised else _Timed(test, spent) for test in tests]
    try:
        start = time.process_time()
        evaluator.evaluate_many(cam2world, full=True)
        total = time.process_time() - start
    finally:
        evaluator.tests = tests
    spent["batch stages + bookkeeping"] = total - sum(spent.values())
    spent["total"] = total
    return {name: seconds / len(cam2world) for name, seconds in spent.items()}


class _Timed:
    """A view test that adds the seconds each call takes to ``spent[name]``."""

    def __init__(self, test, spent):
        self._test, self._spent = test, spent

    def __getattr__(self, attribute):
        return getattr(self._test, attribute)

    def __call__(self, context):
        start = time.process_time()
        result = self._test(context)
        self._spent[self.name] += time.process_time() - start
        return result


def compiled_kernels() -> set[tuple[str, str]]:
    """(file name ending, function name) of the numba kernels of the image tests."""
    from numba.core.registry import CPUDispatcher

    kernels = set()
    for module in (polygons, projection):
        for name, value in vars(module).items():
            if isinstance(value, CPUDispatcher):
                kernels.add((module.__file__ or "", name))
    return kernels


def floor_per_evaluation(evaluator: Evaluator, cam2world: np.ndarray) -> dict[str, float]:
    """CPU seconds per full evaluation of ``evaluate_many(cam2world, full=True)`` spent
    in compiled work: the numba kernels of the image tests (polygons, projection; their
    own time under the profiler, which numba's dispatcher reports), the own time of
    shapely's API functions (they only check arguments and call GEOS; its
    ``decorators`` wrapper excluded; drawing only, ~0 here) and of the two methods of
    :class:`~viewplan.geometry.collision.CollisionWorld` that call fcl (``check``,
    ``self_contacts``). This is the floor no Python around that work can beat.
    Measured with cProfile (whose overhead falls on the Python frames; the profiled
    total is reported beside it)."""
    kernels = compiled_kernels()
    profile = cProfile.Profile(time.process_time)
    start = time.process_time()
    profile.runcall(evaluator.evaluate_many, cam2world, full=True)
    total = time.process_time() - start
    floor = {"kernels (numba)": 0.0, "shapely (GEOS)": 0.0, "fcl": 0.0}
    for (filename, _, function), (_, _, own, _, _) in pstats.Stats(profile).stats.items():
        if (filename, function) in kernels:
            floor["kernels (numba)"] += own
        elif "/shapely/" in filename and not filename.endswith("decorators.py"):
            floor["shapely (GEOS)"] += own
        elif filename.endswith("geometry/collision.py") and function in ("check", "self_contacts"):
            floor["fcl"] += own
    floor["profiled total"] = total
    return {name: seconds / len(cam2world) for name, seconds in floor.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--evaluations", type=int, default=2000)
    parser.add_argument("--batch", type=int, default=100_000)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--demo", action="store_true", help="the demo scene, not WORKCELL")
    parser.add_argument(
        "--urdf-arms",
        action="store_true",
        help="also the built-in, UR5, Panda and IRB 2400 table cells (benchmarks/urdf_arms.py)",
    )
    args = parser.parse_args()
    rng = np.random.default_rng(args.seed)
    start = time.perf_counter()
    evaluator = Evaluator(demo_scene() if args.demo else scene_from_dict(WORKCELL))
    print(f"build: {1e3 * (time.perf_counter() - start):.1f} ms")

    poses = candidates(evaluator, args.evaluations, rng)
    evaluator.evaluate_many(poses[:50], full=True)  # warm up
    (cpu, wall), evaluations = timed(lambda: evaluator.evaluate_many(poses, full=True), args.repeat)
    feasible = sum(e.feasible for e in evaluations)
    print(
        f"evaluate_many, full cascade (full=True, all 10 tests): {args.evaluations / cpu:,.0f} "
        f"evaluations/s per CPU second ({1e6 * cpu / args.evaluations:.0f} us each; wall "
        f"{args.evaluations / wall:,.0f}/s); {feasible} of {args.evaluations} feasible"
    )
    (cpu, wall), _ = timed(
        lambda: [evaluator.evaluate(pose, full=True) for pose in poses], args.repeat
    )
    print(
        f"evaluate one at a time, full cascade: {args.evaluations / cpu:,.0f} evaluations/s "
        f"per CPU second ({1e6 * cpu / args.evaluations:.0f} us each; wall "
        f"{args.evaluations / wall:,.0f}/s)"
    )
    (cpu, wall), _ = timed(lambda: evaluator.evaluate_many(poses), args.repeat)
    rate = args.evaluations / cpu
    print(f"evaluate_many with early discard: {rate:,.0f} evaluations/s per CPU second")

    floor = floor_per_evaluation(evaluator, poses[:1000])
    raw = floor["kernels (numba)"] + floor["shapely (GEOS)"] + floor["fcl"]
    print(
        "floor: compiled (numba kernels, GEOS, fcl) work inside evaluate_many(full=True), "
        "CPU us per evaluation: "
        + ", ".join(f"{name} {1e6 * seconds:.0f}" for name, seconds in floor.items())
        + f"; floor {1e6 * raw:.0f} us = {1 / raw:,.0f} evaluations/s at most"
    )
    print(
        "time per test in evaluate_many(full=True) (CPU us per evaluation, mean over 2000, "
        "best run):"
    )
    runs = [time_per_test_many(evaluator, poses) for _ in range(args.repeat)]
    for name in runs[0]:
        print(f"  {name:28s} {1e6 * min(run[name] for run in runs):8.1f}")
    print("time per test in evaluate (CPU us per call, mean over 500 full cascades, best run):")
    runs = [time_per_test(evaluator, poses[:500]) for _ in range(args.repeat)]
    for name in runs[0]:
        mean = min(run[name] for run in runs)
        print(f"  {name:12s} {1e6 * mean:8.1f}")

    batch = candidates(evaluator, args.batch, rng)
    evaluator.evaluate_batch(batch[:1000])  # warm up
    (cpu, wall), _ = timed(lambda: evaluator.evaluate_batch(batch), args.repeat)
    print(
        f"batch path (cheap stages, {args.batch:,} candidates in one call): "
        f"{args.batch / cpu:,.0f} candidates/s per CPU second (wall {args.batch / wall:,.0f}/s)"
    )
    if args.urdf_arms:
        urdf_rows(min(args.evaluations, 500), args.repeat, rng)


def urdf_rows(count: int, repeat: int, rng: np.random.Generator) -> None:
    """evaluate_many(full=True) on the table cells of benchmarks/urdf_arms.py (the
    built-in puma560 and the vendored URDF arms), ``count`` look-at views each: CPU us
    per evaluation and the ratio to the built-in arm."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
    from benchmarks.urdf_arms import ARMS, builtin_cell
    from tests.robots.published import table_cell

    cells = {"puma560 (built-in)": builtin_cell()} | {arm: table_cell(arm) for arm in ARMS}
    print(f"URDF arms on a table, evaluate_many(full=True), {count} views each:")
    base = None
    for name, cell in cells.items():
        evaluator = Evaluator(scene_from_dict(cell))
        poses = candidates(evaluator, count, rng)
        evaluator.evaluate_many(poses[:10], full=True)  # warm up
        run = functools.partial(evaluator.evaluate_many, poses, full=True)
        (cpu, _), evaluations = timed(run, repeat)
        cost = 1e6 * cpu / count
        base = cost if base is None else base
        feasible = sum(e.feasible for e in evaluations)
        print(f"  {name:20s} {cost:6.0f} us each ({cost / base:.1f}x); {feasible}/{count} feasible")


if __name__ == "__main__":
    main()
