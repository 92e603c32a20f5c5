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
        direction=(0.0, 0.0, 1.0), cone=math.radians(30), distance=(0.3, 0.8), fill=(0.2, 0.6)
    ),
    "location": ViewPreference(
        direction=(0.0, 0.0, 1.0), cone=math.radians(50), distance=(0.5, 1.5), fill=(0.05, 0.4)
    ),
    "servoing": ViewPreference(
        direction=(_TILT_45, 0.0, _TILT_45),
        cone=math.radians(30),
        distance=(0.4, 1.0),
        fill=(0.1, 0.5),
    ),
    "monitoring": ViewPreference(
        direction=(0.0, 0.0, 1.0), cone=math.radians(70), distance=(1.0, 3.0), fill=(0.02, 0.3)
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


def task_local_vertices(task: Task) -> np.ndarray:
    """(n, 3) vertices of the task region in the task frame (m): the 8 box corners
    (ordered as ``itertools.product((-1, 1), repeat=3)`` signs) or the given vertices."""
    if task.box is not None:
        return 0.5 * np.asarray(task.box, dtype=float) * _BOX_CORNER_SIGNS
    return np.asarray(task.vertices, dtype=float)


def task_vertices(task: Task) -> np.ndarray:
    """(n, 3) vertices of the task region in the world frame (m)."""
    return transform_points(task.frame.matrix(), task_local_vertices(task))


def task_hull_vertices(task: Task) -> np.ndarray:
    """(m, 3) world-frame vertices of the task region's convex hull (interior and
    in-face points dropped, original order kept)."""
    local = task_local_vertices(task)
    if task.box is None:
        local = local[np.sort(ConvexHull(local).vertices)]
    return transform_points(task.frame.matrix(), local)
