"""Feasibility probing: refuse problems no search can solve before searching."""

from __future__ import annotations

import numpy as np

from viewplan.errors import SceneError
from viewplan.optimize.api import to_box
from viewplan.settings import scene_file
from viewplan.spaces import SearchSpace

#: Samples of the space probed before searching, to refuse hopeless problems.
PROBE_SAMPLES = 2048
#: Reachable probe samples given a full evaluation to check the task can be seen at all.
VISIBILITY_PROBES = 48
#: Joint-space probe points given a full evaluation: random joints see the demo's task
#: about 1 time in 100 (4 of 400 measured), so 48 would miss it a third of the time.
JOINT_VISIBILITY_PROBES = 512
#: Visible fraction of the task silhouette below which it counts as not seen (round-off).
VISIBLE_AT_ALL = 1e-6


def probe_points(search_space: SearchSpace, n: int = PROBE_SAMPLES) -> np.ndarray:
    """(n, d) uniform points of the space's box from a fixed seed (reproducible).

    Plain numpy draws rather than ``scipy.stats.qmc.Sobol``: importing ``scipy.stats``
    costs about 0.7 s of CPU, more than probing and searching the demo together.
    """
    unit = np.random.default_rng(12345).random((n, search_space.dim))
    return to_box(search_space.bounds, unit)


def check_space(scene, evaluator, search_space: SearchSpace) -> None:
    """Refuse problems no search can solve, with one clear line.

    Probes :data:`PROBE_SAMPLES` points of the space in chunks through the
    vectorised cheap tests, stopping at the first chunk with a reachable point; then
    gives reachable points full evaluations until one sees some of the task (at most
    :data:`VISIBILITY_PROBES`, :data:`JOINT_VISIBILITY_PROBES` in joint space). A
    solvable problem usually costs one chunk and a few full evaluations.

    Raises SceneError (naming the scene file and ``camera.robot`` or ``task``) if no
    probe point is reachable by the camera robot inside the workspace, or if none of
    the reachable ones sees any of the task.
    """
    file = scene_file(scene)
    points = probe_points(search_space)
    reachable = _reachable_probes(scene, evaluator, search_space, points)
    if len(reachable) == 0:
        raise SceneError(
            f"camera robot {scene.camera.robot!r} can reach none of {len(points)} "
            f"probe poses of the {search_space.name} space inside the workspace "
            f"(box {np.round(search_space.bounds, 3).tolist()})",
            file=file,
            field="camera.robot",
        )
    if search_space.name == "joints":
        tried = reachable[:JOINT_VISIBILITY_PROBES]
    else:
        step = max(1, len(reachable) // VISIBILITY_PROBES)
        tried = reachable[::step][:VISIBILITY_PROBES]
    for params in tried:
        evaluation = evaluator.evaluate(**search_space.to_candidate(params), full=True)
        if visible_fraction(evaluation) > VISIBLE_AT_ALL:
            return
    raise SceneError(
        f"the task is visible from none of {len(tried)} reachable probe poses of the "
        f"{search_space.name} space (is it enclosed by an obstacle?)",
        file=file,
        field="task",
    )


def _reachable_probes(scene, evaluator, search_space, points, chunk: int = 128) -> np.ndarray:
    """The first chunk of ``points`` (k, d) holding reachable ones, or (0, d); all of
    them in joint space (the arm reaches its joint box by definition)."""
    if search_space.name == "joints":
        return points
    for start in range(0, len(points), chunk):
        block = points[start : start + chunk]
        cheap = evaluator.evaluate_batch(search_space.to_cam2world(block))
        if np.any(cheap < scene.evaluator.infeasible):
            return block[cheap < scene.evaluator.infeasible]
    return points[:0]


def visible_fraction(evaluation) -> float:
    """Fraction (0..1) of the task silhouette inside the image and unoccluded."""
    details = evaluation.details
    clipped = details.get("visibility", {}).get("clipped_fraction", 1.0)
    hidden = details.get("occlusion", {}).get("occluded_fraction", 0.0)
    return (1.0 - float(clipped)) * (1.0 - float(hidden))
