"""Separating planes between triangles and one convex polytope, by the separating axis
theorem, many triangles at once.

A triangle and a convex polytope are disjoint exactly when one of these axes separates
their projections: the triangle's normal, the polytope's face normals, and the cross
products of a triangle edge with a polytope edge. The axis of largest gap gives the
plane; for touching or overlapping pairs it is the axis of least overlap (for a
triangle lying on a polytope face, that face's plane).
"""

from __future__ import annotations

import functools
import types

import numpy as np
from scipy.spatial import ConvexHull

PARALLEL = 1e-12
"""Squared length below which an edge cross product counts as zero (parallel edges)."""

COPLANAR = 1e-9
"""1 - cos of the angle below which two adjacent hull triangles count as one face."""


def polytope_axes(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unique unit face normals (F, 3) and edge directions (E, 3) of the convex hull
    of ``vertices`` (n, 3), up to sign.

    Only true edges count (between two faces of different normals): the diagonals qhull
    draws inside a face lie in the face's plane, so crossing a triangle side with one
    gives no axis the separating axis theorem needs.
    """
    hull = ConvexHull(vertices)
    normals = hull.equations[:, :3]
    simplices, neighbours = hull.simplices, hull.neighbors  # neighbour k faces vertex k
    corner = np.arange(3)
    starts = simplices[:, (corner + 1) % 3].ravel()
    ends = simplices[:, (corner + 2) % 3].ravel()
    faces = np.repeat(np.arange(len(simplices)), 3)
    bend = np.einsum("fi,fi->f", normals[faces], normals[neighbours.ravel()])
    true_edge = bend < 1.0 - COPLANAR
    directions = vertices[ends[true_edge]] - vertices[starts[true_edge]]
    return _unique_directions(normals), _unique_directions(directions)


def triangle_planes(
    triangles: np.ndarray, vertices: np.ndarray, normals: np.ndarray, edges: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Plane ``normal . x = offset`` between each triangle and a convex polytope, the
    polytope on its negative side and the triangle on its positive side.

    Parameters
    ----------
    triangles : (T, 3, 3) triangle corners (m).
    vertices : (V, 3) the polytope's vertices (m).
    normals, edges : its face normals and edge directions (:func:`polytope_axes`).

    Returns
    -------
    normal : (T, 3) unit vectors from the polytope toward each triangle.
    offset : (T,) metres.
    """
    triangles = np.ascontiguousarray(triangles, dtype=float).reshape(-1, 3, 3)
    normal = np.empty((len(triangles), 3))
    offset = np.empty(len(triangles))
    if len(triangles):
        _kernels().triangle_planes_into(
            triangles,
            np.ascontiguousarray(vertices, dtype=float),
            np.ascontiguousarray(normals, dtype=float).reshape(-1, 3),
            np.ascontiguousarray(edges, dtype=float).reshape(-1, 3),
            PARALLEL,
            normal,
            offset,
        )
    return normal, offset


@functools.cache
def _kernels() -> types.ModuleType:
    """The compiled kernels, imported on first use (numba loads in ~0.3 s; the first
    call compiles the kernel or loads it from numba's on-disk cache)."""
    from viewplan.geometry import separation_kernels

    return separation_kernels


def _unique_directions(vectors: np.ndarray) -> np.ndarray:
    """Unit directions (m, 3) of nonzero ``vectors`` (n, 3), one per line (sign and
    duplicates within 1e-9 removed)."""
    length = np.linalg.norm(vectors, axis=1)
    units = vectors[length > 1e-12] / length[length > 1e-12, None]
    first = np.argmax(np.abs(units) > 1e-9, axis=1)
    units = units * np.sign(units[np.arange(len(units)), first])[:, None]
    return np.unique(np.round(units, 9), axis=0)


def polytope_plane(
    vertices: np.ndarray, other: np.ndarray, other_axes: tuple[np.ndarray, np.ndarray]
) -> tuple[np.ndarray, float]:
    """Plane ``normal . x = offset`` between two convex polytopes, ``other`` on its
    negative side, ``vertices``' hull on its positive side: the separating axis of
    largest gap among both face normals and the edge cross products (for touching or
    overlapping polytopes the axis of least overlap: for a box resting on a table,
    the table top).

    Parameters
    ----------
    vertices : (n, 3) points whose convex hull is one polytope (m).
    other : (V, 3) the other polytope's vertices; other_axes : its
        :func:`polytope_axes`.

    Returns
    -------
    normal : (3,) unit vector toward ``vertices``' hull. offset : float (m).
    """
    normals, edges = polytope_axes(vertices)
    other_normals, other_edges = other_axes
    crossed = np.cross(edges[:, None, :], other_edges[None, :, :]).reshape(-1, 3)
    axes = np.concatenate([normals, other_normals, crossed])
    length = np.linalg.norm(axes, axis=1)
    axes = axes[length**2 > PARALLEL] / length[length**2 > PARALLEL, None]
    mine, theirs = axes @ vertices.T, axes @ other.T
    ahead = mine.min(axis=1) - theirs.max(axis=1)
    behind = theirs.min(axis=1) - mine.max(axis=1)
    best = int(np.argmax(np.maximum(ahead, behind)))
    if ahead[best] >= behind[best]:
        return axes[best], float(0.5 * (mine[best].min() + theirs[best].max()))
    return -axes[best], float(-0.5 * (theirs[best].min() + mine[best].max()))
