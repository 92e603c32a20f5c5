"""Write a plan's output files all-or-nothing: result.json and the three pictures.

Everything is written into a fresh hidden directory beside ``out`` and moved into
place only once every file exists, so an error leaves no half-written result.
"""

from __future__ import annotations

import shutil
import tempfile
from pathlib import Path

from viewplan.render.convergence import render_convergence
from viewplan.render.figures import save_figure
from viewplan.render.predicted import render_predicted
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


def write_pictures(scene, cam2world, joints, directory, *, worst_occluder=None, plan=None):
    """Write predicted.png, scene.png (and convergence.png if ``plan``) into ``directory``."""
    directory = Path(directory)
    solids = scene_solids(scene, scene_robots(scene), joints)
    task_world = task_world_vertices(scene)
    figure, _ = render_predicted(
        scene, cam2world, solids, task_world, worst_occluder=worst_occluder
    )
    save_figure(figure, directory / "predicted.png")
    save_figure(render_scene(scene, cam2world, solids, task_world), directory / "scene.png")
    if plan is not None:
        runs = {f"{plan.method} (seed {plan.seed})": (plan.history_f, plan.history_seconds)}
        title = f"Search convergence: {plan.space} space, scene '{plan.scene_name}'"
        save_figure(render_convergence(runs, title=title), directory / "convergence.png")


def write_plan(plan, scene, out) -> list[Path]:
    """Write :data:`OUTPUT_FILES` for ``plan`` into ``out`` (created if missing).

    Raises OSError if ``out`` cannot be created or written; nothing is left behind.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".viewplan-", dir=out))
    try:
        (staging / "result.json").write_text(plan.to_json() + "\n")
        write_pictures(
            scene,
            plan.cam2world,
            plan.joints,
            staging,
            worst_occluder=plan.worst_occluder,
            plan=plan,
        )
        for name in OUTPUT_FILES:
            (staging / name).replace(out / name)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return [out / name for name in OUTPUT_FILES]


def write_evaluation(evaluation, scene, out) -> list[Path]:
    """Write evaluation.json, predicted.png and scene.png for one evaluated pose."""
    import json

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".viewplan-", dir=out))
    names = ("evaluation.json", "predicted.png", "scene.png")
    try:
        (staging / "evaluation.json").write_text(
            json.dumps(evaluation.to_dict(), indent=2, default=float) + "\n"
        )
        write_pictures(
            scene,
            evaluation.cam2world,
            evaluation.joints,
            staging,
            worst_occluder=evaluation.worst_occluder,
        )
        for name in names:
            (staging / name).replace(out / name)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    return [out / name for name in names]
