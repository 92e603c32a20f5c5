"""Occlusion follows the true triangles of non-convex meshes (issue 8).

The reference is ray casting written here (trimesh ray queries against the true
triangles): a grid of pixels is cast through the image; rays that meet the task's hull
are the task's pixels, and a task pixel is occluded when an obstacle triangle is met
first. The evaluator's occluded fraction must agree within 0.02 at every pose of every
cell: an arch over the task, a bin around it, a fixture under it, a pocket it sits in,
a window frame above it, an L-shaped link of a standing robot reaching over it, and
fingers on the camera's own flange.
"""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from tests.evaluation.conftest import PointerRobot, make_scene

from viewplan.evaluation.evaluator import Evaluator
from viewplan.geometry.transforms import invert, look_at
from viewplan.robots.base import LinkShape
from viewplan.scene.model import Obstacle, Robot, Task

pytest.importorskip("manifold3d")

TASK_SIZE = (0.1, 0.07, 0.04)
TASK_CENTRE = np.array([0.0, 0.0, 0.02])
TOLERANCE = 0.02
PIXEL_STEP = 3.0


def box(centre, extents) -> trimesh.Trimesh:
    return trimesh.creation.box(extents=extents, transform=_at(centre))


def _at(centre) -> np.ndarray:
    frame = np.eye(4)
    frame[:3, 3] = centre
    return frame


def union(*parts) -> trimesh.Trimesh:
    return trimesh.boolean.union(parts, engine="manifold")


def minus(solid, hole) -> trimesh.Trimesh:
    return trimesh.boolean.difference([solid, hole], engine="manifold")


ARCH_BOXES = (
    ((-0.12, 0.0, 0.09), (0.04, 0.12, 0.18)),
    ((0.12, 0.0, 0.09), (0.04, 0.12, 0.18)),
    ((0.0, 0.0, 0.2), (0.28, 0.12, 0.04)),
)
CELLS = {  # (solid, cut away) boxes as (centre, extents), m; the task sits at z 0 .. 0.04
    "arch": None,
    "bin": (((0, 0, 0.04), (0.3, 0.25, 0.1)), ((0, 0, 0.05), (0.27, 0.22, 0.1))),
    "fixture": (((0, 0, -0.03), (0.2, 0.15, 0.06)), ((0, 0, 0), (0.1, 0.3, 0.04))),
    "pocket": (((0, 0, 0.0), (0.3, 0.3, 0.1)), ((0, 0, 0.05), (0.12, 0.09, 0.1))),
    "frame": (((0, 0, 0.2), (0.3, 0.3, 0.02)), ((0, 0, 0.2), (0.12, 0.08, 0.05))),
}


def cell_mesh(cell: str) -> trimesh.Trimesh:
    if CELLS[cell] is None:
        return union(*(box(c, e) for c, e in ARCH_BOXES))
    solid, hole = CELLS[cell]
    return minus(box(*solid), box(*hole))


def l_link() -> trimesh.Trimesh:
    """An L reaching over the task from a post beside it."""
    post, arm = box((-0.2, 0, 0.12), (0.04, 0.04, 0.24)), box((-0.08, 0, 0.22), (0.28, 0.04, 0.04))
    return union(post, arm)


def fingers() -> trimesh.Trimesh:
    """A U in the flange frame, its prongs along the optical axis."""
    return union(
        box((0.0, 0.0, 0.03), (0.12, 0.02, 0.02)),
        box((-0.05, 0.0, 0.09), (0.02, 0.02, 0.1)),
        box((0.05, 0.0, 0.09), (0.02, 0.02, 0.1)),
    )


def poses(count: int = 8, distance: float = 0.55) -> np.ndarray:
    """Camera poses around the task, looking at points near its centre."""
    rng = np.random.default_rng(8)
    elevation = rng.uniform(np.radians(15), np.radians(88), count)
    azimuth = rng.uniform(-np.pi, np.pi, count)
    flat = np.cos(elevation)
    direction = np.column_stack([flat * np.cos(azimuth), flat * np.sin(azimuth), np.sin(elevation)])
    aim = TASK_CENTRE + rng.uniform(-0.02, 0.02, (count, 3))
    return look_at(TASK_CENTRE + distance * direction, aim)


def task_mesh() -> trimesh.Trimesh:
    return box(TASK_CENTRE, TASK_SIZE)


