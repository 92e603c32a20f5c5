"""Triangle meshes of robot link shapes, one tessellation for every user.

The evaluator projects the convex hulls of these meshes (occlusion, clutter) and the
pictures draw the meshes themselves, so a predicted image shows the robot links
exactly as the image tests saw them.
"""

from __future__ import annotations

import numpy as np
import trimesh

ROUND_SECTIONS = 12
"""Facets around cylinders and capsules (an inscribed 12-gon: silhouettes at most
1 - cos(pi / 12) = 3.4 % narrow)."""

SPHERE_SUBDIVISIONS = 2
"""Icosphere subdivisions of sphere shapes (162 vertices, all on the true sphere)."""

CAP_RINGS = 4
"""Latitude rings per capsule cap."""


def link_shape_mesh(shape) -> trimesh.Trimesh:
    """Mesh of a robot ``LinkShape`` in its link frame (m).

    Parameters
    ----------
    shape : :class:`viewplan.robots.base.LinkShape` of kind box, sphere, capsule,
        cylinder or mesh.

    Returns
    -------
    trimesh.Trimesh, a new mesh (the caller may transform it in place).
    """
    if shape.kind == "mesh":
        mesh = shape.mesh.copy()
    elif shape.kind == "box":
        mesh = trimesh.creation.box(extents=shape.size)
    elif shape.kind == "sphere":
        mesh = trimesh.creation.icosphere(subdivisions=SPHERE_SUBDIVISIONS, radius=shape.size[0])
    elif shape.kind == "capsule":
        radius, length = shape.size
        mesh = trimesh.creation.capsule(
            height=length, radius=radius, count=[ROUND_SECTIONS, CAP_RINGS]
        )
    elif shape.kind == "cylinder":
        radius, length = shape.size
        mesh = trimesh.creation.cylinder(radius=radius, height=length, sections=ROUND_SECTIONS)
    else:
        raise ValueError(f"unknown link shape kind {shape.kind!r}")
    mesh.apply_transform(np.asarray(shape.shape2link, dtype=float))
    return mesh
