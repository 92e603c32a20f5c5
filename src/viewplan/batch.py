"""Many plans: a folder or list of scenes, or one scene with many task poses.

Each plan is one job (:class:`Job`) run by :func:`run_job` — in this process, a local
process pool, or a Dask cluster (:func:`run_batch`) — and summarised as one row
(:data:`SUMMARY_FIELDS`). A job that fails (a bad scene file, a hopeless problem) gives
a row with ``feasible`` false and its one-line ``reason``; the others go on. Every job
is planned with the same settings and seed, so a row equals the serial
:func:`viewplan.plan` of its scene.
"""

from __future__ import annotations

import csv
import io
import json
import math
import time
from collections.abc import Callable, Iterator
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
        names.append(str(pose.pop("name", f"pose{index + 1}")))
        variant = json.loads(json.dumps(data))
        variant["task"]["frame"] = pose
        try:
            scenes.append(scene_from_dict(variant, source=scene.source))
        except SceneError as error:
            raise SceneError(error.message, file=poses_file, field=f"{index}") from None
    return [Job(name, scene=s) for name, s in zip(_unique(names), scenes, strict=True)]


def _unique(names: list[str]) -> list[str]:
    seen: dict[str, int] = {}
    unique = []
    for name in names:
        seen[name] = seen.get(name, 0) + 1
        unique.append(name if seen[name] == 1 else f"{name}-{seen[name]}")
    return unique


def run_job(job: Job, options: dict[str, Any]) -> tuple[dict[str, Any], str | None]:
    """Plan ``job`` with :func:`viewplan.plan` ``options``; (summary row, result.json
    text or ``None`` when it failed). Errors a user can cause become the row's reason."""
    import viewplan

    start = time.perf_counter()
    try:
        scene = job.scene if job.scene is not None else viewplan.load_scene(job.scene_file)
        plan = viewplan.plan(scene, **options)
    except ViewplanError as error:
        row = dict(name=job.name, feasible=False, badness=None, evaluations=0)
        row.update(seconds=time.perf_counter() - start, reason=" ".join(str(error).split()))
        return row, None
    badness = plan.badness if math.isfinite(plan.badness) else None
    row = dict(name=job.name, feasible=plan.feasible, badness=badness)
    row.update(evaluations=plan.evaluations, seconds=plan.seconds)
    row["reason"] = None if plan.feasible else "no feasible pose found (the least bad reported)"
    return row, plan.to_json()


def run_batch(
    jobs: list[Job],
    options: dict[str, Any],
    *,
    workers: int = 1,
    scheduler: str | None = None,
    on_done: Callable[[dict[str, Any], str | None], None] | None = None,
) -> list[dict[str, Any]]:
    """Run every job; the rows in the jobs' order.

    workers : local processes (1: this process) — ignored with ``scheduler``.
    scheduler : a Dask scheduler address (``tcp://host:8786``): jobs go to its workers.
    on_done : called with (row, result.json text or None) as each job finishes.
    """
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ViewplanValueError(f"workers must be a positive integer, got {workers!r}")
    names = [job.name for job in jobs]
    rows: dict[str, dict[str, Any]] = {}
    for row, result in _finished(jobs, options, workers, scheduler):
        rows[row["name"]] = row
        if on_done is not None:
            on_done(row, result)
    return [rows[name] for name in names]


def _finished(jobs, options, workers, scheduler) -> Iterator[tuple[dict, str | None]]:
    if scheduler is not None:
        yield from _on_dask(jobs, options, scheduler)
    elif workers == 1:
        for job in jobs:
            yield run_job(job, options)
    else:
        from concurrent.futures import ProcessPoolExecutor, as_completed

        from viewplan.objective import _context

        with ProcessPoolExecutor(workers, mp_context=_context()) as pool:
            futures = [pool.submit(run_job, job, options) for job in jobs]
            try:
                for future in as_completed(futures):
                    yield future.result()
            except BaseException:
                for future in futures:
                    future.cancel()
                raise


def _on_dask(jobs, options, scheduler: str) -> Iterator[tuple[dict, str | None]]:
    from distributed import Client, as_completed

    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT)
    except OSError as error:
        raise ViewplanValueError(f"--scheduler {scheduler}: cannot connect ({error})") from None
    try:
        futures = client.map(run_job, jobs, options=options, pure=False)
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
