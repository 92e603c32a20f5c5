"""The optimiser's own time per sample, and its memory, as the sample count grows.

The function is trivial (a few microseconds, measured and subtracted), so what is timed
is the driver's ``ask`` + ``tell``. ``probabilistic`` and ``tree`` run beside ``random``
(the floor: no model at all) and beside ``scipy.spatial.Delaunay(incremental=True)``
adding the probabilistic run's own points one at a time (the cost of the triangulation
alone, done by qhull). Times are per sample within each size interval (the marginal
cost at that size), in milliseconds. The region searches run with ``gain_tol=0`` so
they never stop on their own.

    python benchmarks/overhead.py [--quick] [--out benchmarks/results/overhead.md]
"""

from __future__ import annotations

import argparse
import datetime
import multiprocessing
import platform
import shlex
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np
import scipy
from scipy.spatial import Delaunay

from viewplan.optimize import get_method

SIZES = (100, 500, 1000, 2000, 5000)
DIMS = (2, 3, 6)
METHODS = ("probabilistic", "tree", "random")
OPTIONS = {"probabilistic": {"gain_tol": 0.0}, "tree": {"gain_tol": 0.0}}
SCIPY_TIME_CAP = 60.0  # seconds; the qhull run stops at the first size past this


def bumpy(x: np.ndarray) -> float:
    """Cheap multimodal function on the unit cube (keeps the search spread out)."""
    return float(np.sum((x - 0.3) ** 2 - 0.05 * np.cos(12.0 * x)))


def seconds_per_call(fun, dim: int, calls: int = 2000) -> float:
    x = np.full(dim, 0.5)
    start = time.perf_counter()
    for _ in range(calls):
        fun(x)
    return (time.perf_counter() - start) / calls


def driver_times(method: str, dim: int, sizes, seed: int = 0):
    """Cumulative driver seconds at each size reached, and the points evaluated."""
    driver = get_method(method)([(0.0, 1.0)] * dim, rng=seed, **OPTIONS.get(method, {}))
    fun_cost = seconds_per_call(bumpy, dim)
    checkpoints, points = {}, []
    start = time.perf_counter()
    for size in sizes:
        while len(driver.history) < size and driver.finished_message is None:
            xs = driver.ask(1)
            driver.tell(xs, [bumpy(x) for x in xs])
            points.extend(xs)
        if len(driver.history) < size:
            break
        checkpoints[size] = time.perf_counter() - start - fun_cost * len(driver.history)
    return checkpoints, np.array(points)


def _qhull_worker(points: np.ndarray, sizes, connection) -> None:
    dim = points.shape[1]
    start = time.perf_counter()
    # qhull needs d + 2 points in general position to start; the probabilistic search
    # begins with the 2^d box corners (cospherical), so start from the corner at the
    # origin, its d neighbours and the first non-corner point, then add the rest in order.
    first = [0, *(2 ** (dim - 1 - axis) for axis in range(dim)), 2**dim]
    rest = np.delete(np.arange(len(points)), first)
    triangulation = Delaunay(points[first], incremental=True)
    for added, index in enumerate(rest, start=len(first) + 1):
        triangulation.add_points(points[index][None])
        elapsed = time.perf_counter() - start
        if added in sizes:
            connection.send((added, elapsed))
        if elapsed > SCIPY_TIME_CAP:
            connection.send((added, None))
            break
    connection.close()


def qhull_times(points: np.ndarray, sizes) -> tuple[dict[int, float], str]:
    """Cumulative seconds of incremental qhull adding ``points`` one at a time.

    Runs in a child process: qhull can exit the process on precision trouble.
    """
    receiver, sender = multiprocessing.Pipe(duplex=False)
    child = multiprocessing.Process(target=_qhull_worker, args=(points, sizes, sender))
    child.start()
    sender.close()
    checkpoints, note = {}, ""
    while True:
        try:
            size, elapsed = receiver.recv()
        except EOFError:
            break
        if elapsed is None:
            note = f"stopped past {SCIPY_TIME_CAP:.0f} s after {size} points"
        else:
            checkpoints[size] = elapsed
    child.join()
    if child.exitcode != 0:
        note = f"qhull exited the process (status {child.exitcode})"
    return checkpoints, note


