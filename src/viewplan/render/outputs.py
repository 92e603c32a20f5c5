"""Write a plan's output files all-or-nothing: result.json and the three pictures.

Everything is written into a fresh hidden directory beside ``out`` (same filesystem)
and moved into place only once every file exists. A missing ``out`` is created by one
directory rename; in an existing one the files viewplan manages (:data:`MANAGED_FILES`)
are replaced as a set: the previous ones are set aside, the new ones moved in, and on
any error (Ctrl-C included) the previous set is put back. So ``out`` holds either the
previous run's files or this run's, never a mix, and no stale file of an earlier run
(a ``report.html`` without ``--html``) survives beside new pictures.
"""

from __future__ import annotations

import errno
import json
import os
import shutil
import tempfile
import time
from pathlib import Path

from viewplan.errors import OutputError
from viewplan.interrupts import deferred_interrupts
from viewplan.render.convergence import render_convergence
from viewplan.render.figures import save_figure
from viewplan.render.predicted import render_predicted
from viewplan.render.scene_view import render_scene
from viewplan.render.solids import scene_solids

OUTPUT_FILES = ("result.json", "predicted.png", "scene.png", "convergence.png")
#: Picture names of a view set's views (view1.png, ...), as many as views, at most 99.
VIEW_PICTURES = tuple(f"view{i}.png" for i in range(1, 100))
#: Every file name viewplan writes into an output directory; other files are left alone.
MANAGED_FILES = (*OUTPUT_FILES, "report.html", "evaluation.json", *VIEW_PICTURES, "coverage.png")


def scene_robots(scene) -> dict:
    """Robot name -> RobotModel for every robot of ``scene``."""
    from viewplan.robots import build_robot

    return {spec.name: build_robot(spec, scene) for spec in scene.robots}


def task_world_vertices(scene):
    """(n, 3) task region vertices in the world (metres)."""
    from viewplan.scene.presets import task_vertices

    return task_vertices(scene.task, scene)


def write_pictures(scene, evaluation, directory, *, plan=None, robots=None):
    """Write predicted.png, scene.png (and convergence.png if ``plan``) into ``directory``
    for a full ``evaluation``; ``robots`` (name -> RobotModel, e.g. the evaluator's
    ``workcell.robots``) are drawn, built from the scene only when not given."""
    directory = Path(directory)
    robots = scene_robots(scene) if robots is None else robots
    solids = scene_solids(scene, robots, evaluation.joints)
    task_world = task_world_vertices(scene)
    track = path_track(scene, robots, plan)
    save_figure(
        render_predicted(scene, evaluation, solids, task_world), directory / "predicted.png"
    )
    scene_figure = render_scene(scene, evaluation.cam2world, solids, task_world, path_track=track)
    save_figure(scene_figure, directory / "scene.png")
    if plan is not None:
        runs = {f"{plan.method} (seed {plan.seed})": (plan.history_f, plan.history_seconds)}
        title = f"Search convergence: {plan.space} space, scene '{plan.scene_name}'"
        figure = render_convergence(runs, infeasible=scene.evaluator.infeasible, title=title)
        save_figure(figure, directory / "convergence.png")


def path_track(scene, robots: dict, plan):
    """(n, 3) camera centres (m) along ``plan.path``, or ``None`` without a path."""
    if plan is None or getattr(plan, "path", None) is None:
        return None
    cam2flange = scene.camera.camera_to_flange.matrix()
    return plan.path.camera_track(robots[scene.camera.robot], cam2flange)


def write_report(plan, scene, directory, robots=None) -> Path:
    """Write the self-contained report.html for ``plan`` into ``directory``, which
    already holds its pictures (they are embedded)."""
    from viewplan.render.report import report_html
    from viewplan.render.viewer import viewer_data

    robots = scene_robots(scene) if robots is None else robots
    solids = scene_solids(scene, robots, plan.evaluation.joints)
    track = path_track(scene, robots, plan)
    data = viewer_data(scene, solids, plan.cam2world, task_world_vertices(scene), track)
    page = Path(directory) / "report.html"
    page.write_text(report_html(plan, data, directory))
    return page


