"""Denavit-Hartenberg chains with standard (distal) DH parameters.

Convention (standard DH, as in Corke's Robotics Toolbox ``DHRobot``): frame i is
attached to the distal end of link i and its z axis is the axis of joint i + 1.
Joint i's transform is

    link_i2link_{i-1} = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i),
    theta_i = q_i + offset_i.

Frame 0 is the robot base; frame dof is the flange.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from viewplan.robots.base import as_batch


@dataclass(frozen=True)
class DHTable:
    """Standard DH parameters of an all-revolute chain, one entry per joint.

    Parameters
    ----------
    d : (dof,) offsets along the previous z axis (m).
    a : (dof,) link lengths along the new x axis (m).
    alpha : (dof,) link twists about the new x axis (rad).
    offset : (dof,) joint angle offsets added to q (rad).
    """

    d: np.ndarray
    a: np.ndarray
    alpha: np.ndarray
    offset: np.ndarray

    @classmethod
    def from_lists(cls, d, a, alpha, offset=None) -> DHTable:
        d, a, alpha = (np.asarray(v, dtype=float) for v in (d, a, alpha))
        offset = np.zeros_like(d) if offset is None else np.asarray(offset, dtype=float)
        return cls(d=d, a=a, alpha=alpha, offset=offset)

    @property
    def dof(self) -> int:
        return len(self.d)

    @cached_property
    def constant_rows(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The parts of ``link_i2link_{i-1}`` that do not depend on theta_i.

        Returns
        -------
        cos_rows, sin_rows : (dof, 2, 4) rows 0-1 of the transform are
            ``cos(theta) * cos_rows + sin(theta) * sin_rows``.
        constant_rows : (dof, 2, 4) rows 2-3: ``(0, sin alpha, cos alpha, d)``, ``(0, 0, 0, 1)``.
        """
        ca, sa = np.cos(self.alpha), np.sin(self.alpha)
        zero, one = np.zeros(self.dof), np.ones(self.dof)
        cos_rows = np.stack([[one, zero, zero, self.a], [zero, ca, -sa, zero]])
        sin_rows = np.stack([[zero, -ca, sa, zero], [one, zero, zero, self.a]])
        constant_rows = np.stack([[zero, sa, ca, self.d], [zero, zero, zero, one]])
        return (
            np.moveaxis(cos_rows, -1, 0),
            np.moveaxis(sin_rows, -1, 0),
            np.moveaxis(constant_rows, -1, 0),
        )


def dh_joint_transforms(table: DHTable, joints: np.ndarray) -> np.ndarray:
    """Each joint's link_i -> link_{i-1} transform.

    Rows 0 and 1 are ``cos(theta) * cos_rows + sin(theta) * sin_rows`` and rows 2
    and 3 do not depend on theta (see :attr:`DHTable.constant_rows`).

    Parameters
    ----------
    table : the DH table.
    joints : (n, dof) joint angles (rad).

    Returns
    -------
    (n, dof, 4, 4) transforms, vectorised over configurations and joints.
    """
    theta = (joints + table.offset)[..., None, None]
    cos_rows, sin_rows, constant_rows = table.constant_rows
    link2previous = np.empty((joints.shape[0], table.dof, 4, 4))
    link2previous[..., :2, :] = np.cos(theta) * cos_rows + np.sin(theta) * sin_rows
    link2previous[..., 2:, :] = constant_rows
    return link2previous


def chain_link_frames(base2world: np.ndarray, link2previous: np.ndarray) -> np.ndarray:
    """Compose per-joint transforms into link -> world frames.

    Parameters
    ----------
    base2world : (4, 4) frame 0 -> world.
    link2previous : (n, k, 4, 4) link i -> link i-1 for i = 1..k.

    Returns
    -------
    (n, k + 1, 4, 4) link -> world, index 0 the base.
    """
    n, k = link2previous.shape[:2]
    link2world = np.empty((n, k + 1, 4, 4))
    link2world[:, 0] = base2world
    for i in range(k):
        link2world[:, i + 1] = link2world[:, i] @ link2previous[:, i]
    return link2world


def dh_link_frames(table: DHTable, base2world: np.ndarray, joints) -> np.ndarray:
    """Forward kinematics of a DH chain for many configurations.

    Parameters
    ----------
    table : the DH table.
    base2world : (4, 4) frame 0 -> world.
    joints : (n, dof) or (dof,) joint angles (rad).

    Returns
    -------
    (n, dof + 1, 4, 4) link -> world; index 0 is the base, index dof the flange.
    """
    joints, _ = as_batch(joints, 1)
    return chain_link_frames(base2world, dh_joint_transforms(table, joints))
