"""Triangle meshes of obstacles: one mechanism for vertices and faces of every obstacle
kind (box, cylinder, sphere, mesh file), for projection, rendering and collision.

Meshes come back in the obstacle frame (the frame ``Obstacle.pose`` places, so
``obstacle2world = obstacle.pose.matrix()``) or, from :func:`obstacle_world_mesh`,
in the world frame. Each call returns a fresh mesh the caller may modify.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import trimesh

from viewplan.errors import SceneError
from viewplan.geometry.link_mesh import primitive_mesh

if TYPE_CHECKING:
    from viewplan.scene.model import Obstacle, Scene, Task

#: Facets around a cylinder's axis.
CYLINDER_SECTIONS = 32
#: Icosphere subdivisions for spheres (2 gives 162 vertices, radius error < 1.3 %).
SPHERE_SUBDIVISIONS = 2


def read_mesh_file(path: str | Path) -> trimesh.Trimesh:
    """Load a mesh file as one triangle mesh (multi-part files are concatenated).

    Raises
    ------
    SceneError
        (``file`` = the mesh file) when it cannot be read, is empty or has non-finite
        vertices.
    """
    path = Path(path)
    stat = path.stat() if path.is_file() else None
    if stat is None:
        raise SceneError("not found", file=str(path))
    return _read_mesh_cached(str(path.resolve()), stat.st_mtime_ns, stat.st_size).copy()


@functools.lru_cache(maxsize=64)
def _read_mesh_cached(path: str, mtime_ns: int, size: int) -> trimesh.Trimesh:
    """Cached by path and modification stamp: a scene load checks each mesh once and
    later calls reuse it."""
    try:
        mesh = trimesh.load(path, force="mesh")
    except Exception as exc:  # trimesh raises many types for unreadable files
        raise SceneError(f"cannot be read: {exc}", file=path) from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise SceneError("has no triangles (empty or not a mesh)", file=path)
    if not np.all(np.isfinite(mesh.vertices)):
        raise SceneError("has non-finite vertex coordinates", file=path)
    return mesh


def load_obstacle_mesh(scene: Scene, obstacle: Obstacle) -> trimesh.Trimesh:
    """The mesh file of a ``mesh`` obstacle, scaled, in the obstacle frame (metres)."""
    if obstacle.mesh is None:
        raise ValueError(f"obstacle {obstacle.name!r} is not a mesh obstacle")
    mesh = read_mesh_file(scene.resolve_path(obstacle.mesh.file))
    mesh.apply_scale(obstacle.mesh.scale)
    return mesh


def task_mesh(task: Task, scene: Scene) -> trimesh.Trimesh:
    """The surface mesh of a ``mesh`` task, scaled, in the task frame (metres)."""
    if task.mesh is None:
        raise ValueError("the task has no mesh")
    mesh = read_mesh_file(scene.resolve_path(task.mesh.file))
    mesh.apply_scale(task.mesh.scale)
    return mesh


def obstacle_mesh(obstacle: Obstacle, scene: Scene) -> trimesh.Trimesh:
    """Triangle mesh of any obstacle kind in the obstacle frame (metres).

    Box, cylinder (axis z) and sphere are centred on the frame; cylinders use
    :data:`CYLINDER_SECTIONS` facets, spheres an icosphere of
    :data:`SPHERE_SUBDIVISIONS` subdivisions (vertices on the true sphere).
    """
    kind, size = obstacle.shape.primitive()
    if kind == "mesh":
        return load_obstacle_mesh(scene, obstacle)
    return primitive_mesh(
        kind, size, sections=CYLINDER_SECTIONS, sphere_subdivisions=SPHERE_SUBDIVISIONS
    )


def obstacle_world_mesh(obstacle: Obstacle, scene: Scene) -> trimesh.Trimesh:
    """Triangle mesh of ``obstacle`` in the world frame (metres)."""
    mesh = obstacle_mesh(obstacle, scene)
    mesh.apply_transform(obstacle.pose.matrix())
    return mesh
