"""Pinhole projection, near-plane clipping and image-plane silhouettes.

Camera frame convention (OpenCV, as in :func:`viewplan.geometry.transforms.look_at`):
+z is the optical axis, +x the image right, +y the image down. Pixels are (u, v) with
the origin at the top-left image corner.
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import lru_cache
from types import SimpleNamespace
from typing import Any

import numpy as np
import shapely
from numpy.typing import ArrayLike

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


def silhouette(
    points_cam: ArrayLike, camera_matrix: ArrayLike, z_near: float = Z_NEAR
) -> shapely.Polygon:
    """Image of the convex hull of a camera-frame point set, clipped at the near plane.

    Parameters
    ----------
    points_cam : (n, 3) camera-frame points (m).
    camera_matrix : (3, 3) K (pixels).
    z_near : near plane distance (m).

    Returns
    -------
    Convex polygon in pixels; empty when the set lies wholly behind the near plane
    or projects to a segment or point (zero area).
    """
    clipped = clip_to_near_plane(points_cam, z_near)
    if len(clipped) < 3:
        return EMPTY
    # The convex hull of a line string through the points is theirs (and cheap to build).
    hull = shapely.convex_hull(shapely.linestrings(project_camera_points(clipped, camera_matrix)))
    return hull if isinstance(hull, shapely.Polygon) else EMPTY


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
) -> tuple[np.ndarray, np.ndarray]:
    """Silhouettes of the convex hulls among stacked ones whose image box nears
    ``bounds``, all at once.

    Hulls crossing the near plane are cut by it: their vertices in front plus the
    crossing points of their hull edges. Hulls wholly behind it are left out.

    Parameters
    ----------
    points_cam : (N, 3) camera-frame vertices of every hull, hull after hull (m).
    hulls : their layout, with ``starts`` (k,), ``owner`` (N,), ``edges`` (E, 2) and
        ``edge_owner`` (E,) (see :class:`viewplan.evaluation.workcell.ImageObjects`).
    camera_matrix : (3, 3) K (pixels). z_near : near plane distance (m).
    bounds : (xmin, ymin, xmax, ymax) pixels.

    Returns
    -------
    index : (m,) the hulls kept. outlines : (m,) their convex image polygons (pixels).
    """
    if len(hulls.starts) == 0:
        return np.empty(0, int), np.empty(0, object)
    calibration = np.asarray(camera_matrix, dtype=float)
    focal, principal = calibration[[0, 1], [0, 1]], calibration[:2, 2]
    depth = points_cam[:, 2]
    in_front = depth >= z_near
    pixels = points_cam[:, :2] / np.maximum(depth, z_near)[:, None] * focal + principal
    low = np.minimum.reduceat(pixels, hulls.starts)
    high = np.maximum.reduceat(pixels, hulls.starts)
    in_box = np.all((high >= bounds[:2]) & (low <= bounds[2:]), axis=1)
    any_front = np.logical_or.reduceat(in_front, hulls.starts)
    crossing = ~np.logical_and.reduceat(in_front, hulls.starts)
    chosen = any_front & (in_box | crossing)
    candidate = np.flatnonzero(chosen)
    if len(candidate) == 0:
        return candidate, np.empty(0, object)
    keep = chosen[hulls.owner] & in_front
    points, owners = pixels[keep], hulls.owner[keep]
    if crossing[candidate].any():
        start, end = hulls.edges[:, 0], hulls.edges[:, 1]
        cut = chosen[hulls.edge_owner] & (in_front[start] != in_front[end])
        a, b = points_cam[start[cut]], points_cam[end[cut]]
        t = (z_near - a[:, 2]) / (b[:, 2] - a[:, 2])
        crossings = a[:, :2] + t[:, None] * (b[:, :2] - a[:, :2])
        crossings = crossings / z_near * focal + principal
        owners = np.concatenate([owners, hulls.edge_owner[cut]])
        order = np.argsort(owners, kind="stable")
        points, owners = np.concatenate([points, crossings])[order], owners[order]
    compact = np.searchsorted(candidate, owners)
    # A line string through the points in any order has their convex hull, and is far
    # cheaper for GEOS to build than a multipoint.
    outlines = shapely.convex_hull(shapely.linestrings(points, indices=compact))
    return candidate, outlines


def triangle_silhouettes(
    triangles_cam: ArrayLike,
    camera_matrix: ArrayLike,
    z_near: float,
    bounds: ArrayLike | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Image polygons of triangles, each cut by the near plane, all at once.

    Parameters
    ----------
    triangles_cam : (P, 3, 3) camera-frame corners (m).
    camera_matrix : (3, 3) K (pixels). z_near : near plane distance (m).
    bounds : (xmin, ymin, xmax, ymax) pixels to keep triangles near, or None (all).

    Returns
    -------
    index : (m,) the triangles kept (some part in front of the near plane, and near
        ``bounds``). outlines : (m,) their image polygons (pixels).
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
