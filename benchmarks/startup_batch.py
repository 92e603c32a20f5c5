"""Start-up CPU of the command line, where the demo's CPU goes, batch throughput.

    PYTHONPATH=src python benchmarks/startup_batch.py [--plans 6] [--repeats 5]
        [--out benchmarks/results/startup_batch.md]

Start-up: CPU (user + sys) of fresh processes ``viewplan --version``, ``viewplan
methods`` and ``viewplan demo --out DIR --quiet`` (the whole process, three pictures and
result.json), beside ``python -c pass`` and a bare import of the third-party packages
the demo needs (:data:`FLOOR_IMPORTS`), median and minimum of --repeats runs, each
pinned to core 1 (``taskset -c 1``) when taskset exists. Breakdown: a fresh pinned
process doing what ``viewplan demo --out`` does, phase by phase (``time.process_time``):
imports, scene load, the search (``run_search``: evaluator build, feasibility probe, 250
evaluations, and the first call of each compiled kernel, which loads it from numba's
cache), the same search again in the same process (its warm cost; the difference is the
kernel loading), the pictures.
Batch: wall time of ``viewplan batch`` over --plans variants of the demo (task moved by 1
cm steps, 250 evaluations each, pictures written) with 1 and 2 local workers, as plans
per minute (not pinned: 2 workers need both cores). Numba's cache is warmed first.
"""

from __future__ import annotations

import argparse
import datetime
import os
import platform
import resource
import shlex
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

PHASES = """
import shutil, sys, time
clock = time.process_time
marks = [("interpreter start", clock())]
import viewplan.cli, viewplan.planner, viewplan.render.outputs
import viewplan.evaluation.evaluator, viewplan.optimize.probabilistic
marks.append(("imports", clock()))
import viewplan
from viewplan.planner import resolve_search, run_search
from viewplan.render.outputs import write_plan
scene = viewplan.demo_scene()
choice = resolve_search(scene)
marks.append(("scene load", clock()))
plan = run_search(scene, choice)
marks.append(("search, first in the process", clock()))
write_plan(plan, scene, sys.argv[1])
marks.append(("three pictures + result.json", clock()))
run_search(scene, choice)
marks.append(("search again (warm)", clock()))
previous = 0.0
for label, mark in marks:
    print(f"{label}\\t{mark - previous:.3f}")
    previous = mark
"""

#: The third-party packages the demo imports (and cannot do without): the floor of its
#: imports, measured beside it.
FLOOR_IMPORTS = (
    "numpy, scipy.spatial, shapely, fcl, yaml, pydantic, trimesh, numba, matplotlib.figure, "
    "matplotlib.backends.backend_agg"
)


def pinned(command: list[str]) -> list[str]:
    return (["taskset", "-c", "1"] if shutil.which("taskset") else []) + command


def child_cpu(command: list[str]) -> float:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--plans", type=int, default=6)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--out", default="benchmarks/results/startup_batch.md")
    args = parser.parse_args()
    python = [sys.executable, "-m", "viewplan"]
    load_before = os.getloadavg()
    startup, phases, batches = [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        subprocess.run([*python, "demo", "--quiet"], check=True, stdout=subprocess.DEVNULL)
        for label, command in (
            ("python -c pass", [sys.executable, "-c", "pass"]),
            (
                f"python -c 'import {FLOOR_IMPORTS}'",
                [sys.executable, "-c", f"import {FLOOR_IMPORTS}"],
            ),
            ("viewplan --version", [*python, "--version"]),
            ("viewplan methods", [*python, "methods"]),
            (
                "viewplan demo --out DIR --quiet",
                [*python, "demo", "--out", f"{tmp}/demo", "--quiet"],
            ),
        ):
            cpu = [child_cpu(pinned(command)) for _ in range(args.repeats)]
            startup.append((label, statistics.median(cpu), min(cpu)))

        runs = []
        for i in range(args.repeats):
            command = pinned([sys.executable, "-c", PHASES, f"{tmp}/phases{i}"])
            text = subprocess.run(command, check=True, capture_output=True, text=True).stdout
            runs.append([line.split("\t") for line in text.strip().splitlines()])
        for k, (label, _) in enumerate(runs[0]):
            values = [float(run[k][1]) for run in runs]
            phases.append((label, statistics.median(values), min(values)))

        import viewplan
        from viewplan.scene.io import dump_scene

        folder = Path(tmp) / "cells"
        folder.mkdir()
        text = dump_scene(viewplan.demo_scene())
        for i in range(args.plans):
            x = 0.3 + 0.01 * i
            (folder / f"cell{i}.yaml").write_text(
                text.replace("xyz: [0.3, -0.2, 0.08]", f"xyz: [{x:.2f}, -0.2, 0.08]")
            )
        for workers in (1, 2):
            out = Path(tmp) / f"batch{workers}"
            start = time.perf_counter()
            command = [*python, "batch", str(folder), "--workers", str(workers), "--quiet"]
            subprocess.run([*command, "--out", str(out)], check=True, stdout=subprocess.DEVNULL)
            wall = time.perf_counter() - start
            batches.append((workers, 60 * args.plans / wall, wall))
    load_after = os.getloadavg()
    demo_median = startup[-1][1]
    steps = sum(median for label, median, _ in phases if label != "search again (warm)")
    commit = subprocess.run(
        ["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True
    ).stdout.strip()
    lines = [
        "# Start-up, demo CPU breakdown, batch throughput",
        "",
        f"Command: `PYTHONPATH=src python {' '.join(shlex.quote(a) for a in sys.argv)}`  ",
        f"Commit {commit}, {datetime.datetime.now():%Y-%m-%d %H:%M}, Python "
        f"{platform.python_version()}, {os.cpu_count()} cores shared with other jobs; load "
        f"average (1 min) {load_before[0]:.1f} before, {load_after[0]:.1f} after: CPU times "
        "grow under load (shared caches), wall times more so.",
        "",
        f"Fresh processes, CPU = user + sys, {args.repeats} runs, pinned to core 1:",
        "",
        "| command | median CPU (s) | min CPU (s) |",
        "|---|---:|---:|",
        *(f"| `{label}` | {median:.2f} | {low:.2f} |" for label, median, low in startup),
        "",
        "Where `viewplan demo --out DIR` spends its CPU (a fresh process doing the same "
        f"steps, process_time per phase, median and min of {args.repeats}):",
        "",
        "| phase | median (s) | min (s) |",
        "|---|---:|---:|",
        *(f"| {label} | {median:.3f} | {low:.3f} |" for label, median, low in phases),
        "",
        "The first search includes the evaluator build, the feasibility probe and loading "
        "each numba kernel from the on-disk cache; 'search again' is the same search "
        "warm, so their difference is the one-off kernel loading.",
        "",
        f"The demo's median CPU minus these phases' medians (without 'search again'): "
        f"{demo_median - steps:.2f} s: what the command does beyond these steps (argument "
        "parsing, printing the result, the exit) plus the drift between the two sets of "
        "runs.",
        "",
        f"`viewplan batch` of {args.plans} demo variants (250 evaluations each, pictures "
        "written), wall time, not pinned:",
        "",
        "| workers | plans per minute | wall (s) |",
        "|---:|---:|---:|",
        *(f"| {workers} | {rate:.1f} | {wall:.1f} |" for workers, rate, wall in batches),
    ]
    Path(args.out).write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
