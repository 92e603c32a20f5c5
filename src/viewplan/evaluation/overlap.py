"""Which objects cover or surround the task in the image, and from which side.

Shared by the occlusion and clutter tests, computed once per candidate.

Depth rule: each object's hull and the task's are separated by a plane (precomputed
once for static objects, computed on demand for the camera robot's own links; for
touching or overlapping shapes the plane of fcl's contact). An object whose image
overlaps the task's is *in front* (an occluder) when the camera is on the object's side
of that plane: every line of sight then meets the object's half-space first. Otherwise
it lies behind the task and counts as clutter. For convex, disjoint shapes this is exact.

Only objects whose projected bounding box comes within the clutter margin of the
task's visible silhouette get polygons built.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely

from viewplan.evaluation.base import Context
from viewplan.evaluation.workcell import ImageObjects
from viewplan.geometry.projection import silhouette


@dataclass
class ImageOverlap:
    """Image-plane relations of the task and nearby objects (pixels).

    task : visible task silhouette; task_area : its area (pixels^2).
    names, silhouettes, overlap_areas, in_front : one per object near the task.
    ring : the clutter margin band around the task (pixels).
    """

    task: shapely.Geometry
    task_area: float
    ring: shapely.Geometry = field(default_factory=shapely.Polygon)
    names: list[str] = field(default_factory=list)
    silhouettes: list[shapely.Geometry] = field(default_factory=list)
    overlaps: list[shapely.Geometry] = field(default_factory=list)
    overlap_areas: np.ndarray = field(default_factory=lambda: np.empty(0))
    in_front: np.ndarray = field(default_factory=lambda: np.empty(0, bool))


def image_overlap(context: Context) -> ImageOverlap:
    """The :class:`ImageOverlap` of ``context`` (use via ``context.shared``)."""
    workcell = context.workcell
    task = context.visible_task_polygon
    analysis = ImageOverlap(task, float(task.area))
    if analysis.task_area <= 0:
        return analysis
    margin = workcell.settings.clutter_margin * np.sqrt(analysis.task_area)
    low = np.asarray(task.bounds[:2]) - margin
    high = np.asarray(task.bounds[2:]) + margin
    camera_position = context.cam2world[:3, 3]
    static = workcell.static_objects
    for index, points_cam in _near_objects(context, static, static.vertices, low, high):
        normal = workcell.static_plane_normals[index]
        in_front = normal @ camera_position > workcell.static_plane_offsets[index]
        _add(analysis, context, static.names[index], points_cam, lambda f=in_front: f)
    link2world = context.link2world()
    if link2world is not None:
        own = workcell.own_objects
        own_world = workcell.own_vertices_world(link2world)
        for index, points_cam in _near_objects(context, own, own_world, low, high):

            def own_in_front(index=index) -> bool:
                normal, offset = workcell.own_task_plane(index, link2world)
                return normal @ camera_position > offset

            _add(analysis, context, own.names[index], points_cam, own_in_front)
    if analysis.names:
        analysis.ring = shapely.difference(shapely.buffer(task, margin, quad_segs=4), task)
    analysis.overlap_areas = np.asarray(
        [overlap.area for overlap in analysis.overlaps], dtype=float
    )
    analysis.in_front = np.asarray(analysis.in_front, dtype=bool)
    return analysis


def _near_objects(context: Context, objects: ImageObjects, vertices_world, low, high):
    """(index, camera-frame vertices) of objects whose image box nears [low, high]."""
    if len(objects.names) == 0:
        return []
    world2cam = context.world2cam
    points_cam = vertices_world @ world2cam[:3, :3].T + world2cam[:3, 3]
    depth = points_cam[:, 2]
    z_near = context.workcell.z_near
    nearest = np.minimum.reduceat(depth, objects.starts)
    farthest = np.maximum.reduceat(depth, objects.starts)
    camera_matrix = context.workcell.camera_matrix
    safe_depth = np.maximum(depth, z_near)
    u = camera_matrix[0, 0] * points_cam[:, 0] / safe_depth + camera_matrix[0, 2]
    v = camera_matrix[1, 1] * points_cam[:, 1] / safe_depth + camera_matrix[1, 2]
    overlaps_box = (
        (np.maximum.reduceat(u, objects.starts) >= low[0])
        & (np.minimum.reduceat(u, objects.starts) <= high[0])
        & (np.maximum.reduceat(v, objects.starts) >= low[1])
        & (np.minimum.reduceat(v, objects.starts) <= high[1])
    )
    candidate = (farthest >= z_near) & (overlaps_box | (nearest < z_near))
    return [(i, objects.object_vertices(points_cam, i)) for i in np.flatnonzero(candidate)]


def _add(analysis: ImageOverlap, context: Context, name, points_cam, in_front) -> None:
    """Record one object's silhouette, its overlap with the task, and its side."""
    outline = silhouette(points_cam, context.workcell.camera_matrix, context.workcell.z_near)
    if outline.is_empty:
        return
    overlap = shapely.intersection(outline, analysis.task)
    analysis.names.append(name)
    analysis.silhouettes.append(outline)
    analysis.overlaps.append(overlap)
    front = bool(in_front()) if overlap.area > 0 else False
    analysis.in_front = np.append(analysis.in_front, front)
