"""Which objects cover or surround the task in the image, and from which side.

Shared by the occlusion and clutter tests, computed once per candidate.

Depth rule: each object's hull and the task's are separated by a plane (precomputed
once for static objects, computed on demand for the camera robot's own links; for
touching or overlapping shapes the plane of fcl's contact). An object whose image
overlaps the task's is *in front* (an occluder) when the camera is on the object's side
of that plane: every line of sight then meets the object's half-space first. Otherwise
it lies behind the task and counts as clutter. For convex, disjoint shapes this is exact.

Only objects whose projected bounding box comes within the clutter margin of the
task's visible silhouette get polygons built, all in one vectorised shapely call.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import shapely

from viewplan.evaluation.base import Context
from viewplan.geometry.projection import EMPTY, hull_silhouettes
from viewplan.geometry.transforms import transform_points


@dataclass
class ImageOverlap:
    """Image-plane relations of the task and the objects near it (pixels).

    task : visible task silhouette; task_area : its area (pixels^2).
    margin : clutter band width (pixels).
    names, silhouettes, overlaps (silhouette ∩ task), overlap_areas, in_front :
        one entry per object near the task.
    """

    task: shapely.Geometry
    task_area: float
    margin: float = 0.0
    names: list[str] = field(default_factory=list)
    silhouettes: np.ndarray = field(default_factory=lambda: np.empty(0, object))
    overlaps: np.ndarray = field(default_factory=lambda: np.empty(0, object))
    overlap_areas: np.ndarray = field(default_factory=lambda: np.empty(0))
    in_front: np.ndarray = field(default_factory=lambda: np.empty(0, bool))


def image_overlap(context: Context) -> ImageOverlap:
    """The :class:`ImageOverlap` of ``context`` (use via ``context.shared``)."""
    workcell = context.workcell
    task = context.visible_task_polygon
    analysis = ImageOverlap(task, float(task.area))
    if analysis.task_area <= 0:
        return analysis
    analysis.margin = workcell.settings.clutter_margin * np.sqrt(analysis.task_area)
    bounds = np.asarray(task.bounds) + analysis.margin * np.array([-1.0, -1.0, 1.0, 1.0])
    camera_position = context.cam2world[:3, 3]
    static, link2world = workcell.static_objects, context.link2world()
    if link2world is None:
        objects, vertices = static, static.vertices
    else:
        objects = workcell.all_objects
        own_world = workcell.own_vertices_world(link2world)
        vertices = np.concatenate([static.vertices, own_world])
    points_cam = transform_points(context.world2cam, vertices)
    index, outlines = hull_silhouettes(
        points_cam, objects, workcell.camera_matrix, workcell.z_near, bounds
    )
    analysis.names = [objects.names[i] for i in index]
    analysis.silhouettes = outlines
    # The predicate is far cheaper than an overlay; only touching pairs get one.
    analysis.overlaps = np.full(len(index), EMPTY, dtype=object)
    touching = shapely.intersects(outlines, task)
    analysis.overlaps[touching] = shapely.intersection(outlines[touching], task)
    analysis.overlap_areas = shapely.area(analysis.overlaps)
    covering = analysis.overlap_areas > 0
    own = index >= len(static.names)
    analysis.in_front = np.zeros(len(index), dtype=bool)
    hit = np.flatnonzero(covering & ~own)
    analysis.in_front[hit] = (
        workcell.static_plane_normals[index[hit]] @ camera_position
        > workcell.static_plane_offsets[index[hit]]
    )
    for slot in np.flatnonzero(covering & own):
        normal, offset = workcell.own_task_plane(index[slot] - len(static.names), link2world)
        analysis.in_front[slot] = normal @ camera_position > offset
    return analysis


def union_area(geometries: np.ndarray) -> float:
    """Area of the union of an array of geometries (pixels^2); 0 for none."""
    if len(geometries) == 0:
        return 0.0
    if len(geometries) == 1:
        return float(geometries[0].area)
    return float(shapely.union_all(geometries).area)