def write_plan(plan, scene, out, *, html: bool = False, robots=None) -> list[Path]:
    """Write :data:`OUTPUT_FILES` for ``plan`` into ``out`` (created if missing), and
    ``report.html`` (self-contained: 3-D view, pictures embedded) beside them if
    ``html``; other :data:`MANAGED_FILES` are removed.
    ``robots``: as :func:`write_pictures`; by default the ones the plan's evaluator built.

    Raises OSError if ``out`` cannot be created or written; ``out`` is then as before.
    """

    robots = plan.robots if robots is None else robots

    def write(staging: Path) -> None:
        (staging / "result.json").write_text(plan.to_json() + "\n")
        write_pictures(scene, plan.evaluation, staging, plan=plan, robots=robots)
        if html:
            write_report(plan, scene, staging, robots)

    return _publish(out, OUTPUT_FILES + (("report.html",) if html else ()), write)


def write_files(files: dict[str, bytes], out) -> list[Path]:
    """Write ``files`` (name -> bytes, names from :data:`MANAGED_FILES`) into ``out`` as
    one set, all-or-nothing (see :func:`write_plan`)."""

    def write(staging: Path) -> None:
        for name, data in files.items():
            (staging / name).write_bytes(data)

    return _publish(out, tuple(files), write)


def write_evaluation(evaluation, scene, out, *, robots=None) -> list[Path]:
    """Write evaluation.json, predicted.png and scene.png for one full evaluation into
    ``out``; other :data:`MANAGED_FILES` are removed (see :func:`write_plan`).
    ``robots``: as :func:`write_pictures`."""

    def write(staging: Path) -> None:
        text = json.dumps(evaluation.to_dict(), indent=2, default=float)
        (staging / "evaluation.json").write_text(text + "\n")
        write_pictures(scene, evaluation, staging, robots=robots)

    return _publish(out, ("evaluation.json", "predicted.png", "scene.png"), write)


def write_view_set(view_set, scene, out, *, robots=None) -> list[Path]:
    """Write a view set's result.json, one predicted image per view (``view<i>.png``, of
    the task the view serves, else the one it was aimed at) and, for a mesh task,
    coverage.png; other :data:`MANAGED_FILES` are removed (see :func:`write_plan`)."""
    from viewplan.render.coverage import render_coverage
    from viewplan.scene.shapes import task_mesh

    if len(view_set.views) > len(VIEW_PICTURES):
        raise ValueError(f"at most {len(VIEW_PICTURES)} view pictures")
    names = ["result.json"] + [f"view{i + 1}.png" for i in range(len(view_set.views))]
    mesh_tasks = [i for i, task in enumerate(scene.task_list()) if task.mesh is not None]
    if mesh_tasks:
        names.append("coverage.png")

    def write(staging: Path) -> None:
        (staging / "result.json").write_text(view_set.to_json() + "\n")
        models = scene_robots(scene) if robots is None else robots
        for index, view in enumerate(view_set.views):
            task = view_set.task_for_view(index)
            task_scene = scene.for_task(task)
            solids = scene_solids(task_scene, models, view.joints)
            title = f"view {index + 1}: task {view_set.task_names[task]!r}"
            figure = render_predicted(
                task_scene, view.evaluations[task], solids, task_world_vertices(task_scene)
            )
            figure.suptitle(title)
            save_figure(figure, staging / f"view{index + 1}.png")
        if mesh_tasks:
            task = mesh_tasks[0]
            task_scene = scene.for_task(task)
            mesh = task_mesh(task_scene.task, task_scene)
            mesh.apply_transform(task_scene.task.frame.matrix())
            counts = sum(view.seen[task].astype(int) for view in view_set.views)
            cameras = [view.cam2world for view in view_set.views]
            save_figure(render_coverage(mesh.triangles, counts, cameras), staging / "coverage.png")

    return _publish(out, tuple(names), write)


