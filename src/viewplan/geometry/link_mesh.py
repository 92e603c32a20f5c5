"""Triangle meshes of robot link shapes and primitives, one tessellation for every user.

The evaluator projects the convex hulls of these meshes (occlusion, clutter) and the
pictures draw the meshes themselves, so a predicted image shows the robot links
exactly as the image tests saw them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING, cast

import numpy as np
import trimesh

if TYPE_CHECKING:
    from viewplan.robots.base import LinkShape

ROUND_SECTIONS = 12
"""Facets around cylinders and capsules (an inscribed 12-gon: silhouettes at most
1 - cos(pi / 12) = 3.4 % narrow)."""

SPHERE_SUBDIVISIONS = 2
"""Icosphere subdivisions of sphere shapes (162 vertices, all on the true sphere)."""

CAP_RINGS = 4
"""Latitude rings per capsule cap."""


def link_shape_mesh(shape: LinkShape) -> trimesh.Trimesh:
    """Mesh of a robot ``LinkShape`` in its link frame (m).

    Parameters
    ----------
    shape : :class:`viewplan.robots.base.LinkShape` of kind box, sphere, capsule,
        cylinder or mesh.

    Returns
    -------
    trimesh.Trimesh, a new mesh (the caller may transform it in place).
    """
    mesh = (
        cast(trimesh.Trimesh, shape.mesh).copy()
        if shape.kind == "mesh"
        else primitive_mesh(shape.kind, shape.size)
    )
    mesh.apply_transform(np.asarray(shape.shape2link, dtype=float))
    return mesh


def primitive_mesh(
    kind: str,
    size: Sequence[float],
    *,
    sections: int = ROUND_SECTIONS,
    sphere_subdivisions: int = SPHERE_SUBDIVISIONS,
) -> trimesh.Trimesh:
    """Mesh of a primitive centred on its frame (m), sizes as
    :func:`viewplan.geometry.collision.shape_geometry` takes them.

    Parameters
    ----------
    kind : ``"box"``, ``"sphere"``, ``"capsule"`` or ``"cylinder"`` (axis z).
    size : box edges (3,); sphere (radius,); capsule, cylinder (radius, length).
    sections : facets around round shapes. sphere_subdivisions : icosphere level.
    """
    if kind == "box":
        return cast(trimesh.Trimesh, trimesh.creation.box(extents=size))
    if kind == "sphere":
        return cast(
            trimesh.Trimesh,
            trimesh.creation.icosphere(subdivisions=sphere_subdivisions, radius=size[0]),
        )
    if kind == "capsule":
        radius, length = size
        return trimesh.creation.capsule(height=length, radius=radius, count=[sections, CAP_RINGS])
    if kind == "cylinder":
        radius, length = size
        return cast(
            trimesh.Trimesh,
            trimesh.creation.cylinder(radius=radius, height=length, sections=sections),
        )
    raise ValueError(f"unknown shape kind {kind!r}")