def ray_cast_occluded_fraction(cam2world, camera_matrix, image_size, occluders, task=None) -> float:
    """Fraction of the task's pixels (in the image) whose ray meets an occluder first
    (``task``: its mesh, default :func:`task_mesh`)."""
    task = task_mesh() if task is None else task
    world2cam = invert(cam2world)
    corners = np.asarray(task.vertices) @ world2cam[:3, :3].T + world2cam[:3, 3]
    pixels = corners @ camera_matrix.T
    pixels = pixels[:, :2] / pixels[:, 2:]
    low = np.maximum(pixels.min(axis=0), 0.0)
    high = np.minimum(pixels.max(axis=0), image_size)
    u, v = np.meshgrid(
        np.arange(low[0], high[0], PIXEL_STEP) + 0.5, np.arange(low[1], high[1], PIXEL_STEP) + 0.5
    )
    rays_cam = np.linalg.solve(camera_matrix, np.stack([u.ravel(), v.ravel(), np.ones(u.size)]))
    directions = (cam2world[:3, :3] @ rays_cam).T
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    origins = np.broadcast_to(cam2world[:3, 3], directions.shape)
    task_depth = _first_hit_distance(task, origins, directions)
    on_task = np.isfinite(task_depth)
    blocker = _first_hit_distance(
        trimesh.util.concatenate(occluders), origins[on_task], directions[on_task]
    )
    return float(np.mean(blocker < task_depth[on_task])) if on_task.any() else 0.0


def _first_hit_distance(mesh, origins, directions) -> np.ndarray:
    locations, rays, _ = mesh.ray.intersects_location(origins, directions, multiple_hits=True)
    distance = np.full(len(origins), np.inf)
    np.minimum.at(distance, rays, np.linalg.norm(locations - origins[rays], axis=1))
    return distance


def mesh_obstacle(tmp_path, name, mesh, **flags) -> Obstacle:
    path = tmp_path / f"{name}.stl"
    mesh.export(path)
    return Obstacle(name=name, mesh={"file": str(path)}, **flags)


def task() -> Task:
    return Task(box=TASK_SIZE, frame={"xyz": tuple(TASK_CENTRE)})


def check_against_ray_casting(evaluator, occluders, *, cam2world=None, flange_mesh=None):
    workcell = evaluator.workcell
    fractions = []
    for pose in poses() if cam2world is None else cam2world:
        evaluation = evaluator.evaluate(pose, full=True)
        measured = evaluation.details["occlusion"]["occluded_fraction"]
        blockers = list(occluders)
        if flange_mesh is not None:
            blockers.append(flange_mesh.copy().apply_transform(pose))
        expected = ray_cast_occluded_fraction(
            pose, workcell.camera_matrix, workcell.image_size, blockers
        )
        assert measured == pytest.approx(expected, abs=TOLERANCE)
        fractions.append(expected)
    return np.array(fractions)


@pytest.mark.parametrize("cell", sorted(CELLS))
def test_mesh_obstacle_occlusion_agrees_with_ray_casting(tmp_path, cell):
    mesh = cell_mesh(cell)
    scene = make_scene(task=task(), obstacles=[mesh_obstacle(tmp_path, cell, mesh)])
    evaluator = Evaluator(scene, robots={"pointer": PointerRobot()})
    fractions = check_against_ray_casting(evaluator, [mesh])
    if cell != "fixture":  # the cells are not trivially clear from everywhere
        assert fractions.max() > 0.1


def test_an_l_shaped_link_of_a_standing_robot_occludes_by_its_true_shape():
    link = l_link()
    other = PointerRobot(name="stand", shapes=[LinkShape(0, "mesh", (), np.eye(4), link)])
    robots = (Robot(name="pointer", model="puma560"), Robot(name="stand", model="puma560"))
    scene = make_scene(task=task(), robots=robots)
    evaluator = Evaluator(scene, robots={"pointer": PointerRobot(), "stand": other})
    fractions = check_against_ray_casting(evaluator, [link])
    assert fractions.max() > 0.1


