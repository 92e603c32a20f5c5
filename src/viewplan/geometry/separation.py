"""Separating planes between triangles and one convex polytope, by the separating axis
theorem, many triangles at once.

A triangle and a convex polytope are disjoint exactly when one of these axes separates
their projections: the triangle's normal, the polytope's face normals, and the cross
products of a triangle edge with a polytope edge. The axis of largest gap gives the
plane; for touching or overlapping pairs it is the axis of least overlap (for a
triangle lying on a polytope face, that face's plane).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull

PARALLEL = 1e-12
"""Squared length below which an edge cross product counts as zero (parallel edges)."""


def polytope_axes(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unique unit face normals (F, 3) and edge directions (E, 3) of the convex hull
    of ``vertices`` (n, 3), up to sign."""
    hull = ConvexHull(vertices)
    normals = _unique_directions(hull.equations[:, :3])
    simplices = hull.simplices
    edges = np.concatenate([simplices[:, [0, 1]], simplices[:, [1, 2]], simplices[:, [2, 0]]])
    directions = vertices[edges[:, 1]] - vertices[edges[:, 0]]
    # Triangulated faces add diagonals inside a face; they lie in the face plane and
    # only add axes, never remove a separating one.
    return normals, _unique_directions(directions)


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
    triangles = np.asarray(triangles, dtype=float).reshape(-1, 3, 3)
    count = len(triangles)
    if count == 0:
        return np.empty((0, 3)), np.empty(0)
    sides = triangles[:, [1, 2, 0]] - triangles  # (T, 3, 3)
    face = np.cross(sides[:, 0], sides[:, 1])[:, None]  # (T, 1, 3)
    crossed = np.cross(sides[:, :, None, :], edges[None, None]).reshape(count, -1, 3)
    axes = np.concatenate([face, np.broadcast_to(normals, (count, *normals.shape)), crossed], 1)
    length2 = np.einsum("tai,tai->ta", axes, axes)
    usable = length2 > PARALLEL
    axes = axes / np.sqrt(np.where(usable, length2, 1.0))[..., None]
    on_triangle = np.einsum("tai,tki->tak", axes, triangles)
    on_polytope = axes @ vertices.T  # (T, A, V)
    ahead = on_triangle.min(axis=2) - on_polytope.max(axis=2)  # triangle on the + side
    behind = on_polytope.min(axis=2) - on_triangle.max(axis=2)  # triangle on the - side
    gap = np.where(usable, np.maximum(ahead, behind), -np.inf)
    best = gap.argmax(axis=1)
    rows = np.arange(count)
    axis = axes[rows, best]
    flip = behind[rows, best] > ahead[rows, best]
    low_triangle = on_triangle.min(axis=2)[rows, best]
    high_triangle = on_triangle.max(axis=2)[rows, best]
    low_polytope = on_polytope.min(axis=2)[rows, best]
    high_polytope = on_polytope.max(axis=2)[rows, best]
    offset = np.where(
        flip, -0.5 * (low_polytope + high_triangle), 0.5 * (low_triangle + high_polytope)
    )
    normal = np.where(flip[:, None], -axis, axis)
    return normal, offset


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
