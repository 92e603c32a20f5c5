"""Coverage: how much of a part's surface (a ``mesh`` task) does the view see well?

A face counts as *seen well* from a camera when its centre c (world) passes every check:

- facing: the angle between the face's outward normal and c -> camera is within the
  task type's cone (:func:`viewplan.scene.presets.view_preference`, e.g. 30 degrees
  for inspection: each face is judged as the whole task is by ``task_view``);
- in the image: c lies in front of the near plane and projects inside the image;
- resolution: min(fx, fy) / (1000 z) >= ``camera.min_resolution`` px/mm at c's depth z;
- focus: z lies inside the lens's depth of field
  (:func:`~viewplan.evaluation.focus.depth_of_field`);
- unhidden: the segment from the camera centre to c (lifted off the face by
  :data:`LIFT` times the part size) crosses no triangle of the part itself
  (self-occlusion) nor of an obstacle with ``occludes`` (the robots' links are not
  counted here: the ``occlusion`` test judges them on the part's hull). Only the
  triangles facing the camera are tried: a segment from outside a closed surface
  enters it through one (a part open only on the side it rests on is as good).

covered_fraction = area of the faces seen well / total area (area-weighted).
badness = ((1 - covered_fraction) / 0.5)^2. 0: every face seen well. 1: half the
surface. 4: none of it. For a box or vertices task the test is skipped (badness 0).

Hidden-ness is ray casting with one shared origin (the camera): for every triangle the
Moller-Trumbore quantities that depend only on the origin are computed once, and each
face centre's ray then costs three dot products per triangle, done as matrix products.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import cast

import numpy as np

from viewplan.evaluation.base import Context, TestResult, ViewTest
from viewplan.evaluation.focus import depth_of_field
from viewplan.evaluation.registry import register

MARGINAL_UNCOVERED_FRACTION = 0.5
#: Face centres are lifted off their face by this fraction of the part's bounding-box
#: diagonal before casting, so a ray does not hit the face it ends on.
LIFT = 1e-6
#: Rays cast per block (bounds the (rays, triangles) temporaries).
RAY_BLOCK = 512


@dataclass(frozen=True)
class Surface:
    """A part's faces in the world (m).

    centres, normals : (F, 3) face centroids and unit outward normals.
    areas : (F,) face areas (m^2).
    """

    centres: np.ndarray
    normals: np.ndarray
    areas: np.ndarray

    @classmethod
    def of_mesh(cls, mesh) -> Surface:
        """From a trimesh (world frame); zero-area faces keep area 0 and a +z normal."""
        triangles = np.asarray(mesh.triangles, dtype=float)
        cross = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
        length = np.linalg.norm(cross, axis=1)
        normals = np.where(length[:, None] > 0, cross / np.maximum(length, 1e-300)[:, None], 0.0)
        normals[length == 0] = (0.0, 0.0, 1.0)
        return cls(triangles.mean(axis=1), normals, 0.5 * length)


class Occluders:
    """Triangles that can hide a face, ready for ray casting from one origin.

    Parameters
    ----------
    triangles : (T, 3, 3) world vertices (m).
    """

    def __init__(self, triangles: np.ndarray):
        self.triangles = np.asarray(triangles, dtype=float).reshape(-1, 3, 3)
        self.v0 = self.triangles[:, 0]
        self.e1 = self.triangles[:, 1] - self.v0
        self.e2 = self.triangles[:, 2] - self.v0
        self.normal = np.cross(self.e1, self.e2)

    def blocked(self, origin, targets, *, tolerance: float = 1e-9, front_only: bool = False):
        """(R,) bool, True where the open segment origin -> target crosses a triangle.

        origin : (3,) ray origin (m). targets : (R, 3) segment ends (m).
        A hit counts when its ray parameter lies in (tolerance, 1 - tolerance).
        front_only : test only the triangles facing the origin (exact for closed
        surfaces, which a segment from outside must enter through a front face).
        """
        targets = np.asarray(targets, dtype=float).reshape(-1, 3)
        blocked = np.zeros(len(targets), dtype=bool)
        origin = np.asarray(origin, dtype=float)
        s = origin - self.v0  # (T, 3)
        keep = np.flatnonzero(self._may_block(s, origin, targets, front_only))
        if len(keep) == 0 or len(targets) == 0:
            return blocked
        s, e1, e2, normal = s[keep], self.e1[keep], self.e2[keep], self.normal[keep]
        a = np.cross(e2, s)  # u numerator: d . (e2 x s)
        q = np.cross(s, e1)  # v numerator: d . q
        t_numerator = np.einsum("tj,tj->t", e2, q)
        for start in range(0, len(targets), RAY_BLOCK):
            direction = targets[start : start + RAY_BLOCK] - origin  # (r, 3)
            det = -(direction @ normal.T)  # (r, T): e1 . (d x e2)
            with np.errstate(divide="ignore", invalid="ignore"):
                inverse = np.where(np.abs(det) > 1e-18, 1.0 / det, np.nan)
                u = (direction @ a.T) * inverse
                v = (direction @ q.T) * inverse
                t = t_numerator[None] * inverse
                hit = (u >= 0) & (v >= 0) & (u + v <= 1) & (t > tolerance) & (t < 1 - tolerance)
            blocked[start : start + RAY_BLOCK] = hit.any(axis=1)
        return blocked

    def _may_block(self, s, origin, targets, front_only: bool) -> np.ndarray:
        """(T,) bool: triangles that can cross some segment origin -> target: facing
        the origin if ``front_only``, and not wholly outside the targets' bounding box
        grown to include the origin (a segment lies inside that box)."""
        low = np.minimum(targets.min(axis=0), origin) if len(targets) else origin
        high = np.maximum(targets.max(axis=0), origin) if len(targets) else origin
        outside = (self.triangles.max(axis=1) < low) | (self.triangles.min(axis=1) > high)
        keep = ~outside.any(axis=1)
        if front_only:
            keep &= np.einsum("tj,tj->t", self.normal, s) > 0
        return keep


def seen_faces(
    surface: Surface,
    occluders: Occluders,
    cam2world: np.ndarray,
    *,
    camera_matrix: np.ndarray,
    image_size,
    cone: float,
    min_resolution: float,
    depth_range: tuple[float, float],
    z_near: float,
    lift: float,
) -> np.ndarray:
    """(F,) bool: the faces of ``surface`` seen well from ``cam2world`` (4, 4); see the
    module docstring for the checks. ``cone`` (rad), ``min_resolution`` (px/mm),
    ``depth_range`` (near, far) of acceptable focus (m), ``z_near`` (m), ``lift`` (m)."""
    camera = cam2world[:3, 3]
    to_camera = camera - surface.centres
    distance = np.linalg.norm(to_camera, axis=1)
    facing = np.einsum("fj,fj->f", surface.normals, to_camera) >= np.cos(cone) * distance
    local = (surface.centres - camera) @ cam2world[:3, :3]
    depth = local[:, 2]
    ahead = depth > z_near
    safe = np.where(ahead, depth, 1.0)
    u = camera_matrix[0, 0] * local[:, 0] / safe + camera_matrix[0, 2]
    v = camera_matrix[1, 1] * local[:, 1] / safe + camera_matrix[1, 2]
    width, height = image_size
    in_image = ahead & (u >= 0) & (u <= width) & (v >= 0) & (v <= height)
    focal = min(camera_matrix[0, 0], camera_matrix[1, 1])
    sharp = (depth >= depth_range[0]) & (depth <= depth_range[1])
    resolved = focal >= 1000.0 * min_resolution * safe
    candidate = np.flatnonzero(facing & in_image & sharp & resolved & (surface.areas > 0))
    seen = np.zeros(len(surface.areas), dtype=bool)
    targets = surface.centres[candidate] + lift * surface.normals[candidate]
    seen[candidate] = ~occluders.blocked(camera, targets, front_only=True)
    return seen


def covered_fraction(surface: Surface, seen: np.ndarray) -> float:
    """Area-weighted fraction (0..1) of ``surface`` whose faces are ``seen`` (F,) bool."""
    total = surface.areas.sum()
    return float(surface.areas[seen].sum() / total) if total > 0 else 0.0


def coverage_badness(fraction: float) -> float:
    """((1 - fraction) / 0.5)^2: 0 all covered, 1 half, 4 none."""
    return ((1.0 - fraction) / MARGINAL_UNCOVERED_FRACTION) ** 2


def part_surface(scene) -> tuple[Surface, Occluders, float] | None:
    """The ``mesh`` task's surface, the occluders (the part and every obstacle with
    ``occludes``, world frame) and the ray lift (m); ``None`` for other tasks."""
    from viewplan.scene.shapes import obstacle_world_mesh, task_mesh

    task = scene.task
    if task is None or task.mesh is None:
        return None
    mesh = task_mesh(task, scene)
    mesh.apply_transform(task.frame.matrix())
    triangles = [np.asarray(mesh.triangles, dtype=float)]
    for obstacle in scene.obstacles:
        if obstacle.occludes:
            triangles.append(np.asarray(obstacle_world_mesh(obstacle, scene).triangles, float))
    diagonal = float(np.linalg.norm(np.ptp(mesh.vertices, axis=0)))
    return Surface.of_mesh(mesh), Occluders(np.concatenate(triangles)), LIFT * diagonal


@register("coverage")
class Coverage(ViewTest):
    """0: every face of the part seen well. 1: half its area. 4: none. 0 if no mesh task."""

    def __init__(self, workcell):
        super().__init__(workcell)
        from viewplan.scene.presets import view_preference

        self.part = part_surface(workcell.scene)
        if self.part is not None:
            self.cone = view_preference(workcell.scene.task).cone
            self.depth_range = depth_of_field(workcell.lens)

    def seen(self, cam2world: np.ndarray) -> np.ndarray:
        """(F,) bool faces seen well from ``cam2world`` (4, 4)."""
        surface, occluders, lift = self.part
        workcell = self.workcell
        return seen_faces(
            surface,
            occluders,
            np.asarray(cam2world, dtype=float),
            camera_matrix=workcell.camera_matrix,
            image_size=workcell.image_size,
            cone=self.cone,
            min_resolution=workcell.min_resolution,
            depth_range=self.depth_range,
            z_near=workcell.z_near,
            lift=lift,
        )

    def __call__(self, context: Context) -> TestResult:
        if self.part is None:
            return TestResult(0.0, {"skipped": "the task is not a mesh"})
        seen = self.seen(cast(np.ndarray, context.cam2world))
        fraction = covered_fraction(self.part[0], seen)
        return TestResult(coverage_badness(fraction), {"covered_fraction": fraction, "seen": seen})