def per_sample_ms(checkpoints: dict[int, float], sizes) -> list[str]:
    cells, previous_size, previous_time = [], 0, 0.0
    for size in sizes:
        if size not in checkpoints:
            cells.append("—")
            continue
        elapsed = checkpoints[size] - previous_time
        cells.append(f"{1e3 * elapsed / (size - previous_size):.3f}")
        previous_size, previous_time = size, checkpoints[size]
    return cells


def peak_memory_mb(method: str, dim: int, size: int) -> float:
    tracemalloc.start()
    driver_times(method, dim, (size,))
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak / 2**20


def crossover(tree: dict[int, float], probabilistic: dict[int, float], sizes) -> str:
    """First size whose interval cost per sample is lower for tree than probabilistic."""
    tree_ms, prob_ms = per_sample_ms(tree, sizes), per_sample_ms(probabilistic, sizes)
    for size, t, p in zip(sizes, tree_ms, prob_ms, strict=True):
        if t != "—" and p != "—" and float(t) < float(p):
            return f"first in the interval ending at n = {size}"
    return "not within the sizes measured"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="sizes up to 1,000, no 6D")
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    sizes = SIZES[:3] if args.quick else SIZES
    dims = DIMS[:2] if args.quick else DIMS
    memory_dims, memory_size = ((3,), 1000) if args.quick else ((3, 6), 5000)
    out = args.out or Path(__file__).parent / "results" / (
        "overhead_quick.md" if args.quick else "overhead.md"
    )

    header = "| dim | method | " + " | ".join(f"n ≤ {n}" for n in sizes) + " |"
    lines = [header, "|" + "---|" * (len(sizes) + 2)]
    crossovers, notes = [], []
    for dim in dims:
        results = {}
        for method in METHODS:
            results[method], points = driver_times(method, dim, sizes)
            if method == "probabilistic":
                probabilistic_points = points
            row = per_sample_ms(results[method], sizes)
            lines.append(f"| {dim} | {method} | " + " | ".join(row) + " |")
            print(lines[-1], flush=True)
        qhull, note = qhull_times(probabilistic_points, sizes)
        row = " | ".join(per_sample_ms(qhull, sizes))
        lines.append(f"| {dim} | qhull add_points | {row} |")
        print(lines[-1], note, flush=True)
        if note:
            notes.append(f"- {dim}D qhull: {note}.")
        crossovers.append(
            f"- {dim}D: tree is cheaper per sample than probabilistic "
            + crossover(results["tree"], results["probabilistic"], sizes)
        )

    memory = ["| dim | method | peak MB |", "|---|---|---|"]
    for dim in memory_dims:
        for method in METHODS:
            memory.append(f"| {dim} | {method} | {peak_memory_mb(method, dim, memory_size):.1f} |")
            print(memory[-1], flush=True)

    command = shlex.join(["python", "benchmarks/overhead.py", *(argv or sys.argv[1:])])
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    text = [
        "# Optimiser overhead per sample",
        "",
        f"Command: `{command.strip()}`  ",
        f"Date: {now}; Python {platform.python_version()}, numpy {np.__version__}, "
        f"scipy {scipy.__version__}; 2 cores shared with other jobs (indicative only).",
        "",
        "Milliseconds of driver time (ask + tell, function cost subtracted) per sample, "
        "averaged over the samples of each size interval (e.g. the column n ≤ 1000 covers "
        "samples 501..1000), one run, seed 0, unit cube, options "
        f"{OPTIONS}. qhull add_points: scipy's incremental Delaunay adding the "
        "probabilistic run's points one at a time (stopped once past "
        f"{SCIPY_TIME_CAP:.0f} s in total; — = not reached). A driver that stopped before a "
        "size also shows —.",
        "",
        *lines,
        "",
        *notes,
        "",
        "## Where tree overtakes probabilistic",
        "",
        *crossovers,
        "",
        f"## Peak traced memory at {memory_size} samples (tracemalloc, Python allocations)",
        "",
        *memory,
        "",
    ]
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(text))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
