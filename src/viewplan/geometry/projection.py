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
    Array,
    ConvexPolygons,
    clip_convex_into,
    compiled,
    convex_hull,
    convex_hulls,
    hull_into,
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
