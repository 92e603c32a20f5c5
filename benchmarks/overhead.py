"""The optimiser's own time per sample, and its memory, as the sample count grows.

The function is trivial (a few microseconds, measured and subtracted), so what is timed
is the driver's ``ask`` + ``tell``. ``probabilistic`` and ``tree`` run beside ``random``
(the floor: no model at all) and beside ``scipy.spatial.Delaunay(incremental=True)``
adding the probabilistic run's own points one at a time (the cost of the triangulation
alone, done by qhull). Times are CPU time (``time.process_time``) per sample within each
size interval (the marginal cost at that size), in milliseconds. The region searches
run with ``gain_tol=0`` so they never stop on their own. ``tree`` also runs on to
100,000 samples.

    taskset -c 1 python benchmarks/overhead.py [--quick] [--out benchmarks/results/overhead.md]
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import sys
import time
import tracemalloc
from pathlib import Path

import numpy as np
from scipy.spatial import Delaunay, QhullError

sys.path.insert(0, str(Path(__file__).parent))
from provenance import provenance  # noqa: E402
from viewplan.optimize import get_method  # noqa: E402
from viewplan.optimize.delaunay import DelaunayTriangulation  # noqa: E402

SIZES = (100, 500, 1000, 2000, 5000)
TREE_SIZES = (1000, 2000, 10_000, 50_000, 100_000)
DIMS = (2, 3, 6)
METHODS = ("probabilistic", "tree", "random")
OPTIONS = {"probabilistic": {"gain_tol": 0.0}, "tree": {"gain_tol": 0.0}}
SCIPY_TIME_CAP = 20.0  # CPU seconds; the qhull run stops once past this
DRIVER_TIME_CAP = 300.0  # seconds; a timed driver run stops once past this
TREE_TIME_CAP = 600.0  # seconds; the long tree runs
MEMORY_TIME_CAP = 900.0  # seconds; the same under tracemalloc, which slows allocation


def bumpy(x: np.ndarray) -> float:
    """Cheap multimodal function on the unit cube (keeps the search spread out)."""
    return float(np.sum((x - 0.3) ** 2 - 0.05 * np.cos(12.0 * x)))


def seconds_per_call(fun, dim: int, calls: int = 2000) -> float:
    """CPU seconds of one call of ``fun`` at a (dim,) point."""
    x = np.full(dim, 0.5)
    start = time.process_time()
    for _ in range(calls):
        fun(x)
    return (time.process_time() - start) / calls


def driver_times(method: str, dim: int, sizes, seed: int = 0, cap: float = DRIVER_TIME_CAP):
    """Cumulative driver CPU seconds at each size reached, the points, and a stop note.

    Stops at the first size the driver cannot reach: it converged, or its run passed
    ``cap`` seconds.
    """
    driver = get_method(method)([(0.0, 1.0)] * dim, rng=seed, **OPTIONS.get(method, {}))
    fun_cost = seconds_per_call(bumpy, dim)
    checkpoints, points, note = {}, [], ""
    start = time.process_time()
    for size in sizes:
        while len(driver.history) < size and not note:
            asked = driver.ask(1)
            driver.tell(asked, [bumpy(x) for x in asked.x])
            points.extend(asked.x)
            if driver.finished is not None:
                note = f"stopped by itself after {len(driver.history)} samples"
            elif time.process_time() - start > cap:
                note = f"stopped past {cap:.0f} s after {len(driver.history)} samples"
        if len(driver.history) < size:
            break
        checkpoints[size] = time.process_time() - start - fun_cost * len(driver.history)
    return checkpoints, np.array(points), note


def insert_times(points: np.ndarray, sizes) -> dict[int, float]:
    """Cumulative CPU seconds of viewplan's own triangulation inserting ``points`` one at
    a time (the box corners it starts from are skipped), checkpointed like the runs."""
    triangulation = DelaunayTriangulation(np.zeros(points.shape[1]), np.ones(points.shape[1]))
    checkpoints = {}
    start = time.process_time()
    for count, point in enumerate(points, start=1):
        if not np.all((point == 0.0) | (point == 1.0)):
            triangulation.insert(point)
        if count in sizes:
            checkpoints[count] = time.process_time() - start
    return checkpoints


def _initial_simplex_rows(points: np.ndarray) -> list[int]:
    """Rows of d + 2 points in general position to start qhull from.

    The region searches begin with the 2^d box corners, which are cospherical; take the
    origin corner, its d neighbours and the first point off the corners.
    """
    dim = points.shape[1]
    on_corner = np.all((points == 0.0) | (points == 1.0), axis=1)
    wanted = np.vstack([np.zeros(dim), np.eye(dim)])
    rows = [np.flatnonzero(np.all(points == corner, axis=1)) for corner in wanted]
    inner = np.flatnonzero(~on_corner)
    if all(len(r) for r in rows) and len(inner):
        return [int(r[0]) for r in rows] + [int(inner[0])]
    return list(range(dim + 2))


def _qhull_worker(points: np.ndarray, sizes, connection, cap: float) -> None:
    """Send (size, seconds) at each size, then a final (size, note) when stopping early."""
    start = time.process_time()
    first = _initial_simplex_rows(points)
    rest = np.delete(np.arange(len(points)), first)
    triangulation = Delaunay(points[first], incremental=True)
    for added, index in enumerate(rest, start=len(first) + 1):
        try:
            triangulation.add_points(points[index][None])
        except QhullError as error:
            connection.send((added, f"{str(error).splitlines()[0][:90]}... at point {added}"))
            break
        elapsed = time.process_time() - start
        if added in sizes:
            connection.send((added, elapsed))
        if elapsed > cap:
            connection.send((added, f"stopped past {cap:.0f} CPU s after {added} points"))
            break
    connection.close()


def qhull_times(points: np.ndarray, sizes, cap: float) -> tuple[dict[int, float], str]:
    """Cumulative seconds of incremental qhull adding ``points`` one at a time.

    Runs in a child process: qhull can also exit the whole process on precision trouble.
    """
    receiver, sender = multiprocessing.Pipe(duplex=False)
    child = multiprocessing.Process(target=_qhull_worker, args=(points, sizes, sender, cap))
    child.start()
    sender.close()
    checkpoints, note = {}, ""
    while True:
        try:
            size, outcome = receiver.recv()
        except EOFError:
            break
        if isinstance(outcome, str):
            note = outcome
        else:
            checkpoints[size] = outcome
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


def peak_memory(method: str, dim: int, size: int) -> tuple[float, str]:
    """Peak traced MB of a run to ``size`` samples, and its stop note."""
    tracemalloc.start()
    _, _, note = driver_times(method, dim, (size,), cap=MEMORY_TIME_CAP)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak / 2**20, note


def crossover(tree: dict[int, float], probabilistic: dict[int, float], sizes) -> str:
    """Where tree's cost per sample drops below probabilistic's, in words."""
    tree_ms, prob_ms = per_sample_ms(tree, sizes), per_sample_ms(probabilistic, sizes)
    both = [(n, float(t), float(p)) for n, t, p in zip(sizes, tree_ms, prob_ms, strict=True)
            if "—" not in (t, p)]  # fmt: skip
    cheaper = [n for n, t, p in both if t < p]
    if not cheaper:
        return "tree is never cheaper per sample within the sizes measured"
    if len(cheaper) == len(both):
        return f"tree is cheaper per sample at every size measured (n ≤ {both[-1][0]})"
    return f"tree is first cheaper per sample in the interval ending at n = {cheaper[0]}"


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="sizes up to 1,000, no 6D")
    parser.add_argument("--out", type=Path, default=None)
    parser.add_argument("--dims", type=int, nargs="+", default=None)
    parser.add_argument("--sizes", type=int, nargs="+", default=None)
    parser.add_argument("--tree-dims", type=int, nargs="*", default=None)
    parser.add_argument("--tree-sizes", type=int, nargs="+", default=None)
    parser.add_argument("--memory-size", type=int, default=None, help="0: no memory runs")
    parser.add_argument("--memory-dims", type=int, nargs="*", default=None)
    parser.add_argument("--qhull-cap", type=float, default=SCIPY_TIME_CAP, help="CPU seconds")
    parser.add_argument(
        "--no-polish", action="store_true", help="region searches alone (polish=False)"
    )
    args = parser.parse_args(argv)
    if args.no_polish:
        for options in OPTIONS.values():
            options["polish"] = False
    sizes = args.sizes or (SIZES[:3] if args.quick else SIZES)
    dims = args.dims or (DIMS[:2] if args.quick else DIMS)
    memory_dims, memory_size = ((3,), 1000) if args.quick else ((3, 6), 5000)
    if args.memory_size is not None:
        memory_dims, memory_size = (memory_dims if args.memory_size else ()), args.memory_size
    if args.memory_dims is not None:
        memory_dims = tuple(args.memory_dims)
    out = args.out or Path(__file__).parent / "results" / (
        "overhead_quick.md" if args.quick else "overhead.md"
    )

    # compile (or load) the numba kernels untimed; the tree's 2-D run to 5,000 samples
    # also compacts its queue (at ~4,800)
    driver_times("probabilistic", 3, (50,))
    driver_times("tree", 2, (5000,))
    load_before = os.getloadavg()
    header = "| dim | method | " + " | ".join(f"n ≤ {n}" for n in sizes) + " |"
    lines = [header, "|" + "---|" * (len(sizes) + 2)]
    crossovers, notes = [], []
    for dim in dims:
        results = {}
        for method in METHODS:
            results[method], points, note = driver_times(method, dim, sizes)
            if note:
                notes.append(f"- {dim}D {method}: {note}.")
            if method == "probabilistic":
                probabilistic_points = points
            row = per_sample_ms(results[method], sizes)
            lines.append(f"| {dim} | {method} | " + " | ".join(row) + " |")
            print(lines[-1], flush=True)
        ours = " | ".join(per_sample_ms(insert_times(probabilistic_points, sizes), sizes))
        lines.append(f"| {dim} | viewplan insert | {ours} |")
        print(lines[-1], flush=True)
        qhull, note = qhull_times(probabilistic_points, sizes, args.qhull_cap)
        row = " | ".join(per_sample_ms(qhull, sizes))
        lines.append(f"| {dim} | qhull add_points | {row} |")
        print(lines[-1], note, flush=True)
        if note:
            notes.append(f"- {dim}D qhull: {note}.")
        crossovers.append(
            f"- {dim}D: " + crossover(results["tree"], results["probabilistic"], sizes)
        )

    tree_sizes = args.tree_sizes or (() if args.quick else TREE_SIZES)
    tree_dims = dims if args.tree_dims is None else args.tree_dims
    tree_lines = ["| dim | " + " | ".join(f"n ≤ {n}" for n in tree_sizes) + " |"]
    tree_lines.append("|" + "---|" * (len(tree_sizes) + 1))
    for dim in tree_dims if tree_sizes else ():
        checkpoints, _, note = driver_times("tree", dim, tree_sizes, cap=TREE_TIME_CAP)
        tree_lines.append(f"| {dim} | " + " | ".join(per_sample_ms(checkpoints, tree_sizes)) + " |")
        print("tree", tree_lines[-1], note, flush=True)
        if note:
            notes.append(f"- {dim}D tree to {tree_sizes[-1]}: {note}.")

    half = memory_size // 2
    memory = [f"| dim | method | peak MB at {half} | peak MB at {memory_size} | "
              "bytes per sample | note |", "|---|---|---|---|---|---|"]  # fmt: skip
    for dim in memory_dims:
        for method in METHODS:
            low, _ = peak_memory(method, dim, half)
            high, note = peak_memory(method, dim, memory_size)
            per_sample = (high - low) * 2**20 / (memory_size - half)
            memory.append(f"| {dim} | {method} | {low:.1f} | {high:.1f} | {per_sample:.0f} "
                          f"| {note} |")  # fmt: skip
            print(memory[-1], flush=True)
    load_after = os.getloadavg()

    text = [
        "# Optimiser overhead per sample",
        "",
        *provenance("overhead.py", argv),
        f"CPUs this process may run on: {sorted(os.sched_getaffinity(0))}; machine load "
        f"average (1, 5, 15 min) {' / '.join(f'{x:.1f}' for x in load_before)} at the start, "
        f"{' / '.join(f'{x:.1f}' for x in load_after)} at the end.",
        "",
        "Milliseconds of driver CPU time (time.process_time; ask + tell, function cost "
        "subtracted) per sample, "
        "averaged over the samples of each size interval (e.g. the column n ≤ 1000 covers "
        "samples 501..1000), one run, seed 0, unit cube, options "
        f"{OPTIONS}. viewplan insert: the triangulation alone "
        "(`DelaunayTriangulation.insert`, numba kernels) inserting the probabilistic run's "
        "points one at a time, no walk hint. qhull add_points: scipy's incremental "
        "Delaunay adding the probabilistic run's points one at a time (stopped once past "
        f"{args.qhull_cap:.0f} CPU s in total; — = not reached). A driver run stops past "
        f"{DRIVER_TIME_CAP:.0f} s, or when it converges; later sizes show —.",
        "",
        *lines,
        "",
        *notes,
        "",
        f"## tree up to {tree_sizes[-1] if tree_sizes else '—'} samples",
        "",
        "Milliseconds of driver CPU time per sample in each size interval, as above.",
        "",
        *tree_lines,
        "",
        "## Where tree overtakes probabilistic",
        "",
        *crossovers,
        "",
        f"## Peak traced memory at {half} and {memory_size} samples",
        "",
        "tracemalloc peak (Python and numpy allocations) of one run to each size; bytes "
        "per sample: the growth between the two over the samples added. The "
        "triangulation's arrays are numpy arrays (traced), its kernels' scratch is small "
        "and freed per insertion (numba's allocator, not traced); arrays that double when "
        "full make the growth step-wise, so the figure is indicative.",
        "",
        *memory,
        "",
    ]
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text("\n".join(text))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
