"""The coverage test against worked-out values and an independent ray caster."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import trimesh

import viewplan
from viewplan.evaluation.coverage import (
    Occluders,
    Surface,
    coverage_badness,
    covered_fraction,
    seen_faces,
)
from viewplan.evaluation.evaluator import Evaluator
from viewplan.evaluation.focus import depth_of_field
from viewplan.geometry.transforms import look_at
from viewplan.scene.presets import view_preference

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "inspection_coverage.yaml"
CAMERA = np.array([[500.0, 0, 320], [0, 500.0, 240], [0, 0, 1]])


CONE_40 = np.radians(40)


def _seen(mesh, cam2world, occluder_mesh=None, cone=CONE_40):
    surface = Surface.of_mesh(mesh)
    occluders = Occluders((occluder_mesh or mesh).triangles)
    return surface, seen_faces(
        surface,
        occluders,
        cam2world,
        camera_matrix=CAMERA,
        image_size=(640, 480),
        cone=cone,
        min_resolution=0.1,
        depth_range=(0.1, 10.0),
        z_near=0.01,
        lift=1e-9,
    )


def test_a_box_seen_from_straight_above_shows_its_top_only():
    box = trimesh.creation.box(extents=(0.1, 0.1, 0.1))
    cam2world = look_at(np.array([0.0, 0.001, 0.6]), np.zeros(3))
    surface, seen = _seen(box, cam2world)
    # hand value: the top is 1 of 6 equal faces (2 triangles), the sides are at 90 deg
    assert covered_fraction(surface, seen) == pytest.approx(1 / 6)
    assert np.all(surface.normals[seen][:, 2] > 0.99)


def test_a_box_corner_view_sees_three_faces_when_the_cone_allows():
    box = trimesh.creation.box(extents=(0.1, 0.1, 0.1))
    eye = np.array([0.5, 0.5, 0.5])
    cam2world = look_at(eye, np.zeros(3))
    # every face normal is 54.7 deg from the diagonal: inside a 60 deg cone, outside 50
    assert covered_fraction(*_seen(box, cam2world, cone=np.radians(60))) == pytest.approx(0.5)
    assert covered_fraction(*_seen(box, cam2world, cone=np.radians(50))) == 0.0


def test_an_obstacle_in_front_hides_the_faces_behind_it():
    plate = trimesh.creation.box(extents=(0.2, 0.2, 0.01))
    shield = trimesh.creation.box(extents=(0.3, 0.3, 0.01))
    shield.apply_translation([0.0, 0.0, 0.2])
    cam2world = look_at(np.array([0.0, 0.001, 0.6]), np.zeros(3))
    both = trimesh.util.concatenate([plate, shield])
    assert covered_fraction(*_seen(plate, cam2world)) > 0
    assert covered_fraction(*_seen(plate, cam2world, occluder_mesh=both)) == 0.0


def test_badness_is_zero_full_one_half_four_none():
    assert [coverage_badness(f) for f in (1.0, 0.5, 0.0)] == [0.0, 1.0, 4.0]


def _independent_seen(scene, cam2world):
    """Face centres seen well, by trimesh's ray caster on the part and occluders."""
    from viewplan.scene.shapes import obstacle_world_mesh, task_mesh

    task = scene.task
    part = task_mesh(task, scene)
    part.apply_transform(task.frame.matrix())
    others = [obstacle_world_mesh(o, scene) for o in scene.obstacles if o.occludes]
    world = trimesh.util.concatenate([part, *others])
    caster = trimesh.ray.ray_triangle.RayMeshIntersector(world)
    centres, normals = part.triangles_center, part.face_normals
    camera = cam2world[:3, 3]
    to_camera = camera - centres
    distance = np.linalg.norm(to_camera, axis=1)
    cone = view_preference(task).cone
    facing = np.einsum("ij,ij->i", normals, to_camera) / distance >= np.cos(cone)
    local = (centres - camera) @ cam2world[:3, :3]
    k = scene.camera.matrix()
    u = k[0, 0] * local[:, 0] / local[:, 2] + k[0, 2]
    v = k[1, 1] * local[:, 1] / local[:, 2] + k[1, 2]
    width, height = scene.camera.image_size
    inside = (local[:, 2] > 0) & (u >= 0) & (u <= width) & (v >= 0) & (v <= height)
    near, far = depth_of_field(scene.camera.lens)
    sharp = (local[:, 2] >= near) & (local[:, 2] <= far)
    resolved = min(k[0, 0], k[1, 1]) / (1000 * local[:, 2]) >= scene.camera.min_resolution
    candidate = facing & inside & sharp & resolved
    origins = np.repeat(camera[None], len(centres), axis=0)
    directions = -to_camera / distance[:, None]
    hit_faces, rays, locations = caster.intersects_id(
        origins, directions, multiple_hits=True, return_locations=True
    )
    blocked = np.zeros(len(centres), dtype=bool)
    hit_distance = np.linalg.norm(locations - camera, axis=1)
    blocked_rays = rays[hit_distance < distance[rays] * (1 - 1e-6)]
    blocked[blocked_rays] = True
    return candidate & ~blocked, part.area_faces


@pytest.mark.parametrize(
    "eye", [(0.1, -0.25, 0.45), (-0.2, -0.1, 0.3), (0.1, 0.45, 0.2), (0.45, 0.0, 0.3)]
)
def test_coverage_matches_an_independent_ray_casting_of_face_centres(eye):
    scene = viewplan.load_scene(EXAMPLE)
    cam2world = look_at(np.array(eye), np.array([0.1, 0.0, 0.04]))
    evaluation = Evaluator(scene).evaluate(cam2world, full=True)
    seen = np.asarray(evaluation.details["coverage"]["seen"])
    expected, areas = _independent_seen(scene, cam2world)
    assert np.count_nonzero(seen != expected) <= 1  # a centre exactly on an edge may differ
    fraction = evaluation.details["coverage"]["covered_fraction"]
    assert fraction == pytest.approx(areas[expected].sum() / areas.sum(), abs=0.01)
    assert 0.0 < fraction < 0.5  # no single view sees the whole part


def test_coverage_is_skipped_for_a_box_task():
    evaluation = Evaluator(viewplan.demo_scene()).evaluate(
        look_at(np.array([0.3, -0.6, 0.5]), np.array([0.3, -0.2, 0.08])), full=True
    )
    assert evaluation.breakdown["coverage"] == 0.0
