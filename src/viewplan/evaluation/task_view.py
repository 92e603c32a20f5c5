"""The task's own viewing preference (:class:`~viewplan.scene.model.ViewPreference`):
viewing direction, distance and image fill, irrespective of the environment.

badness = angle term + distance term + fill term, each weighted 1:

- angle: (a / cone)^2, a the angle between the preferred direction (task frame, toward
  the camera) and the task-origin-to-camera direction; 1 at the cone's edge. 0 for a
  ``mesh`` task: its faces each face their own way, and ``coverage`` judges each.
- distance: (e / (far - near))^2, e (m) how far the camera-origin distance lies outside
  (near, far); 1 at one range width outside.
- fill: the task silhouette area (exact for its convex hull, unclipped) over the image
  area; below ``low``: ((low - fill) / low)^2, above ``high``:
  ((fill - high) / (1 - high))^2, so 1 for an invisible-small or image-filling task.
  A task reaching behind the near plane counts as filling the image.
- alignment: w e (s / h)^2, at most w e: the task's long side (task x or y, whichever
  is longer; half-length h seen face-on at the aim point's depth, in normalised image
  units) projects to an image segment whose component across the image's long axis
  is s; e = 1 - short / long side is the task's elongation (0 for a square), w the
  task type's ``alignment`` weight. 0 when the long side lies along the image's long
  axis (or points at the camera); w e when across it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, cast

import numpy as np

from viewplan.evaluation.base import CandidateBatch, ViewTest
from viewplan.evaluation.registry import register

if TYPE_CHECKING:
    from viewplan.scene.model import Task


def silhouette_areas(task_cam: np.ndarray, triangles: np.ndarray, camera_matrix) -> np.ndarray:
    """Image area (pixels^2) of the convex hull of each of n vertex sets (n, v, 3) in
    front of the camera, from its closed triangulation ``triangles`` (F, 3): half the sum
    of the absolute projected triangle areas (front and back faces each cover it once)."""
    homogeneous = task_cam @ np.asarray(camera_matrix).T
    pixels = homogeneous[..., :2] / homogeneous[..., 2:3]
    a, b, c = (pixels[:, triangles[:, k]] for k in range(3))
    cross = (b[..., 0] - a[..., 0]) * (c[..., 1] - a[..., 1]) - (b[..., 1] - a[..., 1]) * (
        c[..., 0] - a[..., 0]
    )
    return 0.25 * np.abs(cross).sum(axis=1)


@register("task_view")
class TaskView(ViewTest):
    """0: preferred direction, distance, fill and alignment. 1: marginal on one of them."""

    vectorised = True

    def measure(self, batch: CandidateBatch) -> dict[str, np.ndarray]:
        workcell, view = self.workcell, self.workcell.view
        from_task = -batch.to_task_origin
        distance = np.linalg.norm(from_task, axis=1)
        cosine = from_task @ workcell.view_direction / np.maximum(distance, 1e-12)
        angle = np.arccos(np.clip(cosine, -1.0, 1.0))
        near, far = view.distance
        outside = np.maximum(near - distance, 0.0) + np.maximum(distance - far, 0.0)
        fill = self._fill(batch)
        low, high = view.fill
        below = np.maximum(low - fill, 0.0) / low if low > 0 else np.zeros_like(fill)
        above = np.maximum(fill - high, 0.0) / (1.0 - high) if high < 1 else np.zeros_like(fill)
        surface = cast("Task", workcell.scene.task).mesh is not None
        terms = {
            "angle_term": np.zeros_like(angle) if surface else (angle / view.cone) ** 2,
            "distance_term": (outside / (far - near)) ** 2,
            "fill_term": below**2 + above**2,
            "alignment_term": self._alignment(batch),
        }
        badness = sum(terms.values())
        return {"badness": badness, **terms, "angle": angle, "distance": distance, "fill": fill}

    def _alignment(self, batch: CandidateBatch) -> np.ndarray:
        """(n,) the alignment term (module docstring)."""
        workcell = self.workcell
        scale = workcell.view.alignment * workcell.elongation
        if scale == 0:
            return np.zeros(len(batch))
        rotation = batch.cam2world[:, :3, :3]
        centre = np.einsum("ni,nij->nj", batch.to_aim_point, rotation)
        end = centre + workcell.long_half @ rotation
        seen = (centre[:, 2] > workcell.z_near) & (end[:, 2] > workcell.z_near)
        depth_centre = np.where(seen, centre[:, 2], 1.0)
        depth_end = np.where(seen, end[:, 2], 1.0)
        width, height = workcell.image_size
        across = 1 if width >= height else 0  # the image's short axis: v, or u if portrait
        segment = end[:, across] / depth_end - centre[:, across] / depth_centre
        face_on = np.linalg.norm(workcell.long_half) / depth_centre
        return np.where(seen, scale * np.minimum((segment / face_on) ** 2, 1.0), 0.0)

    def _fill(self, batch: CandidateBatch) -> np.ndarray:
        """(n,) fraction of the image area the task silhouette covers, at most 1."""
        workcell = self.workcell
        task_cam = batch.task_cam
        behind = task_cam[..., 2].min(axis=1) < workcell.z_near
        safe = np.where(behind[:, None, None], np.array([0.0, 0.0, 1.0]), task_cam)
        area = silhouette_areas(safe, workcell.task_triangles, workcell.camera_matrix)
        width, height = workcell.image_size
        return np.where(behind, 1.0, np.minimum(area / (width * height), 1.0))