def test_fingers_on_the_cameras_own_flange_occlude_by_their_true_shape():
    flange_mesh = fingers()
    shapes = [LinkShape(1, "mesh", (), np.eye(4), flange_mesh)]
    evaluator = Evaluator(make_scene(task=task()), robots={"pointer": PointerRobot(shapes=shapes)})
    # straight down at the task, then rolled so that a finger crosses it
    eye = TASK_CENTRE + [0.0, 0.0, 0.35]
    views = []
    for roll in np.radians([0.0, 30.0, 60.0, 90.0]):
        cam2world = look_at(eye, TASK_CENTRE + [0.03 * np.cos(roll), 0.03 * np.sin(roll), 0.0])
        views.append(cam2world)
    fractions = check_against_ray_casting(
        evaluator, [], cam2world=np.array(views), flange_mesh=flange_mesh
    )
    assert fractions.max() > 0.05


def test_the_arch_as_one_mesh_and_as_three_boxes_is_judged_alike(tmp_path):
    mesh = cell_mesh("arch")
    boxes = [
        Obstacle(name=f"arch{i}", pose={"xyz": c}, box={"size": e})
        for i, (c, e) in enumerate(ARCH_BOXES)
    ]
    as_mesh = Evaluator(
        make_scene(task=task(), obstacles=[mesh_obstacle(tmp_path, "arch", mesh)]),
        robots={"pointer": PointerRobot()},
    )
    robots = {"pointer": PointerRobot()}
    as_boxes = Evaluator(make_scene(task=task(), obstacles=boxes), robots=robots)
    for pose in poses():
        one = as_mesh.evaluate(pose, full=True).details["occlusion"]["occluded_fraction"]
        three = as_boxes.evaluate(pose, full=True).details["occlusion"]["occluded_fraction"]
        assert one == pytest.approx(three, abs=TOLERANCE)


def test_the_worst_occluder_is_the_arch_seen_through_its_beam(tmp_path):
    scene = make_scene(task=task(), obstacles=[mesh_obstacle(tmp_path, "arch", cell_mesh("arch"))])
    evaluator = Evaluator(scene, robots={"pointer": PointerRobot()})
    above = look_at(TASK_CENTRE + [0.0, 0.05, 0.5], TASK_CENTRE)
    evaluation = evaluator.evaluate(above, full=True)
    assert evaluation.details["occlusion"]["occluded_fraction"] > 0.5
    assert evaluation.worst_occluder == "arch"


def test_a_support_with_clutter_false_still_occludes_but_is_no_clutter(tmp_path):
    bin_mesh = cell_mesh("bin")
    low_view = look_at(TASK_CENTRE + [0.45, 0.0, 0.12], TASK_CENTRE)  # over a wall
    judged = {}
    for clutter in (True, False):
        scene = make_scene(
            task=task(), obstacles=[mesh_obstacle(tmp_path, "bin", bin_mesh, clutter=clutter)]
        )
        evaluator = Evaluator(scene, robots={"pointer": PointerRobot()})
        judged[clutter] = evaluator.evaluate(low_view, full=True).details
    assert judged[True]["clutter"]["clutter_fraction"] > 0.1
    assert judged[False]["clutter"]["clutter_fraction"] == 0.0
    occluded = judged[False]["occlusion"]["occluded_fraction"]
    assert occluded == judged[True]["occlusion"]["occluded_fraction"] > 0.05


def test_a_part_resting_on_a_table_is_not_hidden_by_it_from_low_views():
    # the task given by vertices (a mesh hull for fcl, whose contact normal is zero)
    corners = np.asarray(task_mesh().vertices) - TASK_CENTRE
    resting = Task(vertices=corners.tolist(), frame={"xyz": tuple(TASK_CENTRE)})
    # the table's centre far off to one side of the part (fcl's fallback plane tilts)
    table = box((0.6, 0.3, -0.025), (2.0, 2.0, 0.05))
    obstacles = [
        Obstacle(name="table", pose={"xyz": (0.6, 0.3, -0.025)}, box={"size": (2, 2, 0.05)})
    ]
    evaluator = Evaluator(
        make_scene(task=resting, obstacles=obstacles), robots={"pointer": PointerRobot()}
    )
    azimuth = np.linspace(0.0, 2 * np.pi, 6, endpoint=False)
    eyes = TASK_CENTRE + np.column_stack(
        [0.5 * np.cos(azimuth), 0.5 * np.sin(azimuth), np.linspace(0.03, 0.12, 6)]
    )
    fractions = check_against_ray_casting(evaluator, [table], cam2world=look_at(eyes, TASK_CENTRE))
    assert fractions.max() < 0.05
