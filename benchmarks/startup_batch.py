"""Start-up CPU of the command line, the demo's plan time, batch throughput.

    PYTHONPATH=src python benchmarks/startup_batch.py [--plans 6] [--repeats 3]

Start-up: CPU (user + sys) of fresh processes `viewplan --version`, `viewplan methods`
and `viewplan demo --out DIR --quiet` (the whole process, three pictures included),
median of --repeats runs. Plan: CPU of `viewplan.plan(demo_scene())` in this process.
Batch: wall time of `viewplan batch` over --plans variants of the demo (task moved
by 1 cm steps) with 1 and 2 local workers, as plans per minute. Writes a Markdown table
to stdout.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def child_cpu(command: list[str]) -> float:
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--plans", type=int, default=6)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    python = [sys.executable, "-m", "viewplan"]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, extra in (
            ("viewplan --version", ["--version"]),
            ("viewplan methods", ["methods"]),
            ("viewplan demo --out DIR", ["demo", "--out", f"{tmp}/demo", "--quiet"]),
        ):
            cpu = [child_cpu([*python, *extra]) for _ in range(args.repeats)]
            rows.append((label, f"{statistics.median(cpu):.2f} s CPU", f"{min(cpu):.2f}"))

        import viewplan
        from viewplan.scene.io import dump_scene

        scene = viewplan.demo_scene()
        start = time.process_time()
        plan = viewplan.plan(scene)
        rows.append(
            (
                f"plan(demo), {plan.evaluations} evaluations, in process",
                f"{time.process_time() - start:.2f} s CPU",
                "",
            )
        )
        folder = Path(tmp) / "cells"
        folder.mkdir()
        text = dump_scene(scene)
        for i in range(args.plans):
            x = 0.3 + 0.01 * i
            (folder / f"cell{i}.yaml").write_text(
                text.replace("xyz: [0.3, -0.2, 0.08]", f"xyz: [{x:.2f}, -0.2, 0.08]")
            )
        for workers in (1, 2):
            start = time.perf_counter()
            command = [*python, "batch", str(folder), "--workers", str(workers), "--quiet"]
            subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
            wall = time.perf_counter() - start
            rows.append(
                (
                    f"batch of {args.plans} demo variants (250 evals each), {workers} worker(s)",
                    f"{60 * args.plans / wall:.1f} plans/min",
                    f"{wall:.1f} s wall",
                )
            )
    print(f"Machine: {os.cpu_count()} cores, shared with other helpers' jobs.")
    print()
    print("| what | median | other |")
    print("|---|---|---|")
    for row in rows:
        print("| " + " | ".join(row) + " |")


if __name__ == "__main__":
    main()
