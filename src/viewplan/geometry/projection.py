"""Pinhole projection, near-plane clipping and image-plane silhouettes.

Camera frame convention (OpenCV, as in :func:`viewplan.geometry.transforms.look_at`):
+z is the optical axis, +x the image right, +y the image down. Pixels are (u, v) with
the origin at the top-left image corner.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache
from types import SimpleNamespace
from typing import Any, cast

import numpy as np
import shapely
from numpy.typing import ArrayLike

from viewplan.geometry.polygons import (
    MITRE_LIMIT,
    Array,
    ConvexPolygons,
    clip_convex_into,
    compiled,
    convex_hull,
    convex_hulls,
    hull_into,
    hulls_and_overlaps,
    mitre_offset,
    polygon_area,
)

Z_NEAR = 1.0e-2
"""Default near clipping distance (m) in front of the camera centre."""

EMPTY = shapely.Polygon()
"""The empty polygon (shared: building one costs a WKT parse)."""


def project_points(
    points_world: ArrayLike, camera_matrix: ArrayLike, world2cam: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Project world points to pixels.

    Parameters
    ----------
    points_world : (n, 3) metres, world frame.
    camera_matrix : (3, 3) calibration matrix K (pixels).
    world2cam : (4, 4) world -> camera.

    Returns
    -------
    pixels : (n, 2) (u, v) pixels; meaningless where ``depths <= 0``.
    depths : (n,) camera z (m); positive in front of the camera.
    """
    points_cam = np.asarray(points_world, dtype=float) @ world2cam[:3, :3].T + world2cam[:3, 3]
    return project_camera_points(points_cam, camera_matrix), points_cam[:, 2]


def project_camera_points(points_cam: ArrayLike, camera_matrix: ArrayLike) -> np.ndarray:
    """Pixels (n, 2) of camera-frame points (n, 3) with z > 0 (m)."""
    points = np.asarray(points_cam, dtype=float)
    homogeneous = points @ np.asarray(camera_matrix, dtype=float).T
    pixels: np.ndarray = homogeneous[:, :2] / homogeneous[:, 2:3]
    return pixels


def clip_to_near_plane(points_cam: ArrayLike, z_near: float = Z_NEAR) -> np.ndarray:
    """Points whose convex hull is the hull of ``points_cam`` cut by ``z >= z_near``.

    The kept points are those with ``z >= z_near`` plus, for every pair of one point in
    front and one behind, the point where their segment crosses the plane. Every hull
    edge that crosses the plane is such a pair, and every such crossing lies inside the
    hull, so the hull of the result is exactly the clipped hull.

    Parameters
    ----------
    points_cam : (n, 3) camera-frame points (m).
    z_near : near plane distance (m), > 0.

    Returns
    -------
    (m, 3) points with ``z >= z_near``; m = 0 when the whole set is behind the plane.
    """
    points = np.asarray(points_cam, dtype=float)
    in_front = points[:, 2] >= z_near
    if in_front.all():
        return points
    front: np.ndarray = points[in_front]
    behind = points[~in_front]
    if len(front) == 0:
        return front
    # Segment front_i -> behind_j crosses z = z_near at parameter t in (0, 1].
    dz = front[:, None, 2] - behind[None, :, 2]
    t = (front[:, None, 2] - z_near) / dz
    crossings = front[:, None, :] + t[..., None] * (behind[None, :, :] - front[:, None, :])
    crossings = crossings.reshape(-1, 3)
    crossings[:, 2] = z_near
    return np.concatenate([front, crossings])


def silhouette_outline(
    points_cam: ArrayLike, camera_matrix: ArrayLike, z_near: float = Z_NEAR
) -> np.ndarray:
    """Image of the convex hull of a camera-frame point set, clipped at the near plane,
    as (m, 2) counter-clockwise pixels (m < 3 when it lies wholly behind the near plane
    or projects to a segment or point)."""
    clipped = clip_to_near_plane(points_cam, z_near)
    if len(clipped) < 3:
        return np.empty((0, 2))
    return cast(np.ndarray, convex_hull(project_camera_points(clipped, camera_matrix)))


