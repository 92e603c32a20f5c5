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


def dh_joint_transforms(table: DHTable, joints: np.ndarray) -> np.ndarray:
    """Each joint's link_i -> link_{i-1} transform.

    Parameters
    ----------
    table : the DH table.
    joints : (n, dof) joint angles (rad).

    Returns
    -------
    (n, dof, 4, 4) transforms, vectorised over configurations and joints.
    """
    theta = joints + table.offset
    ct, st = np.cos(theta), np.sin(theta)
    ca, sa = np.cos(table.alpha), np.sin(table.alpha)
    n = joints.shape[0]
    link2previous = np.zeros((n, table.dof, 4, 4))
    link2previous[..., 0, 0] = ct
    link2previous[..., 0, 1] = -st * ca
    link2previous[..., 0, 2] = st * sa
    link2previous[..., 0, 3] = table.a * ct
    link2previous[..., 1, 0] = st
    link2previous[..., 1, 1] = ct * ca
    link2previous[..., 1, 2] = -ct * sa
    link2previous[..., 1, 3] = table.a * st
    link2previous[..., 2, 1] = sa
    link2previous[..., 2, 2] = ca
    link2previous[..., 2, 3] = table.d
    link2previous[..., 3, 3] = 1.0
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
