"""A fixed camera's mount as a robot model, so the one evaluator serves it unchanged.

A camera with ``camera.mount`` (no robot) sits anywhere in a mounting region: a box, wall
or ceiling rectangles, or a list of brackets. :class:`FixedMount` presents that region
through the :class:`~viewplan.robots.base.RobotModel` interface: its six "joints" are
the camera pose itself (position x, y, z in metres and a rotation vector rx, ry, rz in
radians, world frame), its only link beyond the base is the camera, and "inverse
kinematics" is exact: a pose is reachable when its position lies in the region (within
:data:`ON_REGION`). So the kinematics test becomes the mount-region test, collision
checks the camera body against the cell, and nothing else changes. A fixed camera has
no joints to report: results give ``joints: null`` for it.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from viewplan.robots.base import RobotModel, as_batch

#: Distance (m) off the mounting region still counted as on it (round-off).
ON_REGION = 1e-6
MOUNT_NAME = "mount"


class MountRegion:
    """The set of camera positions a mount allows, with distances to it.

    Parameters
    ----------
    mount : the scene's :class:`viewplan.scene.model.Mount`.
    """

    def __init__(self, mount):
        self.mount = mount
        if mount.box is not None:
            centre, size = np.asarray(mount.box.center, float), np.asarray(mount.box.size, float)
            self.low, self.high = centre - size / 2, centre + size / 2
            self.kind = "box"
        elif mount.rectangles is not None:
            self.kind = "rectangles"
            self.origins = np.array([r.origin for r in mount.rectangles], dtype=float)
            self.edges = np.array([[r.u, r.v] for r in mount.rectangles], dtype=float)
        else:
            self.kind = "brackets"
            self.points = np.array([b.xyz for b in mount.brackets], dtype=float)
            self.names = [b.name for b in mount.brackets]

    def corners(self) -> np.ndarray:
        """(m, 3) points whose convex hull contains the region (m, world)."""
        if self.kind == "box":
            signs = np.array(np.meshgrid([0, 1], [0, 1], [0, 1])).reshape(3, -1).T
            return self.low + signs * (self.high - self.low)
        if self.kind == "rectangles":
            st = np.array([[0, 0], [1, 0], [0, 1], [1, 1]], dtype=float)
            return (self.origins[:, None] + st @ self.edges).reshape(-1, 3)
        return self.points.copy()

    def distance(self, points) -> np.ndarray:
        """(n,) distance (m) from each of (n, 3) points to the region (0 inside)."""
        points = np.atleast_2d(np.asarray(points, dtype=float))
        if self.kind == "box":
            outside = np.maximum(self.low - points, 0) + np.maximum(points - self.high, 0)
            return np.linalg.norm(outside, axis=1)
        if self.kind == "brackets":
            offsets = points[:, None] - self.points[None]
            return np.linalg.norm(offsets, axis=2).min(axis=1)
        return np.min([self._rectangle_distance(points, i) for i in range(len(self.origins))], 0)

    def _rectangle_distance(self, points: np.ndarray, index: int) -> np.ndarray:
        """(n,) distance from points to rectangle ``index``: to the foot on its plane
        when that lies on the patch, else to the nearest of its 4 border segments."""
        origin, (u, v) = self.origins[index], self.edges[index]
        basis = np.stack([u, v], axis=1)  # (3, 2)
        st, *_ = np.linalg.lstsq(basis, (points - origin).T, rcond=None)
        inside = np.all((st >= 0) & (st <= 1), axis=0)
        best = np.linalg.norm(points - (origin + (basis @ np.clip(st, 0, 1)).T), axis=1)
        # Off the patch the nearest point lies on one of the 4 border segments.
        for start, edge in ((origin, u), (origin, v), (origin + u, v), (origin + v, u)):
            t = np.clip((points - start) @ edge / (edge @ edge), 0, 1)
            gap = np.linalg.norm(points - (start + t[:, None] * edge), axis=1)
            best = np.where(inside, best, np.minimum(best, gap))
        return best


class FixedMount(RobotModel):
    """The mounting region of a fixed camera as a 6-"joint" robot (see module doc).

    Parameters
    ----------
    mount : the scene's ``Mount``.
    """

    dof = 6
    shapes = ()

    def __init__(self, mount, name: str = MOUNT_NAME):
        self.name = name
        self.region = MountRegion(mount)
        corners = self.region.corners()
        low, high = corners.min(axis=0), corners.max(axis=0)
        rotation = np.tile([-np.pi, np.pi], (3, 1))
        self.joint_limits = np.vstack([np.stack([low, high], axis=1), rotation])
        self.home = np.concatenate([(low + high) / 2, np.zeros(3)])
        self.base2world = np.eye(4)

    @property
    def prismatic(self) -> np.ndarray:
        return np.array([True, True, True, False, False, False])

    def link_frames(self, joints) -> np.ndarray:
        joints, _ = as_batch(joints, 1)
        frames = np.tile(np.eye(4), (len(joints), 2, 1, 1))
        frames[:, 1, :3, :3] = Rotation.from_rotvec(joints[:, 3:6]).as_matrix()
        frames[:, 1, :3, 3] = joints[:, :3]
        return frames

    def ik_batch(self, flange2world) -> tuple[np.ndarray, np.ndarray]:
        flange2world, _ = as_batch(flange2world, 2)
        rotvec = Rotation.from_matrix(flange2world[:, :3, :3]).as_rotvec()
        solutions = np.concatenate([flange2world[:, :3, 3], rotvec], axis=1)[:, None]
        valid = (self.reach_deficit(flange2world) <= ON_REGION)[:, None]
        return np.where(valid[..., None], solutions, np.nan), valid

    def reach_deficit(self, flange2world) -> np.ndarray:
        flange2world, _ = as_batch(flange2world, 2)
        return self.region.distance(flange2world[:, :3, 3])

    def joint_axes(self, joints):
        link2world = self.link_frames(joints)
        n = len(link2world)
        axes = np.tile(np.eye(3), (n, 2, 1))
        points = np.repeat(link2world[:, 1:2, :3, 3], 6, axis=1)
        return link2world, axes, points

    def within_limits(self, joints) -> np.ndarray:
        joints = np.asarray(joints, dtype=float)
        return self.region.distance(joints.reshape(-1, 6)[:, :3]).reshape(joints.shape[:-1]) <= (
            ON_REGION
        )


def camera_carrier(scene, robots: dict) -> RobotModel:
    """The model that moves the camera: the carrying robot of ``robots`` (name ->
    model), or a :class:`FixedMount` for a camera with ``mount``."""
    if scene.camera.mount is not None:
        return FixedMount(scene.camera.mount)
    return robots[scene.camera.robot]