def task_outlines(
    points_cam: np.ndarray, camera_matrix: ArrayLike, z_near: float, image_size: Sequence[float]
) -> tuple[ConvexPolygons, ConvexPolygons]:
    """:func:`silhouette_outline` of n point sets at once, and the part of each inside
    the image (compiled).

    Parameters
    ----------
    points_cam : (n, v, 3) camera-frame points of each set (m).
    camera_matrix : (3, 3) K (pixels). z_near : near plane distance (m).
    image_size : (width, height) pixels.

    Returns
    -------
    whole, visible : n polygons each (pixels), counter-clockwise.
    """
    calibration = np.asarray(camera_matrix, dtype=float)
    width, height = (float(size) for size in image_size)
    whole, whole_offsets, visible, visible_offsets = _near_hulls(
        np.ascontiguousarray(points_cam, dtype=float).reshape(-1, np.shape(points_cam)[-2], 3),
        calibration[0, 0],
        calibration[1, 1],
        calibration[0, 2],
        calibration[1, 2],
        float(z_near),
        width,
        height,
    )
    return ConvexPolygons(whole, whole_offsets), ConvexPolygons(visible, visible_offsets)


@compiled
def _near_hulls(
    points_cam: Array, fx: float, fy: float, cx: float, cy: float, z_near: float,
    width: float, height: float,
) -> tuple[Array, Array, Array, Array]:  # fmt: skip
    """Kernel of :func:`task_outlines`: the near-plane cut is the points in front plus
    the crossings of every front-behind pair (see :func:`clip_to_near_plane`)."""
    n, v = points_cam.shape[0], points_cam.shape[1]
    room = v + (v * v) // 4 + 1
    whole = np.empty((n * room, 2))
    whole_offsets = np.zeros(n + 1, dtype=np.int64)
    visible = np.empty((n * (room + 4), 2))
    visible_offsets = np.zeros(n + 1, dtype=np.int64)
    points = np.empty((room, 2))
    rectangle = np.array([[0.0, 0.0], [width, 0.0], [width, height], [0.0, height]])
    work, spare = np.empty((room + 4, 2)), np.empty((room + 4, 2))
    for c in range(n):
        count = 0
        for i in range(v):
            x, y, z = points_cam[c, i, 0], points_cam[c, i, 1], points_cam[c, i, 2]
            if z >= z_near:
                points[count, 0], points[count, 1] = x / z * fx + cx, y / z * fy + cy
                count += 1
                for j in range(v):
                    if points_cam[c, j, 2] < z_near:
                        t = (z - z_near) / (z - points_cam[c, j, 2])
                        px = x + t * (points_cam[c, j, 0] - x)
                        py = y + t * (points_cam[c, j, 1] - y)
                        points[count, 0] = px / z_near * fx + cx
                        points[count, 1] = py / z_near * fy + cy
                        count += 1
        start = whole_offsets[c]
        size = hull_into(points[:count], whole, start) if count >= 3 else 0
        whole_offsets[c + 1] = start + size
        outline = whole[start : start + size]
        begin = visible_offsets[c]
        if size >= 3 and (
            outline[:, 0].min() < 0
            or outline[:, 1].min() < 0
            or outline[:, 0].max() > width
            or outline[:, 1].max() > height
        ):
            size = clip_convex_into(outline, rectangle, work, spare)
            visible[begin : begin + size] = work[:size]
        else:
            visible[begin : begin + size] = outline
        visible_offsets[c + 1] = begin + size
    return whole[: whole_offsets[n]], whole_offsets, visible[: visible_offsets[n]], visible_offsets


def silhouette(
    points_cam: ArrayLike, camera_matrix: ArrayLike, z_near: float = Z_NEAR
) -> shapely.Polygon:
    """:func:`silhouette_outline` as a shapely polygon (empty when of zero area)."""
    return outline_polygon(silhouette_outline(points_cam, camera_matrix, z_near))


def outline_polygon(outline: np.ndarray) -> shapely.Polygon:
    """A (m, 2) convex outline (pixels) as a shapely polygon; empty if m < 3."""
    return shapely.Polygon(outline) if len(outline) >= 3 else EMPTY


def image_polygon(image_size: Sequence[float]) -> shapely.Polygon:
    """The image rectangle ``[0, width] x [0, height]`` (pixels) as a polygon."""
    width, height = image_size
    return _image_rectangle(float(width), float(height))


@lru_cache(maxsize=8)
def _image_rectangle(width: float, height: float) -> shapely.Polygon:
    """Built once per image size (shapely geometries are immutable)."""
    return shapely.box(0.0, 0.0, width, height)


