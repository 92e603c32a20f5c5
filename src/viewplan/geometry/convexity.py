"""Whether a mesh may be imaged by its convex hull (decided once per mesh, at load).

A closed mesh M whose hull H has every boundary point within ``d`` of M's surface
images like its hull up to ``d``: every line of sight that meets H meets M dilated by
``d``, so M's silhouette lies inside H's and H's inside that of M grown by ``d`` (metres,
at the object's depth), and H's depth is M's to within ``d``. Such a mesh needs no
triangles in the occlusion and clutter tests.

The published Franka Panda collision meshes are of this kind: every vertex is a hull
vertex and they differ from their hulls only where a near-coplanar quad is split along
its other diagonal (a fold of at most 0.41 mm, tests/data/robots/panda_description), so
trimesh calls them non-convex. The UR5's meshes (deviations 6-39 mm) keep their
triangles.
"""

from __future__ import annotations

import numpy as np
import trimesh

HULL_TOLERANCE = 1.0e-3
"""Largest hull-to-mesh distance (m) at which a closed mesh images as its hull."""


def images_as_hull(mesh: trimesh.Trimesh, tolerance: float = HULL_TOLERANCE) -> bool:
    """Whether closed ``mesh`` may be imaged by its convex hull: convex, or its hull's
    surface within ``tolerance`` (m) of the mesh's. Remembered per mesh content (each
    evaluator of a scene asks again for the same link meshes).

    The distance is sampled at the hull's face centres and edge midpoints (its vertices
    are mesh vertices): exact for a hull whose faces re-triangulate the mesh's, an
    estimate otherwise. A hull whose volume exceeds the mesh's by more than its area
    times ``tolerance`` is refused without sampling.
    """
    key = (hash(mesh), tolerance)  # trimesh hashes the vertex and face arrays
    if key not in _VERDICTS:
        _VERDICTS[key] = _hull_is_close(mesh, tolerance)
    return _VERDICTS[key]


_VERDICTS: dict[tuple[int, float], bool] = {}


def _hull_is_close(mesh: trimesh.Trimesh, tolerance: float) -> bool:
    """:func:`images_as_hull`, computed."""
    if not mesh.is_watertight:
        return False
    if mesh.is_convex:
        return True
    hull = mesh.convex_hull
    if hull.volume - mesh.volume > hull.area * tolerance:
        return False
    corners = np.asarray(hull.vertices, dtype=float)
    midpoints = corners[hull.edges_unique].mean(axis=1)
    samples = np.concatenate([np.asarray(hull.triangles_center, dtype=float), midpoints])
    _, distance, _ = trimesh.proximity.closest_point(mesh, samples)  # type: ignore[no-untyped-call]
    return bool(np.max(distance) <= tolerance)
