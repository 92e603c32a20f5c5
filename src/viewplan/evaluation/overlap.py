"""Which objects cover or surround the task in the image, and from which side.

Shared by the occlusion and clutter tests, computed once per candidate; for a batch of
candidates (``Evaluator.evaluate_many``) in one compiled call for all of them
(:func:`image_overlaps`, :func:`~viewplan.geometry.projection.image_parts`), each
equal to the candidate's own.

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
from functools import cached_property
from types import SimpleNamespace
from typing import TYPE_CHECKING, cast

import numpy as np

from viewplan.evaluation.base import Context
from viewplan.geometry.polygons import ConvexPolygons, clutter_areas, image_areas
from viewplan.geometry.projection import image_parts, triangle_silhouettes
from viewplan.geometry.separation import triangle_planes
from viewplan.geometry.transforms import transform_points

if TYPE_CHECKING:
    from viewplan.evaluation.workcell import Workcell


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

    @cached_property
    def occluded_area(self) -> float:
        """Area (pixels^2) of the union of the overlaps of the parts in front."""
        return self.overlaps.union_area(self.in_front)

    @cached_property
    def clutter(self) -> tuple[float, float, np.ndarray]:
        """Clutter's areas (pixels^2): the union of the overlaps of the touching clutter
        parts behind the task; the union of the clutter parts within the band around
        it; and (parts,) which clutter parts cover some of the surround."""
        touching = (self.overlap_areas > 0) & self.clutters
        silhouettes, overlaps = self.silhouettes, self.overlaps
        return cast(
            tuple[float, float, np.ndarray],
            clutter_areas(
                silhouettes.vertices,
                silhouettes.offsets,
                overlaps.vertices,
                overlaps.offsets,
                self.surround,
                self.clutters,
                touching & ~self.in_front,
            ),
        )

    def area_by_name(self, parts: np.ndarray) -> dict[str, float]:
        """Summed overlap area (pixels^2) per object name of the ``parts`` (indices)."""
        areas: dict[str, float] = {}
        for part in parts:
            name = self.names[part]
            areas[name] = areas.get(name, 0.0) + float(self.overlap_areas[part])
        return areas


def image_overlap(context: Context) -> ImageOverlap:
    """The :class:`ImageOverlap` of ``context`` (use via ``context.shared``)."""
    link2world, task = context.link2world(), context.visible_task_outline
    frames = np.empty((0, 4, 4)) if link2world is None else link2world
    return image_overlaps(
        context.workcell,
        cast(np.ndarray, context.cam2world)[None],
        context.world2cam[None],
        ConvexPolygons(task, np.array([0, len(task)])),
        frames[None],
        np.array([link2world is not None]),
    )[0]


def image_overlaps(
    workcell: Workcell,
    cam2world: np.ndarray,
    world2cam: np.ndarray,
    tasks: ConvexPolygons,
    link2world: np.ndarray,
    placed: np.ndarray,
) -> list[ImageOverlap]:
    """The :class:`ImageOverlap` of n views at once (one compiled call builds every
    view's image parts), each equal to :func:`image_overlap` of it alone.

    Parameters
    ----------
    cam2world, world2cam : (n, 4, 4). tasks : n visible task outlines (pixels).
    link2world : (n, L, 4, 4) the camera robot's link frames of each view, used where
        ``placed`` (n,) (else the robot's moving links are not imaged: no joints).
    """
    static_count = len(workcell.static_objects.names)
    own = workcell.own_objects
    parts = image_parts(
        workcell.static_objects.vertices,
        world2cam,
        cam2world[:, :3, 3],
        workcell.all_objects,
        static_count,
        workcell.camera_matrix,
        workcell.z_near,
        tasks,
        workcell.settings.clutter_margin,
        (own.vertices, workcell.own_object_links[own.owner], link2world, placed),
        (workcell.static_plane_normals, workcell.static_plane_offsets),
    )
    # parts of the camera robot's own links covering the task: their planes move
    # (non-convex ones become triangles, see _with_facets)
    in_front = parts.in_front
    for slot in np.flatnonzero(
        (parts.overlap_area > 0) & (parts.owner >= static_count) & ~workcell.concave[parts.owner]
    ).tolist():
        view = int(np.searchsorted(parts.part_offsets, slot, side="right")) - 1
        # Own slots exist only when the links are placed (link2world set).
        normal, offset = workcell.own_task_plane(
            int(parts.owner[slot]) - static_count, link2world[view]
        )
        in_front[slot] = normal @ cam2world[view, :3, 3] > offset
    clutters = workcell.clutters[parts.owner]
    outlines, overlaps = parts.outlines, parts.overlaps
    covered, behind, around, near = image_areas(
        outlines.vertices,
        outlines.offsets,
        overlaps.vertices,
        overlaps.offsets,
        parts.part_offsets,
        parts.surround.vertices,
        parts.surround.offsets,
        in_front,
        clutters,
        parts.overlap_area,
    )
    facetted = bool(workcell.concave.any())
    names = workcell.all_objects.names
    analyses = []
    bounds = parts.part_offsets.tolist()
    for c, (area, margin, occluded, behind_area, around_area) in enumerate(
        zip(
            parts.task_area.tolist(),
            parts.margin.tolist(),
            covered.tolist(),
            behind.tolist(),
            around.tolist(),
            strict=True,
        )
    ):
        task = tasks[c]
        if area <= 0:
            analyses.append(ImageOverlap(task, area))
            continue
        start, stop = bounds[c], bounds[c + 1]
        owners = parts.owner[start:stop]
        analysis = ImageOverlap(
            task,
            area,
            margin,
            parts.surround[c],
            names=[names[i] for i in owners.tolist()],
            owners=owners,
            silhouettes=outlines.range(start, stop),
            overlaps=overlaps.range(start, stop),
            overlap_areas=parts.overlap_area[start:stop],
            in_front=in_front[start:stop],
            clutters=clutters[start:stop],
        )
        if facetted and workcell.concave[owners].any():
            frames = link2world[c] if placed[c] else None
            analysis = _with_facets(analysis, workcell, cam2world[c], world2cam[c], frames)
        else:
            analysis.occluded_area = occluded
            analysis.clutter = (behind_area, around_area, near[start:stop])
        analyses.append(analysis)
    return analyses


def _with_facets(
    analysis: ImageOverlap, workcell: Workcell, cam2world, world2cam, link2world
) -> ImageOverlap:
    """``analysis`` with each non-convex object's hull part replaced by its triangles
    near the surround (their outlines, overlaps, areas and depth order)."""
    # A non-convex object's triangles image inside its hull's outline: none of them can
    # touch the task or its clutter band unless that outline does.
    owners, surround = analysis.owners, analysis.surround
    concave = workcell.concave[owners]
    facetted = owners[concave]
    facetted = facetted[analysis.silhouettes.select(concave).clipped(surround).areas() > 0]
    bounds = np.concatenate([surround.min(axis=0), surround.max(axis=0)])
    facets = _facet_parts(workcell, cam2world, world2cam, facetted, link2world, bounds)
    outlines = analysis.silhouettes.select(~concave).concat(facets.outlines)
    overlaps = outlines.clipped(analysis.task)
    owners = np.concatenate([owners[~concave], facets.owner])
    in_front = np.concatenate(
        [analysis.in_front[~concave], facets.normals @ cam2world[:3, 3] > facets.offsets]
    )
    return ImageOverlap(
        analysis.task,
        analysis.task_area,
        analysis.margin,
        surround,
        names=[workcell.all_objects.names[i] for i in owners.tolist()],
        owners=owners,
        silhouettes=outlines,
        overlaps=overlaps,
        overlap_areas=overlaps.areas(),
        in_front=in_front,
        clutters=workcell.clutters[owners],
    )


def _facet_parts(
    workcell: Workcell, cam2world, world2cam, chosen: np.ndarray, link2world, bounds
) -> SimpleNamespace:
    """The triangles of the non-convex objects ``chosen`` (image-object indices) near
    ``bounds`` seen from ``cam2world``: owner (m,), outlines (m,), and their task planes
    normals (m, 3), offsets (m,)."""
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
    camera_position = cam2world[:3, 3]
    # any corner gives a triangle's side of its own plane
    toward = np.einsum("pi,pi->p", normals, triangles[:, 0] - camera_position)
    facing = ~closed | (toward < 0)
    triangles_cam = transform_points(world2cam, triangles[facing].reshape(-1, 3))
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
