"""Write a plan's output files all-or-nothing: result.json and the three pictures.

Everything is written into a fresh hidden directory beside ``out`` and moved into
place only once every file exists, so an error leaves no half-written result.
"""

from __future__ import annotations

import json
import shutil
import tempfile
from pathlib import Path

from viewplan.render.convergence import render_convergence
from viewplan.render.figures import save_figure
from viewplan.render.predicted import render_predicted
from viewplan.render.report import report_html
from viewplan.render.scene_view import render_scene
from viewplan.render.solids import scene_solids

OUTPUT_FILES = ("result.json", "predicted.png", "scene.png", "convergence.png")


def scene_robots(scene) -> dict:
    """Robot name -> RobotModel for every robot of ``scene``."""
    from viewplan.robots import build_robot

    return {spec.name: build_robot(spec, scene) for spec in scene.robots}


def task_world_vertices(scene):
    """(n, 3) task region vertices in the world (metres)."""
    from viewplan.scene.presets import task_vertices

    return task_vertices(scene.task)


def write_pictures(scene, evaluation, directory, *, plan=None):
    """Write predicted.png, scene.png (and convergence.png if ``plan``) into ``directory``
    for a full ``evaluation``."""
    directory = Path(directory)
    solids = scene_solids(scene, scene_robots(scene), evaluation.joints)
    task_world = task_world_vertices(scene)
    save_figure(
        render_predicted(scene, evaluation, solids, task_world), directory / "predicted.png"
    )
    save_figure(
        render_scene(scene, evaluation.cam2world, solids, task_world), directory / "scene.png"
    )
    if plan is not None:
        runs = {f"{plan.method} (seed {plan.seed})": (plan.history_f, plan.history_seconds)}
        title = f"Search convergence: {plan.space} space, scene '{plan.scene_name}'"
        figure = render_convergence(runs, infeasible=scene.evaluator.infeasible, title=title)
        save_figure(figure, directory / "convergence.png")


def write_plan(plan, scene, out, *, html: bool = False) -> list[Path]:
    """Write :data:`OUTPUT_FILES` for ``plan`` into ``out`` (created if missing), and
    ``report.html`` beside them if ``html``.

    Raises OSError if ``out`` cannot be created or written; nothing is left behind.
    """

    def write(staging: Path) -> None:
        (staging / "result.json").write_text(plan.to_json() + "\n")
        write_pictures(scene, plan.evaluation, staging, plan=plan)
        if html:
            (staging / "report.html").write_text(report_html(plan))

    return _publish(out, OUTPUT_FILES + (("report.html",) if html else ()), write)


def write_evaluation(evaluation, scene, out) -> list[Path]:
    """Write evaluation.json, predicted.png and scene.png for one full evaluation."""

    def write(staging: Path) -> None:
        text = json.dumps(evaluation.to_dict(), indent=2, default=float)
        (staging / "evaluation.json").write_text(text + "\n")
        write_pictures(scene, evaluation, staging)

    return _publish(out, ("evaluation.json", "predicted.png", "scene.png"), write)


def _publish(out, names, write) -> list[Path]:
    """Run ``write(staging)`` in a fresh hidden directory inside ``out``, then move
    ``names`` into ``out``; the staging directory is always removed."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".viewplan-", dir=out))
    try:
        write(staging)
        for name in names:
            (staging / name).replace(out / name)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return [out / name for name in names]
