"""The image tests (visibility, occlusion, clutter) equal a plain shapely recomputation
of their definitions on random poses of the demo and of example scenes.

The reference is written here without the evaluator's polygon kernels, projection
kernels or culling: every image object of the workcell, its silhouette by shapely's
convex hull of its projected (near-plane cut) vertices, or for a non-convex mesh one
polygon per (front) triangle; overlaps, unions and the margin band by GEOS. The depth
rule's separating planes are the workcell's (not under test here). The margin band's
surround is the exact mitred offset, built as an intersection of half-planes by GEOS:
``shapely.buffer`` itself joins nearly straight corners (turning < ~1e-3 rad) by a
shortcut that is not the mitre.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import shapely
from shapely.geometry.polygon import orient  # shapely 2.0 has no orient_polygons (2.1)

from mitre_reference import mitred_half_planes
from viewplan.evaluation.evaluator import Evaluator
from viewplan.geometry.projection import clip_to_near_plane, project_camera_points
from viewplan.geometry.separation import triangle_planes
from viewplan.geometry.transforms import invert, look_at, transform_points
from viewplan.scene.io import demo_scene, load_scene

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
TOLERANCE = 1e-9


def hull_image(points_cam: np.ndarray, camera_matrix, z_near: float) -> shapely.Geometry:
    """shapely convex hull of the projected, near-plane cut points (may be empty)."""
    clipped = clip_to_near_plane(points_cam, z_near)
    if len(clipped) == 0:
        return shapely.Polygon()
    return shapely.convex_hull(shapely.multipoints(project_camera_points(clipped, camera_matrix)))


def mitred(polygon: shapely.Polygon, distance: float) -> shapely.Geometry:
    """Exact mitred outward offset of a convex polygon, corners cut at MITRE_LIMIT."""
    return mitred_half_planes(np.asarray(orient(polygon, 1.0).exterior.coords)[:-1], distance, 1e6)


def image_parts(evaluator: Evaluator, cam2world: np.ndarray, joints):
    """(name, silhouette, in front of the task, counts as clutter) of every image part."""
    workcell = evaluator.workcell
    world2cam = invert(cam2world)
    camera = cam2world[:3, 3]
    K, z_near = workcell.camera_matrix, workcell.z_near
    static = workcell.static_objects
    count = len(static.names)
    link2world = None if joints is None else workcell.camera_robot.link_frames(joints)[0]
    own_world = None if link2world is None else workcell.own_vertices_world(link2world)
    parts = []
    for index, name in enumerate(workcell.all_objects.names):
        own = index >= count
        if own and link2world is None:
            continue
        clutter = bool(workcell.clutters[index])
        if workcell.concave[index]:
            if own:
                triangles, normals = workcell.own_facets_world(link2world)
                pick = workcell.own_facets.owner + count == index
                closed = workcell.own_facets.closed[pick]
                triangles, normals = triangles[pick], normals[pick]
                plane_normals, plane_offsets = triangle_planes(
                    triangles, workcell.task_vertices, *workcell.task_axes
                )
            else:
                facets = workcell.static_facets
                pick = facets.owner == index
                triangles, normals, closed = (
                    facets.triangles[pick],
                    facets.normals[pick],
                    facets.closed[pick],
                )
                plane_normals = workcell.static_facet_normals[pick]
                plane_offsets = workcell.static_facet_offsets[pick]
            for t in range(len(triangles)):
                if closed[t] and normals[t] @ (triangles[t].mean(axis=0) - camera) >= 0:
                    continue  # a back face of a closed mesh
                outline = hull_image(transform_points(world2cam, triangles[t]), K, z_near)
                front = plane_normals[t] @ camera > plane_offsets[t]
                parts.append((name, outline, front, clutter))
            continue
        if own:
            vertices = own_world[workcell.own_objects.owner == index - count]
            normal, offset = workcell.own_task_plane(index - count, link2world)
        else:
            vertices = static.vertices[static.owner == index]
            normal, offset = (
                workcell.static_plane_normals[index],
                workcell.static_plane_offsets[index],
            )
        outline = hull_image(transform_points(world2cam, vertices), K, z_near)
        parts.append((name, outline, normal @ camera > offset, clutter))
    return parts


def reference(evaluator: Evaluator, cam2world: np.ndarray, joints) -> dict[str, float]:
    """clipped, occluded, clutter and behind fractions, each occluder's share of the
    task and the clutter names, by their definitions."""
    workcell = evaluator.workcell
    task_cam = transform_points(invert(cam2world), workcell.task_vertices)
    whole = hull_image(task_cam, workcell.camera_matrix, workcell.z_near)
    width, height = workcell.image_size
    task = shapely.intersection(whole, shapely.box(0, 0, width, height))
    clipped = 1.0 - task.area / whole.area if whole.area > 0 else 1.0
    result = {"clipped": clipped, "occluded": 0.0, "clutter": 0.0, "behind": 0.0}
    result |= {"occluder_areas": {}, "names": []}
    if task.area <= 0:
        return result
    parts = image_parts(evaluator, cam2world, joints)
    overlaps = [shapely.intersection(outline, task) for _, outline, _, _ in parts]
    front = [o.area > 0 and part[2] for o, part in zip(overlaps, parts, strict=True)]
    behind = [o.area > 0 and not f and p[3] for o, f, p in zip(overlaps, front, parts, strict=True)]
    areas: dict[str, float] = {}
    for (name, *_), overlap, hit in zip(parts, overlaps, front, strict=True):
        if hit:
            areas[name] = areas.get(name, 0.0) + overlap.area
    covered = shapely.union_all([o for o, hit in zip(overlaps, front, strict=True) if hit])
    result["occluded"] = min(covered.area / task.area, 1.0)
    result["occluder_areas"] = {name: area / task.area for name, area in areas.items()}
    surround = mitred(task, workcell.settings.clutter_margin * np.sqrt(task.area))
    band = shapely.difference(surround, task)
    near = [p[3] and shapely.intersection(p[1], surround).area > 0 for p in parts]
    around = shapely.union_all(
        [shapely.intersection(p[1], band) for p, n in zip(parts, near, strict=True) if n]
    )
    behind_area = shapely.union_all([o for o, b in zip(overlaps, behind, strict=True) if b]).area
    result["behind"] = behind_area / task.area
    result["clutter"] = (behind_area + around.area) / task.area
    result["names"] = list(dict.fromkeys(p[0] for p, n in zip(parts, near, strict=True) if n))
    return result


def poses(evaluator: Evaluator, count: int, rng: np.random.Generator) -> np.ndarray:
    """(count, 4, 4) look-at views of the task from 0.2-1.5 m, some partly off-image."""
    origin = evaluator.workcell.task_origin
    direction = rng.normal(size=(count, 3))
    direction[:, 2] = np.abs(direction[:, 2]) + 0.2
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    eyes = origin + direction * rng.uniform(0.2, 1.5, (count, 1))
    targets = origin + rng.normal(scale=0.05, size=(count, 3))  # some clip at the border
    return look_at(eyes, targets)


SCENES = {
    "demo": (demo_scene, 300),
    "inspection_urdf": (lambda: load_scene(EXAMPLES / "inspection_urdf.yaml"), 100),
    "monitoring": (lambda: load_scene(EXAMPLES / "monitoring.yaml"), 100),
}


@pytest.mark.parametrize("name", list(SCENES))
def test_image_tests_equal_the_shapely_reference(name):
    build, count = SCENES[name]
    evaluator = Evaluator(build())
    rng = np.random.default_rng(10)
    for evaluation in evaluator.evaluate_many(poses(evaluator, count, rng), full=True):
        expected = reference(evaluator, evaluation.cam2world, evaluation.joints)
        details = evaluation.details
        assert details["visibility"]["clipped_fraction"] == pytest.approx(
            expected["clipped"], rel=TOLERANCE, abs=TOLERANCE
        )
        occlusion, clutter = details["occlusion"], details["clutter"]
        assert occlusion["occluded_fraction"] == pytest.approx(
            expected["occluded"], rel=TOLERANCE, abs=TOLERANCE
        )
        shares = expected["occluder_areas"]  # the worst: the largest share, up to ties
        if shares:
            worst = evaluation.worst_occluder
            assert shares[worst] == pytest.approx(max(shares.values()), rel=TOLERANCE)
            assert sorted(occlusion["occluders"]) == sorted(shares)
        else:
            assert evaluation.worst_occluder is None
        assert clutter["clutter_fraction"] == pytest.approx(
            expected["clutter"], rel=TOLERANCE, abs=TOLERANCE
        )
        if expected["clutter"] > 0:
            assert clutter["behind_fraction"] == pytest.approx(
                expected["behind"], rel=TOLERANCE, abs=TOLERANCE
            )
        assert clutter["clutter"] == expected["names"]
