"""The robot interface every kinematic model implements.

A robot is a serial chain of links. ``link_frames`` gives link->world transforms for
a batch of configurations: link 0 is the robot base (``base2world``), the last link is
the flange the camera is bolted to. Joint values are radians (metres for prismatic
joints of URDF robots).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from viewplan.errors import ViewplanValueError
from viewplan.geometry.transforms import invert

if TYPE_CHECKING:
    import trimesh

LIMIT_TOLERANCE = 1e-9
"""Joint values this far (rad or m) outside a limit still count as within it."""
NEXT, AFTER = [1, 2, 0], [2, 0, 1]
"""Cyclic index shifts: (a x b)_i = a_next b_after - a_after b_next."""


@dataclass(frozen=True)
class LinkShape:
    """A collision/render primitive rigidly attached to one link.

    Parameters
    ----------
    link : index into the link axis of :meth:`RobotModel.link_frames`; 0 = base.
    kind : ``"capsule"``, ``"cylinder"``, ``"box"``, ``"sphere"`` or ``"mesh"``.
    size : capsule/cylinder ``(radius, length)`` along the local z axis, centred
        (a capsule's length excludes its hemispherical caps); box ``(x, y, z)`` full
        edge lengths; sphere ``(radius,)``; mesh ``()``. Metres.
    shape2link : (4, 4) shape frame -> link frame.
    mesh : the mesh in the shape frame, for ``kind == "mesh"``.
    link_name : the name the shape's link has in its robot description (a URDF link
        name), or None for ``"link<i>"``.
    """

    link: int
    kind: str
    size: tuple[float, ...]
    shape2link: np.ndarray
    mesh: trimesh.Trimesh | None = None
    link_name: str | None = None

    @property
    def label(self) -> str:
        """The link's name for messages: ``link_name``, else ``"link<i>"``."""
        return self.link_name or f"link{self.link}"


@dataclass(frozen=True)
class JointChain:
    """A serial chain as arrays, for the compiled kinematics of
    :mod:`viewplan.robots.chain_kernels`: chain joint j (of m) maps its child link to
    its parent by the origin (``origin_rotations[j]``, ``origin_shifts[j]``) times its
    motion about (revolute) or along (prismatic) ``axes[j]`` (child frame, unit) by
    joint value ``columns[j]``.

    Parameters
    ----------
    origin_rotations : (m, 3, 3); origin_shifts : (m, 3) m.
    kinds : (m,) int64, 0 fixed, 1 revolute, 2 prismatic.
    axes : (m, 3); columns : (m,) int64 dof index (-1 for fixed joints).
    """

    origin_rotations: np.ndarray
    origin_shifts: np.ndarray
    kinds: np.ndarray
    axes: np.ndarray
    columns: np.ndarray


def as_batch(array: np.ndarray, item_ndim: int) -> tuple[np.ndarray, bool]:
    """View ``array`` with one leading batch axis; also say whether it had none.

    Parameters
    ----------
    array : (..., item) array whose trailing ``item_ndim`` axes are one item.
    item_ndim : number of axes of one item (1 for joints, 2 for a 4x4 pose).

    Returns
    -------
    batch : (n, *item) float array.
    single : True if the input was a single item.
    """
    array = np.asarray(array, dtype=float)
    single = array.ndim == item_ndim
    return (array[None] if single else array), single


