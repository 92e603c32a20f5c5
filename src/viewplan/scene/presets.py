"""Task viewing presets and task-region geometry.

Each task type has a preset :class:`ViewPreference` (in the task frame) encoding its
intrinsic viewing angle and distance requirements, irrespective of camera and
environment (paper, section 4); a task's ``view`` overrides individual fields. The
reasoning behind the numbers is in docs/scene-format.md, "Task presets".
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from scipy.spatial import ConvexHull

from viewplan.geometry.transforms import transform_points
from viewplan.scene.model import Task, TaskType, ViewPreference

_TILT_45 = math.sqrt(0.5)

#: Preset viewing preference per task type (direction in the task frame, cone in rad,
#: distance in m, fill as a fraction of the image area).
PRESETS: dict[TaskType, ViewPreference] = {
    "inspection": ViewPreference(
        direction=(0.0, 0.0, 1.0),
        cone=math.radians(30),
        distance=(0.3, 0.8),
        fill=(0.2, 0.6),
        alignment=1.0,
    ),
    "location": ViewPreference(
        direction=(0.0, 0.0, 1.0),
        cone=math.radians(50),
        distance=(0.5, 1.5),
        fill=(0.05, 0.4),
        alignment=0.5,
    ),
    "servoing": ViewPreference(
        direction=(_TILT_45, 0.0, _TILT_45),
        cone=math.radians(30),
        distance=(0.4, 1.0),
        fill=(0.1, 0.5),
        alignment=0.5,
    ),
    "monitoring": ViewPreference(
        direction=(0.0, 0.0, 1.0),
        cone=math.radians(70),
        distance=(1.0, 3.0),
        fill=(0.02, 0.3),
        alignment=0.0,
    ),
}

#: The 8 corners of the unit cube [-1, 1]^3, (8, 3).
_BOX_CORNER_SIGNS = np.array(list(itertools.product((-1.0, 1.0), repeat=3)))


def view_preference(task: Task) -> ViewPreference:
    """The task type's preset merged with ``task.view`` overrides; ``direction`` is
    returned as a unit vector in the task frame."""
    fields = PRESETS[task.type].model_dump()
    fields.update(task.view.model_dump(exclude_none=True))
    direction = np.asarray(fields["direction"], dtype=float)
    fields["direction"] = tuple((direction / np.linalg.norm(direction)).tolist())
    return ViewPreference(**fields)


def task_local_vertices(task: Task, scene=None) -> np.ndarray:
    """(n, 3) vertices of the task region in the task frame (m): the 8 box corners
    (ordered as ``itertools.product((-1, 1), repeat=3)`` signs), the given vertices, or
    a ``mesh`` task's mesh vertices (its file resolved against ``scene``)."""
    if task.box is not None:
        return 0.5 * np.asarray(task.box, dtype=float) * _BOX_CORNER_SIGNS
    if task.mesh is not None:
        from viewplan.scene.shapes import task_mesh

        return np.asarray(task_mesh(task, scene).vertices, dtype=float)
    return np.asarray(task.vertices, dtype=float)


def task_vertices(task: Task, scene=None) -> np.ndarray:
    """(n, 3) vertices of the task region in the world frame (m); ``scene`` resolves a
    ``mesh`` task's file."""
    return transform_points(task.frame.matrix(), task_local_vertices(task, scene))


def task_hull_vertices(task: Task, scene=None) -> np.ndarray:
    """(m, 3) world-frame vertices of the task region's convex hull (interior and
    in-face points dropped, original order kept); ``scene`` resolves a mesh file."""
    local = task_local_vertices(task, scene)
    if task.box is None:
        local = local[np.sort(ConvexHull(local).vertices)]
    return transform_points(task.frame.matrix(), local)


def task_aim_point(task: Task, scene=None) -> np.ndarray:
    """(3,) world point cameras aim at (m): ``task.aim`` (task frame) when given, else
    the centroid of the task region's convex hull (the box centre for a box);
    ``scene`` resolves a mesh file."""
    if task.aim is not None:
        return transform_points(task.frame.matrix(), np.asarray([task.aim], dtype=float))[0]
    if task.box is not None:
        return task.frame.matrix()[:3, 3].copy()
    local = task_local_vertices(task, scene)
    hull = ConvexHull(local)
    apex = local.mean(axis=0)
    corners = local[hull.simplices]  # (F, 3, 3)
    volumes = np.abs(
        np.einsum(
            "fi,fi->f", corners[:, 0] - apex, np.cross(corners[:, 1] - apex, corners[:, 2] - apex)
        )
    )
    centroids = (corners.sum(axis=1) + apex) / 4.0
    centre = volumes @ centroids / volumes.sum()
    return transform_points(task.frame.matrix(), centre[None])[0]


def task_long_axis(task: Task, scene=None) -> tuple[np.ndarray, float]:
    """The task frame's x or y axis, whichever the region is longer along (x on a tie),
    as a (3,) world unit vector, and its elongation 1 - short / long in [0, 1);
    ``scene`` resolves a mesh file."""
    extent = np.ptp(task_local_vertices(task, scene)[:, :2], axis=0)
    axis = 0 if extent[0] >= extent[1] else 1
    rotation = task.frame.matrix()[:3, :3]
    long_side, short_side = extent[axis], extent[1 - axis]
    elongation = 1.0 - short_side / long_side if long_side > 0 else 0.0
    return rotation[:, axis].copy(), float(elongation)