def clip_to_image(polygon: shapely.Geometry, image_size: Sequence[float]) -> shapely.Geometry:
    """Part of ``polygon`` (pixels) inside the image rectangle (``polygon`` itself
    when it already lies inside)."""
    width, height = image_size
    xmin, ymin, xmax, ymax = polygon.bounds
    if polygon.is_empty or (xmin >= 0 and ymin >= 0 and xmax <= width and ymax <= height):
        return polygon
    return shapely.intersection(polygon, image_polygon(image_size))


def hull_silhouettes(
    points_cam: np.ndarray, hulls: Any, camera_matrix: ArrayLike, z_near: float, bounds: np.ndarray
) -> tuple[np.ndarray, ConvexPolygons]:
    """Silhouettes of the convex hulls among stacked ones whose image box nears
    ``bounds``, all at once (compiled).

    Hulls crossing the near plane are cut by it: their vertices in front plus the
    crossing points of their hull edges. Hulls wholly behind it are left out.

    Parameters
    ----------
    points_cam : (N, 3) camera-frame vertices of every hull, hull after hull (m).
    hulls : their layout, with ``starts`` (k,), ``edges`` (E, 2) and ``edge_owner``
        (E,) (see :class:`viewplan.evaluation.workcell.ImageObjects`).
    camera_matrix : (3, 3) K (pixels). z_near : near plane distance (m).
    bounds : (xmin, ymin, xmax, ymax) pixels.

    Returns
    -------
    index : (m,) the hulls kept. outlines : their m convex image polygons (pixels).
    """
    index, points, offsets = silhouette_points(
        points_cam, np.eye(4), hulls, camera_matrix, z_near, np.reshape(bounds, (2, 2))
    )
    return index, ConvexPolygons(*convex_hulls(points, offsets))


