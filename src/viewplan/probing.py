"""Feasibility probing: refuse problems no search can solve before searching."""

from __future__ import annotations

import numpy as np

from viewplan.errors import SceneError
from viewplan.settings import scene_file
from viewplan.spaces import SearchSpace

#: Sobol samples of the space probed before searching, to refuse hopeless problems.
PROBE_SAMPLES = 2048
#: Reachable probe samples given a full evaluation to check the task can be seen at all.
VISIBILITY_PROBES = 48
#: Visible fraction of the task silhouette below which it counts as not seen (round-off).
VISIBLE_AT_ALL = 1e-6


def probe_points(search_space: SearchSpace, n: int = PROBE_SAMPLES) -> np.ndarray:
    """(n, d) scrambled-Sobol points of the space's box (fixed seed: reproducible)."""
    from scipy.stats import qmc

    sobol = qmc.Sobol(search_space.dim, scramble=True, rng=np.random.default_rng(12345))
    unit = sobol.random(n)
    low, high = search_space.bounds[:, 0], search_space.bounds[:, 1]
    return low + unit * (high - low)


def check_space(scene, evaluator, search_space: SearchSpace) -> None:
    """Refuse problems no search can solve, with one clear line.

    Probes :data:`PROBE_SAMPLES` Sobol points of the space in chunks through the
    vectorised cheap tests, stopping at the first chunk with a reachable point; then
    gives reachable points full evaluations until one sees some of the task (at most
    :data:`VISIBILITY_PROBES`). A solvable problem usually costs one chunk and one
    full evaluation.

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
    """The first chunk of ``points`` (k, d) holding reachable ones, or (0, d)."""
    if search_space.name == "joints":
        return points[:chunk]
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