class RobotModel(ABC):
    """A serial robot arm: forward kinematics, inverse kinematics, limits, shapes.

    Attributes
    ----------
    name : robot name (from the scene).
    dof : number of joints.
    joint_limits : (dof, 2) lower and upper limit per joint (rad, or m if prismatic).
    home : (dof,) the configuration IK prefers.
    base2world : (4, 4) robot base -> world; setting it also sets ``world2base``.
    world2base : (4, 4) its inverse.
    shapes : collision primitives attached to links.
    n_static_links : links ``0 .. n_static_links - 1`` do not move with the joints
        (the base, and what is fixed to it before the first moving joint).
    """

    name: str
    dof: int
    joint_limits: np.ndarray
    home: np.ndarray
    shapes: tuple[LinkShape, ...]
    n_static_links: int = 1

    def touching_allowed(self, first: LinkShape, second: LinkShape) -> bool:
        """True when two of the robot's shapes are never checked against each other:
        here, shapes on the same or adjacent links."""
        return abs(first.link - second.link) <= 1

    def search_limits(self) -> np.ndarray:
        """(dof, 2) the joint ranges worth searching: each revolute joint one turn
        centred on ``home`` intersected with its limits; prismatic joints their limits."""
        limits = np.array(self.joint_limits, dtype=float)
        revolute = ~self.prismatic
        limits[revolute, 0] = np.maximum(limits[revolute, 0], self.home[revolute] - np.pi)
        limits[revolute, 1] = np.minimum(limits[revolute, 1], self.home[revolute] + np.pi)
        return limits

    @property
    def base2world(self) -> np.ndarray:
        return self._base2world

    @base2world.setter
    def base2world(self, base2world) -> None:
        self._base2world = np.asarray(base2world, dtype=float)
        self.world2base = invert(self._base2world)

    @abstractmethod
    def link_frames(self, joints) -> np.ndarray:
        """Link -> world transforms.

        Parameters
        ----------
        joints : (n, dof) or (dof,) joint values.

        Returns
        -------
        (n, n_links, 4, 4) link -> world; link 0 is the base, the last is the flange.
        A single configuration gives (1, n_links, 4, 4).
        """

    @abstractmethod
    def ik_batch(self, flange2world) -> tuple[np.ndarray, np.ndarray]:
        """All inverse kinematics solutions for many flange poses.

        Parameters
        ----------
        flange2world : (n, 4, 4) desired flange poses.

        Returns
        -------
        solutions : (n, m, dof) joint values, valid ones first, each row's valid
            solutions sorted by distance to ``home``; invalid entries are NaN.
        valid : (n, m) bool, True where the solution reaches the pose within limits.
        """

    @abstractmethod
    def reach_deficit(self, flange2world) -> np.ndarray:
        """Distance (m) the pose is out of reach, ignoring joint limits.

        Parameters
        ----------
        flange2world : (n, 4, 4) or (4, 4) desired flange poses.

        Returns
        -------
        (n,) metres; 0 means reachable if limits are ignored, larger is farther away.
        """

    def limit_excess(self, flange2world) -> np.ndarray:
        """How far (rad or m, summed over joints) the IK branch nearest its joint
        limits lies outside them, for poses reachable if limits are ignored.

        Parameters
        ----------
        flange2world : (n, 4, 4) or (4, 4) desired flange poses.

        Returns
        -------
        (n,); 0 where some branch is within the limits, ``inf`` where no branch
        reaches the pose or the model cannot tell (this default).
        """
        flange2world, _ = as_batch(flange2world, 2)
        return np.full(len(flange2world), np.inf)

    @abstractmethod
    def joint_axes(self, joints) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint axes in the world frame, for Jacobians.

        Parameters
        ----------
        joints : (n, dof) or (dof,) joint values.

        Returns
        -------
        link2world : (n, n_links, 4, 4) as :meth:`link_frames`.
        axes : (n, dof, 3) unit axis of each joint (world).
        points : (n, dof, 3) a point on each joint axis (world, m).
        """

    def joint_chain(self) -> JointChain | None:
        """The chain as arrays for compiled kinematics, or None (this default: numerical
        IK then runs on :meth:`jacobian`)."""
        return None

    @property
    def prismatic(self) -> np.ndarray:
        """(dof,) bool, True for prismatic (sliding) joints; all False unless overridden."""
        return np.zeros(self.dof, dtype=bool)

    def jacobian(self, joints) -> tuple[np.ndarray, np.ndarray]:
        """Geometric Jacobian of the flange, world frame, computed from the link frames.

        Parameters
        ----------
        joints : (n, dof) or (dof,) joint values.

        Returns
        -------
        flange2world : (n, 4, 4).
        jacobian : (n, 6, dof); rows 0-2 flange-origin velocity (m per joint unit),
            rows 3-5 angular velocity (rad per joint unit), both in world axes.
        """
        link2world, axes, points = self.joint_axes(joints)
        flange2world = link2world[:, -1]
        lever = flange2world[:, None, :3, 3] - points  # (n, dof, 3)
        jacobian = np.empty((len(axes), 6, self.dof))
        # Revolute: axis x lever (written out: np.cross is slow on small arrays).
        cross = axes[..., NEXT] * lever[..., AFTER] - axes[..., AFTER] * lever[..., NEXT]
        jacobian[:, :3] = np.swapaxes(cross, 1, 2)
        jacobian[:, 3:] = np.swapaxes(axes, 1, 2)
        prismatic = self.prismatic
        if prismatic.any():
            jacobian[:, :3, prismatic] = jacobian[:, 3:, prismatic]
            jacobian[:, 3:, prismatic] = 0.0
        return flange2world, jacobian

    @property
    def n_links(self) -> int:
        """Number of frames along the link axis of :meth:`link_frames`."""
        return self.link_frames(self.home).shape[1]

    def flange2world(self, joints) -> np.ndarray:
        """Flange -> world, (n, 4, 4) for (n, dof) joints or (4, 4) for (dof,)."""
        batch, single = as_batch(joints, 1)
        flange2world = self.link_frames(batch)[:, -1]
        return flange2world[0] if single else flange2world

    def ik(self, flange2world) -> np.ndarray:
        """All solutions for one flange pose.

        Parameters
        ----------
        flange2world : (4, 4) desired flange pose.

        Returns
        -------
        (k, dof) joint values within limits, nearest to ``home`` first; k may be 0.
        """
        solutions, valid = self.ik_batch(np.asarray(flange2world, dtype=float)[None])
        return solutions[0][valid[0]]

    def set_limits_and_home(self, joint_limits=None, home=None) -> None:
        """Override the joint limits and/or home configuration.

        Parameters
        ----------
        joint_limits : (dof, 2) lower < upper, or None to keep the current ones.
        home : (dof,) within the limits, or None to keep the current home clipped
            into the (new) limits.
        """
        limits = self.joint_limits if joint_limits is None else np.asarray(joint_limits, float)
        if limits.shape != (self.dof, 2) or not np.all(limits[:, 0] < limits[:, 1]):
            raise ViewplanValueError(
                f"joint_limits must be {self.dof} pairs (low < high), got shape {limits.shape}"
            )
        if home is None:
            home = np.clip(self.home, limits[:, 0], limits[:, 1])
        home = np.asarray(home, dtype=float)
        if home.shape != (self.dof,):
            raise ViewplanValueError(f"home must have {self.dof} values, got {home.size}")
        outside = (home < limits[:, 0] - LIMIT_TOLERANCE) | (home > limits[:, 1] + LIMIT_TOLERANCE)
        if outside.any():
            raise ViewplanValueError(
                f"home is outside the joint limits at joint(s) {np.flatnonzero(outside).tolist()}"
            )
        self.joint_limits, self.home = limits, home

    def within_limits(self, joints) -> np.ndarray:
        """True where every joint is inside its limits (tolerance ``LIMIT_TOLERANCE``).

        Parameters
        ----------
        joints : (..., dof) joint values.

        Returns
        -------
        (...) bool array.
        """
        joints = np.asarray(joints, dtype=float)
        low = self.joint_limits[:, 0] - LIMIT_TOLERANCE
        high = self.joint_limits[:, 1] + LIMIT_TOLERANCE
        return np.all((joints >= low) & (joints <= high), axis=-1)

    def joint_distance(self, joints) -> np.ndarray:
        """Euclidean joint-space distance (rad) from ``home``; (..., dof) -> (...).

        Joint values are taken literally (a revolute joint cannot travel across its
        limits), so no wrapping happens here: IK already chose, per joint, the
        2*pi-equivalent value nearest home within the limits.
        """
        offset = np.asarray(joints, dtype=float) - self.home
        return np.sqrt(np.einsum("...i,...i->...", offset, offset))

    def sort_solutions(
        self, solutions: np.ndarray, valid: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Order each row's solutions valid-first, then by distance to ``home``.

        Parameters
        ----------
        solutions : (n, m, dof); valid : (n, m) bool.

        Returns
        -------
        The same arrays reordered along axis 1; invalid entries set to NaN.
        """
        distance = np.where(valid, self.joint_distance(solutions), np.inf)
        order = distance.argsort(axis=1, kind="stable")
        rows = np.arange(len(order))[:, None]
        solutions, valid = solutions[rows, order], valid[rows, order]
        solutions[~valid] = np.nan
        return solutions, valid


