"""Occlusion on non-convex meshes: accuracy against ray casting and cost per evaluation.

For each cell of the test corpus (tests/evaluation/test_true_geometry.py: an arch over
the task, a bin around it, a fixture under it, a pocket it sits in, a window frame
above it; an L-shaped link of a standing robot), ``--poses`` seeded camera poses around
the task are evaluated (``full=True``) and their occluded fraction compared with ray
casting against the true triangles (trimesh, a pixel grid every 3 px). Three models:

- ``triangles``: the evaluator as it is (front faces of non-convex meshes, exact
  separating-axis planes);
- ``hull``: the same evaluator with every mesh imaged as its convex hull (the model
  before issue 8);
- ``boxes``: the arch given as three box obstacles (the fast primitive path).

CPU time per evaluation is ``time.process_time`` over the same poses (best of 3).

    python benchmarks/true_geometry.py [--poses N]
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parents[1]))  # the repository root: its tests package
from tests.evaluation.conftest import PointerRobot, make_scene
from tests.evaluation.test_true_geometry import (
    ARCH_BOXES,
    CELLS,
    cell_mesh,
    l_link,
    mesh_obstacle,
    poses,
    ray_cast_occluded_fraction,
    task,
)

from viewplan.evaluation.evaluator import Evaluator
from viewplan.robots.base import LinkShape
from viewplan.scene.model import Obstacle, Robot


def evaluators(folder: Path) -> dict[str, tuple[Evaluator, list]]:
    """Cell name -> (evaluator, true meshes to ray-cast)."""
    cells = {}
    for cell in sorted(CELLS):
        mesh = cell_mesh(cell)
        scene = make_scene(task=task(), obstacles=[mesh_obstacle(folder, cell, mesh)])
        cells[cell] = (Evaluator(scene, robots={"pointer": PointerRobot()}), [mesh])
    link = l_link()
    stand = PointerRobot(name="stand", shapes=[LinkShape(0, "mesh", (), np.eye(4), link)])
    robots = (Robot(name="pointer", model="puma560"), Robot(name="stand", model="puma560"))
    scene = make_scene(task=task(), robots=robots)
    cells["l_link"] = (Evaluator(scene, robots={"pointer": PointerRobot(), "stand": stand}), [link])
    return cells


def occluded(evaluator: Evaluator, cam2world: np.ndarray) -> np.ndarray:
    return np.array(
        [
            evaluator.evaluate(p, full=True).details["occlusion"]["occluded_fraction"]
            for p in cam2world
        ]
    )


def cpu_per_evaluation(evaluator: Evaluator, cam2world: np.ndarray) -> float:
    best = np.inf
    for _ in range(3):
        start = time.process_time()
        for pose in cam2world:
            evaluator.evaluate(pose, full=True)
        best = min(best, (time.process_time() - start) / len(cam2world))
    return best


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--poses", type=int, default=40)
    args = parser.parse_args()
    cam2world = poses(args.poses)
    with tempfile.TemporaryDirectory() as folder:
        cells = evaluators(Path(folder))
        print(
            "| cell | model | max abs error | median abs error "
            "| occluded (ray casting) mean, max | CPU us per full evaluation |"
        )
        print("|---|---|---|---|---|---|")
        for cell, (evaluator, meshes) in cells.items():
            workcell = evaluator.workcell
            truth = np.array(
                [
                    ray_cast_occluded_fraction(
                        p, workcell.camera_matrix, workcell.image_size, meshes
                    )
                    for p in cam2world
                ]
            )
            concave = workcell.concave.copy()
            for model in ("triangles", "hull"):
                workcell.concave[:] = concave if model == "triangles" else False
                error = np.abs(occluded(evaluator, cam2world) - truth)
                cost = 1e6 * cpu_per_evaluation(evaluator, cam2world)
                print(
                    f"| {cell} | {model} | {error.max():.3f} | {np.median(error):.3f} | "
                    f"{truth.mean():.2f}, {truth.max():.2f} | {cost:.0f} |"
                )
            workcell.concave[:] = concave
            if cell == "arch":
                boxes = [
                    Obstacle(name=f"arch{i}", pose={"xyz": c}, box={"size": e})
                    for i, (c, e) in enumerate(ARCH_BOXES)
                ]
                as_boxes = Evaluator(
                    make_scene(task=task(), obstacles=boxes), robots={"pointer": PointerRobot()}
                )
                error = np.abs(occluded(as_boxes, cam2world) - truth)
                cost = 1e6 * cpu_per_evaluation(as_boxes, cam2world)
                print(
                    f"| arch | boxes (3 primitives) | {error.max():.3f} | {np.median(error):.3f} | "
                    f"{truth.mean():.2f}, {truth.max():.2f} | {cost:.0f} |"
                )


if __name__ == "__main__":
    main()
