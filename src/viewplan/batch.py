"""Many plans: a folder or list of scenes, or one scene with many task poses.

Each plan is one job (:class:`Job`) run by :func:`run_job` — in this process, a local
process pool, or a Dask cluster (:func:`run_batch`) — and summarised as one row
(:data:`SUMMARY_FIELDS`). A job's output files (result.json and, unless switched off,
the three pictures) are made where it runs and handed back as bytes, so a caller can
write each plan whole (the command line: one folder per plan, all-or-nothing) and
Dask workers need no shared filesystem. A job that fails (a bad scene file, a hopeless
problem, an unexpected error in one plan, a worker process that died) gives a row with
``feasible`` false and its one-line ``reason``; the others go on. Every job is planned
with the same settings and seed, so a row equals the serial :func:`viewplan.plan` of
its scene.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import pickle
import signal
import tempfile
import time
import warnings
from collections.abc import Callable, Generator, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from viewplan.errors import SceneError, ViewplanError, ViewplanValueError

#: Columns of the summary table (summary.csv, summary.json), in order.
SUMMARY_FIELDS = ("name", "feasible", "badness", "evaluations", "seconds", "reason")
#: Scene files a folder contributes.
SCENE_SUFFIXES = (".yaml", ".yml")
#: Seconds to wait for a Dask scheduler to answer.
CONNECT_TIMEOUT = 10
#: Names a plan's folder may not take (the summary files beside the plan folders).
RESERVED_NAMES = ("summary.csv", "summary.json")
#: A finished job: its summary row and its output files (name -> bytes; None if it failed).
Finished = tuple[dict[str, Any], dict[str, bytes] | None]


@dataclass(frozen=True)
class Job:
    """One plan of a batch.

    name : its row name (unique in the batch).  scene_file : the scene YAML to load, or
    ``None`` when ``scene`` is given.  scene : a loaded ``Scene`` (task variants).
    """

    name: str
    scene_file: str | None = None
    scene: Any = field(default=None, repr=False)


def scene_jobs(sources: list[str]) -> list[Job]:
    """Jobs for scene files: each source a YAML file, a folder (its ``*.yaml``/``*.yml``,
    sorted) or a text list of scene paths (one a line, ``#`` comments, relative to the
    list's folder). Row names are the file stems (made unique with ``-2``, ``-3``...)."""
    files: list[Path] = []
    for source in sources:
        path = Path(source)
        if path.is_dir():
            found = sorted(p for p in path.iterdir() if p.suffix in SCENE_SUFFIXES)
            if not found:
                raise ViewplanValueError(f"{source}: no .yaml scene files in this folder")
            files += found
        elif path.suffix in SCENE_SUFFIXES or not path.exists():
            files.append(path)  # a missing file is one failing row, not the batch's end
        else:
            files += _listed(path)
    names = _unique([p.stem for p in files])
    return [Job(name, scene_file=str(p)) for name, p in zip(names, files, strict=True)]


def _listed(path: Path) -> list[Path]:
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as error:
        raise ViewplanValueError(f"{path}: cannot read the scene list ({error})") from None
    lines = [line.split("#", 1)[0].strip() for line in text.splitlines()]
    return [path.parent / line for line in lines if line]


def task_pose_jobs(scene, poses_file: str) -> list[Job]:
    """One job per task pose: ``poses_file`` is a YAML list of poses (``{xyz, rpy}`` or
    ``{matrix}``, optionally with a ``name``), each replacing ``scene.task.frame``.

    Raises SceneError naming the poses file and the entry for a bad pose.
    """
    import yaml

    from viewplan.scene.io import scene_from_dict

    try:
        entries = yaml.safe_load(Path(poses_file).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError) as error:
        raise SceneError(
            f"cannot read task poses: {' '.join(str(error).split())}", file=poses_file
        ) from None
    if not isinstance(entries, list) or not entries:
        raise SceneError("expected a non-empty YAML list of task poses", file=poses_file)
    data = scene.model_dump(mode="json", by_alias=True, exclude_defaults=True)
    if "task" not in data:
        raise SceneError("task variants need a scene with one task (not tasks)", file=poses_file)
    names, scenes = [], []
    for index, entry in enumerate(entries):
        if not isinstance(entry, dict):
            raise SceneError(
                "a pose must be a mapping {xyz, rpy} or {matrix}", file=poses_file, field=str(index)
            )
        pose = dict(entry)
        name = str(pose.pop("name", f"pose{index + 1}"))
        if name in ("", ".", "..") or "/" in name or "\\" in name:
            raise SceneError(
                f"a pose name must be a plain file name, got {name!r}",
                file=poses_file,
                field=f"{index}.name",
            )
        names.append(name)
        variant = json.loads(json.dumps(data))
        variant["task"]["frame"] = pose
        try:
            scenes.append(scene_from_dict(variant, source=scene.source))
        except SceneError as error:
            raise SceneError(error.message, file=poses_file, field=f"{index}") from None
    return [Job(name, scene=s) for name, s in zip(_unique(names), scenes, strict=True)]


def _unique(names: list[str]) -> list[str]:
    """``names`` made unique with ``-2``, ``-3``...; :data:`RESERVED_NAMES` count as taken."""
    seen: dict[str, int] = dict.fromkeys(RESERVED_NAMES, 1)
    unique = []
    for name in names:
        seen[name] = seen.get(name, 0) + 1
        unique.append(name if seen[name] == 1 else f"{name}-{seen[name]}")
    return unique


def run_job(
    job: Job, options: dict[str, Any], pictures: bool = True, scratch: str | None = None
) -> Finished:
    """Plan ``job`` with :func:`viewplan.plan` ``options``: (summary row, output files or
    ``None`` when it failed). The files are result.json and, if ``pictures``, the
    plan's predicted.png, scene.png and convergence.png, drawn in a temporary folder
    inside ``scratch`` (the system's temporary folder if ``None``). Any error of this
    one plan becomes the row's reason (a user's error as its message, anything else
    with its type), so the batch goes on."""
    import viewplan

    start = time.perf_counter()
    try:
        scene = job.scene if job.scene is not None else viewplan.load_scene(job.scene_file)
        plan = viewplan.plan(scene, **options)
        if plan.stop == "interrupted":  # Ctrl-C here stops the batch, not just this plan
            raise KeyboardInterrupt
        files = plan_files(plan, scene, pictures, scratch)
    except ViewplanError as error:
        return failed_row(job.name, str(error), time.perf_counter() - start), None
    except Exception as error:  # one plan's bug must not end a batch of thousands
        reason = f"unexpected {type(error).__name__}: {error}"
        return failed_row(job.name, reason, time.perf_counter() - start), None
    badness = plan.badness if math.isfinite(plan.badness) else None
    row = dict(name=job.name, feasible=plan.feasible, badness=badness)
    row.update(evaluations=plan.evaluations, seconds=plan.seconds)
    row["reason"] = None if plan.feasible else "no feasible pose found (the least bad reported)"
    return row, files


def failed_row(name: str, reason: str, seconds: float = 0.0) -> dict[str, Any]:
    """The summary row of a plan that gave no result, with a one-line ``reason``."""
    row = dict(name=name, feasible=False, badness=None, evaluations=0)
    row.update(seconds=seconds, reason=" ".join(reason.split()))
    return row


def plan_files(plan, scene, pictures: bool, scratch: str | None = None) -> dict[str, bytes]:
    """A plan's output files, name -> bytes: result.json, and the pictures if asked
    (drawn in a temporary folder inside ``scratch``, see :func:`run_job`)."""
    files = {"result.json": (plan.to_json() + "\n").encode()}
    if pictures:
        from viewplan.render.outputs import write_pictures

        with tempfile.TemporaryDirectory(prefix="viewplan-batch-", dir=scratch) as folder:
            write_pictures(scene, plan.evaluation, folder, plan=plan, robots=plan.robots)
            files.update({path.name: path.read_bytes() for path in sorted(Path(folder).iterdir())})
    return files


def run_batch(
    jobs: list[Job],
    options: dict[str, Any],
    *,
    workers: int = 1,
    scheduler: str | None = None,
    pictures: bool = True,
    on_done: Callable[[dict[str, Any], dict[str, bytes] | None], None] | None = None,
) -> list[dict[str, Any]]:
    """Run every job; the rows in the jobs' order.

    workers : local processes (1: this process) — ignored with ``scheduler``.
    scheduler : a Dask scheduler address (``tcp://host:8786``): jobs go to its workers.
    pictures : also draw each plan's pictures (see :func:`run_job`).
    on_done : called with (row, output files or None) as each job finishes, in this
        process; what it writes is done when the batch is interrupted (Ctrl-C raises
        KeyboardInterrupt here after the local workers are stopped).
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ViewplanValueError(f"workers must be a positive integer, got {workers!r}")
    names = [job.name for job in jobs]
    rows: dict[str, dict[str, Any]] = {}
    with contextlib.closing(_finished(jobs, options, workers, scheduler, pictures)) as finished:
        for row, files in finished:
            rows[row["name"]] = row
            if on_done is not None:
                on_done(row, files)
    return [rows[name] for name in names]


def _finished(jobs, options, workers, scheduler, pictures) -> Generator[Finished]:
    if scheduler is not None:
        yield from _on_dask(jobs, options, scheduler, pictures)
    elif workers == 1:
        for job in jobs:
            yield run_job(job, options, pictures)
    else:
        yield from _in_pool(jobs, options, workers, pictures)


def _in_pool(jobs, options, workers: int, pictures: bool) -> Iterator[Finished]:
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    from viewplan.objective import _context

    with tempfile.TemporaryDirectory(prefix="viewplan-batch-") as spool:
        pool = ProcessPoolExecutor(workers, mp_context=_context(), initializer=_ignore_interrupts)
        futures = {
            pool.submit(_spooled_job, job, options, pictures, spool): job.name for job in jobs
        }
        try:
            for future in as_completed(futures):
                try:
                    yield _unspooled(future.result())
                except BrokenProcessPool:
                    yield failed_row(futures[future], "the worker process died (killed?)"), None
        except BaseException:
            # Ctrl-C (or the caller's error): stop the running plans now, not after them
            # (Python < 3.14 has no public way to end a pool's workers).
            processes = list((getattr(pool, "_processes", None) or {}).values())
            pool.shutdown(wait=False, cancel_futures=True)
            for process in processes:
                process.terminate()
            for process in processes:
                process.join(5)
            pool.shutdown(wait=True)  # its manager thread ends now, not in atexit
            raise
        pool.shutdown()


def _spooled_job(job: Job, options: dict[str, Any], pictures: bool, spool: str) -> str:
    """:func:`run_job` in a pool worker, its result left in a file in folder ``spool``;
    returns that file's path.

    So the worker's message to the pool is a path, a few hundred bytes that one
    ``write(2)`` puts in the result pipe whole. A result itself (three pictures, ~0.5 MB)
    takes many writes; a worker terminated between two of them (Ctrl-C stops the
    running plans) left half a message in the pipe, and the pool's reader thread then
    waited for the rest for ever: the batch hung at exit instead of ending with 130.
    The pictures are drawn inside ``spool`` too: a worker terminated while drawing
    cannot clean up, and the parent removes the whole folder."""
    finished = run_job(job, options, pictures, spool)
    with tempfile.NamedTemporaryFile(dir=spool, suffix=".pickle", delete=False) as file:
        pickle.dump(finished, file, protocol=pickle.HIGHEST_PROTOCOL)
    return file.name


def _unspooled(path: str) -> Finished:
    """The result :func:`_spooled_job` left at ``path``; the file is removed."""
    try:
        with open(path, "rb") as file:
            return pickle.load(file)
    finally:
        Path(path).unlink()


def _ignore_interrupts() -> None:
    """Pool workers leave Ctrl-C (sent to the whole terminal process group) and SIGTERM
    to the parent, which stops them; library warnings are silenced as in the CLI."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    warnings.simplefilter("ignore")


def _on_dask(jobs, options, scheduler: str, pictures: bool) -> Iterator[Finished]:
    from distributed import Client, as_completed

    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT)
    except OSError as error:
        raise ViewplanValueError(f"--scheduler {scheduler}: cannot connect ({error})") from None
    try:
        futures = client.map(run_job, jobs, options=options, pictures=pictures, pure=False)
        for future in as_completed(futures):
            yield future.result()
    finally:
        client.close()


def summary_csv(rows: list[dict[str, Any]]) -> str:
    """The rows as CSV text with a header of :data:`SUMMARY_FIELDS` (empty for None)."""
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=SUMMARY_FIELDS, lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    return buffer.getvalue()


def summary_json(rows: list[dict[str, Any]]) -> str:
    """The rows as a JSON list of objects with :data:`SUMMARY_FIELDS` keys."""
    return json.dumps([{key: row[key] for key in SUMMARY_FIELDS} for row in rows], indent=2)