def _publish(out, names, write) -> list[Path]:
    """Run ``write(staged)`` in a fresh hidden directory beside ``out``, then put
    ``names`` in ``out`` as the whole managed set; the staging directory is always
    removed."""
    given = str(out)
    out = check_out(out)
    staging = None
    try:
        if out.exists() and not out.is_dir():
            raise NotADirectoryError(errno.ENOTDIR, os.strerror(errno.ENOTDIR), given)
        out.parent.mkdir(parents=True, exist_ok=True)
        remove_stale_staging(out)
        with deferred_interrupts():  # made with its owner file and known to `finally`
            staging = Path(tempfile.mkdtemp(prefix=_staging_prefix(out), dir=out.parent))
            (staging / OWNER_FILE).write_text(f"{os.getpid()}\n")
        staged = staging / "new"
        staged.mkdir()
        write(staged)
        if out.is_dir():
            _swap_in(staged, out, names, staging / "previous")
        else:
            os.rename(staged, out)
    except OSError as error:
        if isinstance(error, OutputError):
            raise
        what = "" if staging is None else "cannot write: "
        raise OutputError(f"--out {given}: {what}{error.strerror or error}") from None
    finally:
        if staging is not None:
            with deferred_interrupts():  # a signal here would leave half a staging folder
                shutil.rmtree(staging, ignore_errors=True)
    return [out / name for name in names]


#: File in a staging folder holding the writing process's id.
OWNER_FILE = "owner.pid"
#: A staging folder without an owner file is stale after this many seconds.
STALE_AFTER = 60.0


def check_out(out) -> Path:
    """``out`` as a Path; refuses ``''`` (the current folder's files would be
    replaced) and the filesystem root (OutputError naming ``--out``)."""
    text = str(out)
    if text.strip() == "":
        raise OutputError("--out '': give a folder name (an empty name means no folder)")
    path = Path(text).expanduser()
    resolved = path.absolute()
    if resolved.parent == resolved or Path(os.path.normpath(resolved)) == Path(resolved.anchor):
        raise OutputError(f"--out {text}: refusing to write into the filesystem root")
    return path


def _staging_prefix(out: Path) -> str:
    return f".{out.name}.viewplan-"


def remove_stale_staging(out: Path) -> list[Path]:
    """Remove staging folders beside ``out`` left by killed runs (SIGKILL, power loss):
    those whose owner process is gone, or without an owner file after STALE_AFTER
    seconds. A live run's staging folder is left alone. Returns the removed folders."""
    removed = []
    for candidate in out.parent.glob(_staging_prefix(out) + "*"):
        if not candidate.is_dir() or candidate.is_symlink():
            continue
        if _is_stale(candidate):
            shutil.rmtree(candidate, ignore_errors=True)
            removed.append(candidate)
    return removed


def _is_stale(staging: Path) -> bool:
    try:
        pid = int((staging / OWNER_FILE).read_text().strip())
    except (OSError, ValueError):
        try:
            return time.time() - staging.stat().st_mtime > STALE_AFTER
        except OSError:
            return False
    if pid == os.getpid():
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except OSError:
        return False  # exists, owned by someone else
    return False


def _swap_in(staged: Path, out: Path, names, previous: Path) -> None:
    """Replace the :data:`MANAGED_FILES` in ``out`` by ``names`` from ``staged``,
    restoring the previous set (kept in ``previous``) if anything fails."""
    previous.mkdir()
    set_aside, placed = [], []
    try:
        for name in MANAGED_FILES:
            if (out / name).is_file():
                os.replace(out / name, previous / name)
                set_aside.append(name)
        for name in names:
            os.replace(staged / name, out / name)
            placed.append(name)
    except BaseException:
        for name in placed:
            os.replace(out / name, staged / name)
        for name in set_aside:
            os.replace(previous / name, out / name)
        raise
