"""Which objects cover or surround the task in the image, and from which side.

Shared by the occlusion and clutter tests, computed once per candidate.

Image parts: a convex object is one part, its hull. A non-convex mesh (see
:class:`~viewplan.evaluation.workcell.Facets`) whose hull comes near the task becomes
its triangles, one part each (only the front faces of a closed mesh: its back faces
lie behind them), so its true silhouette and depth are used.

Depth rule: each part and the task's hull are separated by a plane (precomputed once
for static parts, computed on demand for the camera robot's own links; for touching or
overlapping shapes the plane of least overlap). A part whose image overlaps the task's
is *in front* (an occluder) when the camera is on the part's side of that plane: every
line of sight then meets the part's half-space first. Otherwise it lies behind the task
and counts as clutter. For convex parts disjoint from the task (triangles always are,
unless they cut into it) this is exact.

Only objects whose projected bounding box meets the box of the task's surround (its
visible silhouette offset by the clutter margin, mitred) get polygons built; a
non-convex object's triangles only when its hull's outline covers some of that
surround. Every polygon is convex and handled by the compiled kernels of
:mod:`viewplan.geometry.polygons` (exact areas, also of unions); shapely geometries
are built only for drawing and JSON (:class:`~viewplan.geometry.polygons.PolygonUnion`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import cast

import numpy as np

from viewplan.evaluation.base import Context
from viewplan.geometry.polygons import (
    MITRE_LIMIT,
    ConvexPolygons,
    hulls_and_overlaps,
    mitre_offset,
    polygon_area,
)
from viewplan.geometry.projection import silhouette_points, triangle_silhouettes
from viewplan.geometry.separation import triangle_planes
from viewplan.geometry.transforms import transform_points


@dataclass
class ImageOverlap:
    """Image-plane relations of the task and the parts near it (pixels).

    task : (t, 2) visible task silhouette, counter-clockwise; task_area : its area
        (pixels^2). margin : clutter band width (pixels). surround : (s, 2) the task
        offset by ``margin`` with mitred corners (the band is surround minus task).
    names, owners (image-object index), overlap_areas, in_front, clutters (the owner
        counts as clutter) : one entry per part near the task; silhouettes, overlaps
        (silhouette ∩ task) : the same parts' convex polygons.
    """

    task: np.ndarray
    task_area: float
    margin: float = 0.0
    surround: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))
    names: list[str] = field(default_factory=list)
    owners: np.ndarray = field(default_factory=lambda: np.empty(0, int))
    silhouettes: ConvexPolygons = field(default_factory=ConvexPolygons.empty)
    overlaps: ConvexPolygons = field(default_factory=ConvexPolygons.empty)
    overlap_areas: np.ndarray = field(default_factory=lambda: np.empty(0))
    in_front: np.ndarray = field(default_factory=lambda: np.empty(0, bool))
    clutters: np.ndarray = field(default_factory=lambda: np.empty(0, bool))

    def area_by_name(self, parts: np.ndarray) -> dict[str, float]:
        """Summed overlap area (pixels^2) per object name of the ``parts`` (indices)."""
        areas: dict[str, float] = {}
        for part in parts:
            name = self.names[part]
            areas[name] = areas.get(name, 0.0) + float(self.overlap_areas[part])
        return areas


def image_overlap(context: Context) -> ImageOverlap:
    """The :class:`ImageOverlap` of ``context`` (use via ``context.shared``)."""
    workcell = context.workcell
    task = context.visible_task_outline
    task_area = polygon_area(task)
    if task_area <= 0:
        return ImageOverlap(task, task_area)
    margin = workcell.settings.clutter_margin * np.sqrt(task_area)
    surround = mitre_offset(task, margin, MITRE_LIMIT)
    camera_position = cast(np.ndarray, context.cam2world)[:3, 3]
    static, link2world = workcell.static_objects, context.link2world()
    if link2world is None:
        objects, moving = static, None
    else:
        objects = workcell.all_objects
        own_objects = workcell.own_objects
        moving = (own_objects.vertices, workcell.own_object_links[own_objects.owner], link2world)
    index, points, offsets = silhouette_points(
        static.vertices,
        context.world2cam,
        objects,
        workcell.camera_matrix,
        workcell.z_near,
        surround,
        moving,
    )
    hull_vertices, hull_offsets, clipped, clipped_offsets, overlap_areas = hulls_and_overlaps(
        points, offsets, task
    )
    outlines = ConvexPolygons(hull_vertices, hull_offsets)
    overlaps = ConvexPolygons(clipped, clipped_offsets)
    concave = workcell.concave[index]
    hulls = len(index)
    if concave.any():
        # A non-convex object's triangles image inside its hull's outline: none of them
        # can touch the task or its clutter band unless that outline does.
        facetted = index[concave]
        facetted = facetted[outlines.select(concave).clipped(surround).areas() > 0]
        bounds = np.concatenate([surround.min(axis=0), surround.max(axis=0)])
        facets = _facet_parts(context, facetted, link2world, bounds)
        outlines = outlines.select(~concave).concat(facets.outlines)
        overlaps = outlines.clipped(task)
        overlap_areas = overlaps.areas()
        hulls = int(np.count_nonzero(~concave))
        owners = np.concatenate([index[~concave], facets.owner])
    else:
        owners = index
    analysis = ImageOverlap(
        task,
        task_area,
        margin,
        surround,
        names=[objects.names[i] for i in owners],
        owners=owners,
        silhouettes=outlines,
        overlaps=overlaps,
        overlap_areas=overlap_areas,
        in_front=np.zeros(len(owners), dtype=bool),
        clutters=workcell.clutters[owners],
    )
    covering = analysis.overlap_areas > 0
    own = owners >= len(static.names)
    hit = np.flatnonzero(covering[:hulls] & ~own[:hulls])
    analysis.in_front[hit] = (
        workcell.static_plane_normals[owners[hit]] @ camera_position
        > workcell.static_plane_offsets[owners[hit]]
    )
    for slot in np.flatnonzero(covering[:hulls] & own[:hulls]):
        # Own slots exist only when the links are placed (link2world set).
        normal, offset = workcell.own_task_plane(
            owners[slot] - len(static.names), cast(np.ndarray, link2world)
        )
        analysis.in_front[slot] = normal @ camera_position > offset
    if hulls < len(owners):
        analysis.in_front[hulls:] = facets.normals @ camera_position > facets.offsets
    return analysis


def _facet_parts(context: Context, chosen: np.ndarray, link2world, bounds) -> SimpleNamespace:
    """The triangles of the non-convex objects ``chosen`` (image-object indices) near
    ``bounds``: owner (m,), outlines (m,), and their task planes normals (m, 3),
    offsets (m,)."""
    workcell = context.workcell
    parts = SimpleNamespace(
        owner=np.empty(0, int),
        outlines=ConvexPolygons.empty(),
        normals=np.empty((0, 3)),
        offsets=np.empty(0),
    )
    if len(chosen) == 0:
        return parts
    static_count = len(workcell.static_objects.names)
    static = workcell.static_facets
    picked = static.rows_of(np.sort(chosen))
    triangle_parts = [static.triangles[picked]]
    normal_parts = [static.normals[picked]]
    closed_parts, owner_parts = [static.closed[picked]], [static.owner[picked]]
    own_objects = np.sort(chosen[chosen >= static_count]) - static_count
    if link2world is not None and len(own_objects):
        own = workcell.own_facets_world(link2world, own_objects)
        triangle_parts.append(own.triangles)
        normal_parts.append(own.normals)
        closed_parts.append(own.closed)
        owner_parts.append(own.owner + static_count)
    triangles, normals = np.concatenate(triangle_parts), np.concatenate(normal_parts)
    closed, owner = np.concatenate(closed_parts), np.concatenate(owner_parts)
    camera_position = cast(np.ndarray, context.cam2world)[:3, 3]
    # any corner gives a triangle's side of its own plane
    toward = np.einsum("pi,pi->p", normals, triangles[:, 0] - camera_position)
    facing = ~closed | (toward < 0)
    triangles_cam = transform_points(context.world2cam, triangles[facing].reshape(-1, 3))
    kept, outlines = triangle_silhouettes(
        triangles_cam.reshape(-1, 3, 3), workcell.camera_matrix, workcell.z_near, bounds
    )
    rows = np.flatnonzero(facing)[kept]
    parts.owner = owner[rows]
    parts.outlines = outlines
    # task planes: precomputed for static facets, for own ones only on the rows kept
    static_rows = rows < len(picked)
    picked_static = picked[rows[static_rows]]
    parts.normals, parts.offsets = np.empty((len(rows), 3)), np.empty(len(rows))
    parts.normals[static_rows] = workcell.static_facet_normals[picked_static]
    parts.offsets[static_rows] = workcell.static_facet_offsets[picked_static]
    parts.normals[~static_rows], parts.offsets[~static_rows] = triangle_planes(
        triangles[rows[~static_rows]], workcell.task_vertices, *workcell.task_axes
    )
    return parts