def silhouette_points(
    vertices: np.ndarray,
    world2cam: np.ndarray,
    hulls: Any,
    camera_matrix: ArrayLike,
    z_near: float,
    near: np.ndarray,
    moving: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The image points whose convex hulls are :func:`hull_silhouettes`' outlines
    (compiled).

    Parameters
    ----------
    vertices : (S, 3) vertices in a frame ``world2cam`` (4, 4) maps to the camera's (m).
    hulls : the layout of ``vertices`` then the moving vertices (as for
        :func:`hull_silhouettes`).
    near : (p, 2) pixels; hulls whose image box meets the box of these are kept.
    moving : more vertices (O, 3), each in the frame of a link: the link index (O,)
        and the links' frames (L, 4, 4) into the frame of ``vertices``; or None.

    Returns
    -------
    index (m,) of the hulls kept, points (M, 2) pixels, offsets (m + 1,) grouping them.
    """
    calibration = np.asarray(camera_matrix, dtype=float)
    if moving is None:
        moving = (np.empty((0, 3)), np.empty(0, dtype=np.int64), np.empty((0, 4, 4)))
    own, own_links, link2world = moving
    return cast(
        tuple[np.ndarray, np.ndarray, np.ndarray],
        _silhouette_points(
            np.ascontiguousarray(vertices, dtype=float),
            np.ascontiguousarray(own, dtype=float),
            np.asarray(own_links, dtype=np.int64),
            np.ascontiguousarray(link2world, dtype=float),
            np.ascontiguousarray(world2cam, dtype=float),
            np.asarray(hulls.starts, dtype=np.int64),
            np.asarray(hulls.edges, dtype=np.int64).reshape(-1, 2),
            np.asarray(hulls.edge_owner, dtype=np.int64),
            calibration[0, 0],
            calibration[1, 1],
            calibration[0, 2],
            calibration[1, 2],
            float(z_near),
            np.asarray(near, dtype=float),
        ),
    )


@compiled
def _silhouette_points(
    vertices: Array, own: Array, own_links: Array, link2world: Array, world2cam: Array,
    starts: Array, edges: Array, edge_owner: Array, fx: float, fy: float, cx: float,
    cy: float, z_near: float, near: Array,
) -> tuple[Array, Array, Array]:  # fmt: skip
    """Kernel of :func:`silhouette_points`."""
    k, static = len(starts), len(vertices)
    total = static + len(own)
    bounds = np.array([near[:, 0].min(), near[:, 1].min(), near[:, 0].max(), near[:, 1].max()])
    points_cam = np.empty((total, 3))
    for v in range(total):
        if v < static:
            x, y, z = vertices[v, 0], vertices[v, 1], vertices[v, 2]
        else:
            frame, p = link2world[own_links[v - static]], own[v - static]
            x = frame[0, 0] * p[0] + frame[0, 1] * p[1] + frame[0, 2] * p[2] + frame[0, 3]
            y = frame[1, 0] * p[0] + frame[1, 1] * p[1] + frame[1, 2] * p[2] + frame[1, 3]
            z = frame[2, 0] * p[0] + frame[2, 1] * p[1] + frame[2, 2] * p[2] + frame[2, 3]
        for row in range(3):
            points_cam[v, row] = (
                world2cam[row, 0] * x + world2cam[row, 1] * y + world2cam[row, 2] * z
            ) + world2cam[row, 3]
    chosen = np.zeros(k, dtype=np.bool_)
    crossing = np.zeros(k, dtype=np.bool_)
    pixels = np.empty((total, 2))
    for i in range(k):
        stop = starts[i + 1] if i + 1 < k else total
        any_front, all_front = False, True
        low_x, low_y, high_x, high_y = np.inf, np.inf, -np.inf, -np.inf
        for v in range(starts[i], stop):
            depth = points_cam[v, 2]
            front = depth >= z_near
            any_front |= front
            all_front &= front
            scale = 1.0 / max(depth, z_near)
            u, w = points_cam[v, 0] * scale * fx + cx, points_cam[v, 1] * scale * fy + cy
            pixels[v, 0], pixels[v, 1] = u, w
            low_x, low_y = min(low_x, u), min(low_y, w)
            high_x, high_y = max(high_x, u), max(high_y, w)
        in_box = (
            high_x >= bounds[0]
            and high_y >= bounds[1]
            and low_x <= bounds[2]
            and low_y <= bounds[3]
        )
        crossing[i] = not all_front
        chosen[i] = any_front and (in_box or not all_front)
    counts = np.zeros(k, dtype=np.int64)
    owner_of = np.empty(total, dtype=np.int64)
    for i in range(k):
        stop = starts[i + 1] if i + 1 < k else total
        owner_of[starts[i] : stop] = i
        if chosen[i]:
            for v in range(starts[i], stop):
                counts[i] += points_cam[v, 2] >= z_near
    for e in range(len(edges)):
        i = edge_owner[e]
        if chosen[i] and crossing[i]:
            counts[i] += (points_cam[edges[e, 0], 2] >= z_near) != (
                points_cam[edges[e, 1], 2] >= z_near
            )
    index = np.flatnonzero(chosen)
    offsets = np.zeros(len(index) + 1, dtype=np.int64)
    slot_of = np.full(k, -1, dtype=np.int64)
    for slot in range(len(index)):
        slot_of[index[slot]] = slot
        offsets[slot + 1] = offsets[slot] + counts[index[slot]]
    points = np.empty((offsets[-1], 2))
    cursor = offsets[:-1].copy()
    for v in range(total):
        slot = slot_of[owner_of[v]]
        if slot >= 0 and points_cam[v, 2] >= z_near:
            points[cursor[slot]] = pixels[v]
            cursor[slot] += 1
    for e in range(len(edges)):
        slot = slot_of[edge_owner[e]]
        if slot < 0 or not crossing[edge_owner[e]]:
            continue
        a, b = points_cam[edges[e, 0]], points_cam[edges[e, 1]]
        if (a[2] >= z_near) == (b[2] >= z_near):
            continue
        t = (z_near - a[2]) / (b[2] - a[2])
        points[cursor[slot], 0] = (a[0] + t * (b[0] - a[0])) / z_near * fx + cx
        points[cursor[slot], 1] = (a[1] + t * (b[1] - a[1])) / z_near * fy + cy
        cursor[slot] += 1
    return index, points, offsets


def triangle_silhouettes(
    triangles_cam: ArrayLike,
    camera_matrix: ArrayLike,
    z_near: float,
    bounds: ArrayLike | None = None,
) -> tuple[np.ndarray, ConvexPolygons]:
    """Image polygons of triangles, each cut by the near plane, all at once.

    Parameters
    ----------
    triangles_cam : (P, 3, 3) camera-frame corners (m).
    camera_matrix : (3, 3) K (pixels). z_near : near plane distance (m).
    bounds : (xmin, ymin, xmax, ymax) pixels to keep triangles near, or None (all).

    Returns
    -------
    index : (m,) the triangles kept (some part in front of the near plane, and near
        ``bounds``). outlines : their m image polygons (pixels).
    """
    triangles = np.asarray(triangles_cam, dtype=float).reshape(-1, 3, 3)
    if bounds is None:
        bounds = np.array([-np.inf, -np.inf, np.inf, np.inf])
    layout = _triangle_layout(len(triangles))
    return hull_silhouettes(
        triangles.reshape(-1, 3), layout, camera_matrix, z_near, np.asarray(bounds)
    )


@lru_cache(maxsize=32)
def _triangle_layout(count: int) -> SimpleNamespace:
    """:func:`hull_silhouettes` layout of ``count`` triangles stacked corner after corner."""
    first = np.arange(count) * 3
    edges = np.stack([first, first + 1, first + 1, first + 2, first + 2, first], axis=1)
    return SimpleNamespace(
        starts=first,
        owner=np.repeat(np.arange(count), 3),
        edges=edges.reshape(-1, 2),
        edge_owner=np.repeat(np.arange(count), 3),
    )


def image_parts(
    vertices: np.ndarray,
    world2cam: np.ndarray,
    camera_position: np.ndarray,
    hulls: Any,
    static_count: int,
    camera_matrix: ArrayLike,
    z_near: float,
    tasks: ConvexPolygons,
    margin_scale: float,
    moving: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray],
    planes: tuple[np.ndarray, np.ndarray],
) -> SimpleNamespace:
    """For n candidate views at once (compiled, one call): each view's task image area,
    clutter margin and mitred surround, and the convex image parts of the hulls near
    that surround (:func:`silhouette_points`), each clipped by the task.

    Parameters
    ----------
    vertices : (S, 3) world vertices of the static hulls; ``hulls`` the layout of them
        and then the moving hulls, the first ``static_count`` hulls static.
    world2cam : (n, 4, 4); camera_position : (n, 3) the views' centres (world, m).
    camera_matrix : (3, 3) K (pixels). z_near : m.
    tasks : n visible task outlines (pixels, counter-clockwise).
    margin_scale : the margin is this times the square root of the task's area.
    moving : the moving hulls' vertices (O, 3) in their links' frames, their link
        indices (O,), link frames (n, L, 4, 4) in the world, and (n,) whether a view has
        them placed (else only the static hulls are imaged).
    planes : normals (static_count, 3) and offsets (static_count,) of the planes
        separating each static hull from the task (its side positive).

    Returns
    -------
    A namespace: ``task_area``, ``margin`` (n,); ``surround`` (n polygons);
    ``part_offsets`` (n + 1,) grouping the parts by view; per part ``owner`` (hull
    index), ``outlines`` and ``overlaps`` (polygons: the hull's image and its part in
    the task), ``overlap_area`` and ``in_front`` (a static part overlapping the task
    whose plane has the camera on its side; moving parts False).
    """
    calibration = np.asarray(camera_matrix, dtype=float)
    own, own_links, link2world, placed = moving
    normals, offsets = planes
    parts = _image_parts(
        np.ascontiguousarray(vertices, dtype=float),
        np.ascontiguousarray(own, dtype=float),
        np.asarray(own_links, dtype=np.int64),
        np.ascontiguousarray(link2world, dtype=float),
        np.asarray(placed, dtype=np.bool_),
        np.ascontiguousarray(world2cam, dtype=float),
        np.ascontiguousarray(camera_position, dtype=float),
        np.asarray(hulls.starts, dtype=np.int64),
        np.asarray(hulls.edges, dtype=np.int64).reshape(-1, 2),
        np.asarray(hulls.edge_owner, dtype=np.int64),
        int(static_count),
        calibration[0, 0],
        calibration[1, 1],
        calibration[0, 2],
        calibration[1, 2],
        float(z_near),
        np.ascontiguousarray(tasks.vertices, dtype=float),
        np.asarray(tasks.offsets, dtype=np.int64),
        float(margin_scale),
        MITRE_LIMIT,
        np.ascontiguousarray(normals, dtype=float).reshape(-1, 3),
        np.ascontiguousarray(offsets, dtype=float).reshape(-1),
    )
    (task_area, margin, surround, surround_offsets, part_offsets, owner) = parts[:6]
    (outlines, outline_offsets, overlaps, overlap_offsets, overlap_area, in_front) = parts[6:]
    return SimpleNamespace(
        task_area=task_area,
        margin=margin,
        surround=ConvexPolygons(surround, surround_offsets),
        part_offsets=part_offsets,
        owner=owner,
        outlines=ConvexPolygons(outlines, outline_offsets),
        overlaps=ConvexPolygons(overlaps, overlap_offsets),
        overlap_area=overlap_area,
        in_front=in_front,
    )


@compiled
def _image_parts(
    vertices: Array, own: Array, own_links: Array, link2world: Array, placed: Array,
    world2cam: Array, camera_position: Array, starts: Array, edges: Array, edge_owner: Array,
    static_count: int,
    fx: float, fy: float, cx: float, cy: float, z_near: float, tasks: Array,
    task_offsets: Array, margin_scale: float, limit: float, normals: Array, offsets: Array,
) -> tuple[Array, ...]:  # fmt: skip
    """Kernel of :func:`image_parts`: per view the kernels one view would call."""
    n = len(world2cam)
    static_edges = 0
    while static_edges < len(edge_owner) and edge_owner[static_edges] < static_count:
        static_edges += 1
    task_area, margin = np.zeros(n), np.zeros(n)
    surround_offsets = np.zeros(n + 1, dtype=np.int64)
    part_offsets = np.zeros(n + 1, dtype=np.int64)
    surrounds = []  # numba infers each list's type from its appends
    owners = []
    outline_parts = []
    outline_sizes = []
    overlap_parts = []
    overlap_sizes = []
    areas = []
    for c in range(n):
        task = tasks[task_offsets[c] : task_offsets[c + 1]]
        area = polygon_area(task)
        task_area[c] = area
        surround_offsets[c + 1] = surround_offsets[c]
        part_offsets[c + 1] = part_offsets[c]
        if area <= 0:
            continue
        margin[c] = margin_scale * np.sqrt(area)
        surround = mitre_offset(task, margin[c], limit)
        surrounds.append(surround)
        surround_offsets[c + 1] += len(surround)
        if placed[c]:
            index, points, groups = _silhouette_points(
                vertices, own, own_links, link2world[c], world2cam[c], starts, edges,
                edge_owner, fx, fy, cx, cy, z_near, surround,
            )  # fmt: skip
        else:
            index, points, groups = _silhouette_points(
                vertices, own[:0], own_links[:0], link2world[c], world2cam[c],
                starts[:static_count], edges[:static_edges], edge_owner[:static_edges],
                fx, fy, cx, cy, z_near, surround,
            )  # fmt: skip
        hull, hull_offsets, clipped, clipped_offsets, overlap = hulls_and_overlaps(
            points, groups, task
        )
        owners.append(index)
        outline_parts.append(hull)
        outline_sizes.append(np.diff(hull_offsets))
        overlap_parts.append(clipped)
        overlap_sizes.append(np.diff(clipped_offsets))
        areas.append(overlap)
        part_offsets[c + 1] += len(index)
    parts = part_offsets[n]
    owner = _joined(owners, np.empty(0, dtype=np.int64), parts)
    overlap_area = _joined(areas, np.empty(0), parts)
    in_front = np.zeros(parts, dtype=np.bool_)
    for c in range(n):
        x, y, z = camera_position[c, 0], camera_position[c, 1], camera_position[c, 2]
        for p in range(part_offsets[c], part_offsets[c + 1]):
            i = owner[p]
            if i < static_count and overlap_area[p] > 0:
                side = normals[i, 0] * x + normals[i, 1] * y + normals[i, 2] * z
                in_front[p] = side > offsets[i]
    return (
        task_area, margin, _joined_rows(surrounds), surround_offsets, part_offsets, owner,
        _joined_rows(outline_parts), _offsets(outline_sizes, parts),
        _joined_rows(overlap_parts), _offsets(overlap_sizes, parts), overlap_area, in_front,
    )  # fmt: skip


@compiled
def _joined(pieces: Any, like: Array, size: int) -> Array:
    """The 1-D arrays ``pieces`` (a list, of ``like``'s dtype) end to end, ``size``
    entries in all."""
    joined = np.empty(size, dtype=like.dtype)
    at = 0
    for piece in pieces:
        joined[at : at + len(piece)] = piece
        at += len(piece)
    return joined


@compiled
def _joined_rows(pieces: Any) -> Array:
    """The (m_i, 2) arrays ``pieces`` (a list) stacked."""
    size = 0
    for piece in pieces:
        size += len(piece)
    joined = np.empty((size, 2))
    at = 0
    for piece in pieces:
        joined[at : at + len(piece)] = piece
        at += len(piece)
    return joined


@compiled
def _offsets(sizes: Any, count: int) -> Array:
    """(count + 1,) CSR offsets of the groups whose sizes are the arrays ``sizes`` (a
    list) end to end."""
    offsets = np.zeros(count + 1, dtype=np.int64)
    at = 0
    for group in sizes:
        for size in group:
            offsets[at + 1] = offsets[at] + size
            at += 1
    return offsets