def wrap_into_limits(angles: np.ndarray, joint_limits: np.ndarray, home: np.ndarray):
    """Shift revolute angles by multiples of 2*pi into their limits, nearest ``home``.

    Parameters
    ----------
    angles : (..., dof) radians, any range.
    joint_limits : (dof, 2) radians.
    home : (dof,) radians, within the limits.

    Returns
    -------
    wrapped : (..., dof) the 2*pi-equivalent of each angle that lies within its limits
        and is nearest ``home``; where none lies within them, the one nearest ``home``.
    inside : (...) bool, True where every joint could be wrapped inside its limits.
    """
    two_pi = 2.0 * np.pi
    low = joint_limits[:, 0] - LIMIT_TOLERANCE
    high = joint_limits[:, 1] + LIMIT_TOLERANCE
    nearest_home = angles + two_pi * np.rint((home - angles) * (1.0 / two_pi))
    # nearest_home is within pi of home, itself within the limits: if it overshoots
    # one limit, only one turn back the other way can land inside.
    turned = nearest_home - two_pi * (nearest_home > high) + two_pi * (nearest_home < low)
    turned_ok = (turned >= low) & (turned <= high)
    return np.where(turned_ok, turned, nearest_home), turned_ok.all(axis=-1)


def limit_violation(angles: np.ndarray, joint_limits: np.ndarray) -> np.ndarray:
    """Summed distance (rad) of revolute ``angles`` (..., dof) outside ``joint_limits``
    (dof, 2), each joint taken at its 2*pi-equivalent nearest the limits."""
    two_pi = 2.0 * np.pi
    low, high = joint_limits[:, 0], joint_limits[:, 1]
    middle = 0.5 * (low + high)
    nearest = angles + two_pi * np.rint((middle - angles) / two_pi)
    excess = np.zeros_like(nearest)
    for turn in (-two_pi, 0.0, two_pi):
        shifted = nearest + turn
        outside = np.maximum(low - shifted, 0.0) + np.maximum(shifted - high, 0.0)
        excess = outside if turn == -two_pi else np.minimum(excess, outside)
    return excess.sum(axis=-1)
