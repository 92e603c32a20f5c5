"""SE(3) helpers. Poses are (4, 4) homogeneous matrices named by frames: ``cam2world``
maps camera coordinates to world coordinates, so ``a2c = b2c @ a2b``.
Batched forms take (..., 4, 4)."""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from viewplan.errors import ViewplanValueError


def rpy_to_matrix(rpy: Iterable[float]) -> np.ndarray:
    """Rotation (3, 3) from roll, pitch, yaw (radians), R = Rz(yaw) Ry(pitch) Rx(roll)."""
    roll, pitch, yaw = (float(a) for a in rpy)
    cr, sr, cp, sp, cy, sy = (
        np.cos(roll),
        np.sin(roll),
        np.cos(pitch),
        np.sin(pitch),
        np.cos(yaw),
        np.sin(yaw),
    )
    return np.array(
        [
            [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
            [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
            [-sp, cp * sr, cp * cr],
        ]
    )


def make_transform(
    rotation: ArrayLike | None = None, translation: ArrayLike | None = None
) -> np.ndarray:
    """(4, 4) transform from a (3, 3) rotation and a (3,) translation (metres)."""
    a2b = np.eye(4)
    if rotation is not None:
        a2b[:3, :3] = rotation
    if translation is not None:
        a2b[:3, 3] = translation
    return a2b


def invert(a2b: np.ndarray) -> np.ndarray:
    """Inverse of rigid transform(s) (..., 4, 4): returns b2a."""
    rot = a2b[..., :3, :3]
    rot_t = np.swapaxes(rot, -1, -2)
    b2a = np.zeros_like(a2b)
    b2a[..., :3, :3] = rot_t
    b2a[..., :3, 3] = -np.einsum("...ij,...j->...i", rot_t, a2b[..., :3, 3])
    b2a[..., 3, 3] = 1.0
    return b2a


def transform_points(a2b: np.ndarray, points_a: np.ndarray) -> np.ndarray:
    """Map points (n, 3) in frame a to frame b with a2b (4, 4); returns (n, 3)."""
    result: np.ndarray[Any, Any] = points_a @ a2b[:3, :3].T + a2b[:3, 3]
    return result


def cross_rows(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(n, 3) row-wise cross products of (n, 3) arrays: ``np.cross(a, b)``'s arithmetic
    (bit for bit) without its axis handling, which dominates for a few rows."""
    a0, a1, a2 = a[:, 0], a[:, 1], a[:, 2]
    b0, b1, b2 = b[:, 0], b[:, 1], b[:, 2]
    product = np.empty(np.broadcast_shapes(a.shape, b.shape))
    product[:, 0] = a1 * b2 - a2 * b1
    product[:, 1] = a2 * b0 - a0 * b2
    product[:, 2] = a0 * b1 - a1 * b0
    return product


MIN_LOOK_DISTANCE = 1e-9
"""Closest (m) an eye may be to its look-at target for :func:`look_at`."""


def look_at(eye: ArrayLike, target: ArrayLike, up: ArrayLike = (0.0, 0.0, 1.0)) -> np.ndarray:
    """cam2world (4, 4) for a camera at ``eye`` looking at ``target``.

    Camera frame convention (OpenCV): +z along the optical axis, +x to the image
    right, +y down the image. ``up`` is the world direction that appears "up" in the
    image; if it is parallel to the viewing direction, world +y (or +x) is used.
    Batched: eye, target (n, 3) give (n, 4, 4).

    Raises
    ------
    ViewplanValueError
        if an eye lies within :data:`MIN_LOOK_DISTANCE` of its target (any row):
        the viewing direction is undefined.
    """
    eye = np.asarray(eye, dtype=float)
    target = np.asarray(target, dtype=float)
    single = eye.ndim == 1
    eye, target = np.atleast_2d(eye), np.atleast_2d(target)
    eye, target = np.broadcast_arrays(eye, target)
    z = target - eye
    norm = np.linalg.norm(z, axis=1, keepdims=True)
    if not np.all(norm >= MIN_LOOK_DISTANCE):
        rows = np.flatnonzero(~(norm[:, 0] >= MIN_LOOK_DISTANCE))
        where = "" if single else f" (rows {rows[:5].tolist()})"
        raise ViewplanValueError(f"camera position equals the look-at point{where}")
    z = z / norm
    up = np.broadcast_to(np.asarray(up, dtype=float), z.shape)
    x = cross_rows(z, up)
    xn = np.linalg.norm(x, axis=1, keepdims=True)
    fallback = xn[:, 0] < 1e-9
    if np.any(fallback):
        alt = np.where(np.abs(z[fallback, 1:2]) < 0.9, [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]])
        x[fallback] = cross_rows(z[fallback], alt)
        xn = np.linalg.norm(x, axis=1, keepdims=True)
    x = x / xn
    y = cross_rows(z, x)
    cam2world = np.zeros((len(eye), 4, 4))
    cam2world[:, :3, 0], cam2world[:, :3, 1], cam2world[:, :3, 2] = x, y, z
    cam2world[:, :3, 3] = eye
    cam2world[:, 3, 3] = 1.0
    return cam2world[0] if single else cam2world


LEVEL_CONE = np.radians(30.0)
"""Angle (rad) from the vertical within which :func:`level_up` turns the image axes
toward the task's long axis (fully so at the vertical)."""
LEVEL_GAIN = 20.0
"""Strength of the task axis in :func:`level_up` at the vertical (against world up's
sin of the tilt): at 3 degrees off vertical the image roll is within 0.4 degrees of
the task axis."""


def level_up(
    view_direction: ArrayLike, long_axis: ArrayLike, world_up: ArrayLike = (0.0, 0.0, 1.0)
) -> np.ndarray:
    """``up`` hints (n, 3) for :func:`look_at` that define the image roll everywhere.

    Far from the vertical, world up is image up. Within :data:`LEVEL_CONE` of it
    (looking down or up), where world up says little or nothing, the image x axis (u)
    turns toward ``long_axis`` projected onto the image plane, smoothly:
    ``up = world_up + g(t) (long_axis x z) / |long_axis x z|``, t the tilt from the
    vertical, g = LEVEL_GAIN (1 - t / LEVEL_CONE)^2 for t < LEVEL_CONE, else 0; at
    the vertical the image x axis is the long axis exactly.

    Parameters
    ----------
    view_direction : (n, 3) or (3,) optical axis directions (need not be unit).
    long_axis : (3,) world direction image u should follow near the vertical (not
        vertical itself).
    """
    z = np.atleast_2d(np.asarray(view_direction, dtype=float))
    z = z / np.linalg.norm(z, axis=1, keepdims=True)
    up = np.asarray(world_up, dtype=float)
    tilt = np.arccos(np.clip(np.abs(z @ up) / np.linalg.norm(up), 0.0, 1.0))
    gain = LEVEL_GAIN * np.clip(1.0 - tilt / LEVEL_CONE, 0.0, None) ** 2
    side = cross_rows(np.broadcast_to(np.asarray(long_axis, dtype=float), z.shape), z)
    length = np.linalg.norm(side, axis=1, keepdims=True)
    side = np.where(length > 1e-12, side / np.maximum(length, 1e-12), 0.0)
    hints: np.ndarray[Any, Any] = up + gain[:, None] * side
    return hints
