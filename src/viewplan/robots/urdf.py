"""Serial robots read from URDF files (parsed with yourdfpy, kinematics in numpy).

The chain runs from the root link to a tip link (the flange): ``tip_link`` if given,
else the last link of the longest root-to-leaf path (most joints; ties go to the leaf
that comes first in the file). Joints on the chain may be ``revolute``,
``continuous``, ``prismatic`` or ``fixed``; links off the chain are ignored. Every
chain link is one frame of :meth:`UrdfRobot.link_frames` (fixed joints included),
link 0 the root, the last the tip. Forward kinematics composes the joint origins and
joint motions with numpy for all configurations at once; yourdfpy is used only to
parse the file. IK is numerical (:mod:`viewplan.robots.numerical_ik`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
import trimesh
import yourdfpy

from viewplan.errors import SceneError
from viewplan.robots.base import LinkShape, RobotModel, as_batch
from viewplan.robots.dh import chain_link_frames
from viewplan.robots.numerical_ik import (
    DEFAULT_DLS_SETTINGS,
    DlsSettings,
    damped_least_squares,
    draw_seeds,
    numerical_ik_batch,
)

MOVING_JOINT_TYPES = ("revolute", "continuous", "prismatic")
SUPPORTED_JOINT_TYPES = (*MOVING_JOINT_TYPES, "fixed")
POSITION_ONLY_ITERATIONS = 12
"""Iteration budget of the position-only solves behind :meth:`UrdfRobot.reach_deficit`
(3 equations, 6 unknowns: most runs converge or stall within it; a residual left
unconverged may be a few mm above that of a longer run)."""


@dataclass(frozen=True)
class ChainJoint:
    """One joint of the serial chain.

    Parameters
    ----------
    name : URDF joint name.
    kind : ``"revolute"``, ``"prismatic"`` or ``"fixed"`` (continuous -> revolute).
    child2joint_zero : (4, 4) the joint ``origin`` (child -> parent at q = 0).
    axis : (3,) unit axis in the child frame.
    """

    name: str
    kind: str
    child2joint_zero: np.ndarray
    axis: np.ndarray


def load_urdf(path: Path) -> yourdfpy.URDF:
    """Parse ``path`` without building scene graphs or loading meshes."""
    if not path.is_file():
        raise SceneError("URDF file not found", file=str(path), field="urdf")
    try:
        return yourdfpy.URDF.load(
            str(path),
            build_scene_graph=False,
            build_collision_scene_graph=False,
            load_meshes=False,
            load_collision_meshes=False,
        )
    except Exception as error:  # yourdfpy/lxml raise many types for a bad file
        raise SceneError(f"cannot parse URDF: {error}", file=str(path), field="urdf") from error


def chain_to_tip(urdf: yourdfpy.URDF, tip_link: str | None, file: str) -> list:
    """The URDF joints from the root to ``tip_link`` (default: deepest leaf)."""
    joint_to_child = {joint.child: joint for joint in urdf.robot.joints}
    if tip_link is None:
        parents = {joint.parent for joint in urdf.robot.joints}
        leaves = [link.name for link in urdf.robot.links if link.name not in parents]

        def depth(link):
            count = 0
            while link in joint_to_child:
                link, count = joint_to_child[link].parent, count + 1
            return count

        tip_link = max(leaves, key=depth)
    elif tip_link not in urdf.link_map:
        raise SceneError(f"no link named {tip_link!r}", file=file, field="tip_link")
    chain = []
    link = tip_link
    while link in joint_to_child:
        chain.append(joint_to_child[link])
        link = joint_to_child[link].parent
    return chain[::-1]


def chain_joint(joint, file: str) -> ChainJoint:
    """Check one URDF joint and convert it."""
    if joint.type not in SUPPORTED_JOINT_TYPES:
        raise SceneError(
            f"joint {joint.name!r} of type {joint.type!r} is not supported "
            f"({', '.join(SUPPORTED_JOINT_TYPES)})",
            file=file,
            field=f"joints.{joint.name}",
        )
    if joint.mimic is not None:
        raise SceneError(
            f"mimic joint {joint.name!r} is not supported", file=file, field=f"joints.{joint.name}"
        )
    axis = np.array([1.0, 0.0, 0.0]) if joint.axis is None else np.asarray(joint.axis, float)
    axis_length = np.linalg.norm(axis)
    if joint.type in MOVING_JOINT_TYPES and not axis_length > 1e-12:
        raise SceneError(
            f"joint {joint.name!r} has a zero axis {axis.tolist()}",
            file=file,
            field=f"joints.{joint.name}.axis",
        )
    origin = np.eye(4) if joint.origin is None else np.asarray(joint.origin, float)
    kind = "revolute" if joint.type == "continuous" else joint.type
    return ChainJoint(joint.name, kind, origin, axis / axis_length if axis_length > 0 else axis)


def joint_limits_of(joints: list, chain: list[ChainJoint], file: str) -> np.ndarray:
    """(dof, 2) limits of the moving joints (rad or m): continuous joints +-pi; for
    revolute and prismatic joints a missing ``lower`` or ``upper`` (or ``<limit>``) is 0,
    as in the URDF specification, and lower < upper is required."""
    limits = []
    for joint, converted in zip(joints, chain, strict=True):
        if converted.kind == "fixed":
            continue
        if joint.type == "continuous":
            limits.append((-np.pi, np.pi))
            continue
        limit = joint.limit
        lower = 0.0 if limit is None or limit.lower is None else float(limit.lower)
        upper = 0.0 if limit is None or limit.upper is None else float(limit.upper)
        if not lower < upper:
            raise SceneError(
                f"{joint.type} joint {joint.name!r} needs limit lower < upper, got "
                f"[{lower}, {upper}] (a missing bound is 0)",
                file=file,
                field=f"joints.{joint.name}.limit",
            )
        limits.append((lower, upper))
    return np.array(limits, dtype=float).reshape(-1, 2)


def link_shapes(urdf: yourdfpy.URDF, link_names: list[str], urdf_dir: Path) -> tuple:
    """Collision geometry of the chain links as :class:`LinkShape` (meshes loaded)."""
    shapes = []
    for index, link_name in enumerate(link_names):
        for collision in urdf.link_map[link_name].collisions:
            shape2link = np.eye(4) if collision.origin is None else np.asarray(collision.origin)
            geometry = collision.geometry
            if geometry.box is not None:
                shapes.append(
                    LinkShape(index, "box", tuple(map(float, geometry.box.size)), shape2link)
                )
            elif geometry.cylinder is not None:
                size = (float(geometry.cylinder.radius), float(geometry.cylinder.length))
                shapes.append(LinkShape(index, "cylinder", size, shape2link))
            elif geometry.sphere is not None:
                shapes.append(
                    LinkShape(index, "sphere", (float(geometry.sphere.radius),), shape2link)
                )
            elif geometry.mesh is not None:
                mesh = load_mesh(geometry.mesh, urdf_dir)
                shapes.append(LinkShape(index, "mesh", (), shape2link, mesh))
    return tuple(shapes)


def load_mesh(mesh_geometry, urdf_dir: Path) -> trimesh.Trimesh:
    """Load a URDF ``<mesh>`` (``package://`` and relative paths resolved) and scale it."""
    filename = yourdfpy.filename_handler_magic(mesh_geometry.filename, dir=str(urdf_dir))
    try:
        mesh = trimesh.load(filename, force="mesh")
    except Exception as error:  # trimesh raises many types for a bad or missing file
        raise SceneError(
            f"cannot load collision mesh {mesh_geometry.filename!r}: {error}",
            file=str(urdf_dir),
            field="collision.mesh",
        ) from error
    if mesh_geometry.scale is not None:
        mesh.apply_scale(mesh_geometry.scale)
    return mesh


def contiguous_index(indices: np.ndarray) -> np.ndarray | slice:
    """``indices`` (k,) ints as an equivalent slice if they are consecutive, else as is."""
    if len(indices) and np.array_equal(indices, np.arange(indices[0], indices[0] + len(indices))):
        return slice(int(indices[0]), int(indices[0]) + len(indices))
    return indices


def cross_matrices(axes: np.ndarray) -> np.ndarray:
    """(m, 3, 3) skew matrices [a]x of unit axes (m, 3): [a]x v = a x v."""
    cross = np.zeros((len(axes), 3, 3))
    cross[:, 0, 1], cross[:, 0, 2], cross[:, 1, 2] = -axes[:, 2], axes[:, 1], -axes[:, 0]
    cross[:, 1, 0], cross[:, 2, 0], cross[:, 2, 1] = axes[:, 2], -axes[:, 1], axes[:, 0]
    return cross


class UrdfRobot(RobotModel):
    """A serial robot from a URDF file.

    Parameters
    ----------
    path : URDF file.
    name : robot name (default: the URDF's).
    base2world : (4, 4) root link -> world.
    tip_link : flange link name (default: deepest leaf, see the module docstring).
    rng : draws the random IK seeds and the seed of the restart generator once, so
        repeated IK calls on the same poses agree.
    n_seeds : IK seeds per pose: ``home`` plus ``n_seeds - 1`` uniform in the limits.
    ik_settings : damped-least-squares settings.
    """

    def __init__(
        self,
        path,
        name: str | None = None,
        base2world=None,
        tip_link: str | None = None,
        rng: np.random.Generator | None = None,
        n_seeds: int = 8,
        ik_settings: DlsSettings = DEFAULT_DLS_SETTINGS,
    ):
        path = Path(path)
        urdf = load_urdf(path)
        urdf_joints = chain_to_tip(urdf, tip_link, str(path))
        if not urdf_joints:
            raise SceneError("the URDF has no joints", file=str(path), field="urdf")
        self.chain = [chain_joint(joint, str(path)) for joint in urdf_joints]
        self.link_names = [urdf_joints[0].parent] + [joint.child for joint in urdf_joints]
        self.moving = [i for i, joint in enumerate(self.chain) if joint.kind != "fixed"]
        if not self.moving:
            raise SceneError("the URDF chain has no moving joint", file=str(path), field="urdf")
        self.name = name or urdf.robot.name
        self.dof = len(self.moving)
        self.joint_names = [self.chain[i].name for i in self.moving]
        self.joint_limits = joint_limits_of(urdf_joints, self.chain, str(path))
        self.home = np.clip(np.zeros(self.dof), self.joint_limits[:, 0], self.joint_limits[:, 1])
        self.base2world = np.eye(4) if base2world is None else np.asarray(base2world, float)
        self.shapes = link_shapes(urdf, self.link_names, path.parent)
        self.ik_settings = ik_settings
        rng = rng or np.random.default_rng(0)
        self.ik_seeds = draw_seeds(self, n_seeds, rng)
        self.restart_seed = int(rng.integers(2**63))
        self._is_prismatic = np.array([self.chain[i].kind == "prismatic" for i in self.moving])
        # Precomputed per-joint data for vectorised FK: a revolute joint's child ->
        # parent rotation R_o Rot(axis, q) (Rodrigues, K = [axis]x) is
        # R_o (I + K^2) + sin q R_o K - cos q R_o K^2; a prismatic one's shift along R_o axis.
        self._origins = np.stack([joint.child2joint_zero for joint in self.chain])
        moving = np.array(self.moving)
        self._moving_axes = np.stack([self.chain[i].axis for i in self.moving])
        self._revolute = np.flatnonzero(~self._is_prismatic)  # dof indices
        self._sliding = np.flatnonzero(self._is_prismatic)
        self._revolute_chain, self._sliding_chain = moving[self._revolute], moving[self._sliding]
        # Slices where the indices are a contiguous run: views, not fancy-index copies.
        self._revolute_columns = contiguous_index(self._revolute)
        self._revolute_links = contiguous_index(self._revolute_chain)
        self._moving_children = contiguous_index(moving + 1)  # link of each joint's child
        origin_rot = self._origins[self._revolute_chain, :3, :3]
        cross = cross_matrices(self._moving_axes[self._revolute])
        cross_sq = cross @ cross
        self._rot_fixed = origin_rot @ (np.eye(3) + cross_sq)
        self._rot_sin, self._rot_cos = origin_rot @ cross, origin_rot @ cross_sq
        sliding_rot = self._origins[self._sliding_chain, :3, :3]
        self._slide_directions = (sliding_rot @ self._moving_axes[self._sliding, :, None])[..., 0]

    @property
    def prismatic(self) -> np.ndarray:
        return self._is_prismatic

    def set_limits_and_home(self, joint_limits=None, home=None) -> None:
        """As :meth:`RobotModel.set_limits_and_home`; the IK seeds are redrawn with the
        same random numbers mapped into the new limits, and seed 0 is the new home."""
        old_low, old_span = self.joint_limits[:, 0], np.ptp(self.joint_limits, axis=1)
        unit_seeds = (self.ik_seeds - old_low) / old_span
        super().set_limits_and_home(joint_limits, home)
        self.ik_seeds = self.joint_limits[:, 0] + unit_seeds * np.ptp(self.joint_limits, axis=1)
        self.ik_seeds[0] = self.home

    def link_frames(self, joints) -> np.ndarray:
        """Link -> world (n, n_links, 4, 4): joint i's child -> parent is the joint
        ``origin`` times its motion, a rotation about the axis (revolute) or a shift
        along it (prismatic), identity if fixed."""
        joints, _ = as_batch(joints, 1)
        child2parent = np.empty((len(joints), *self._origins.shape))
        child2parent[:] = self._origins
        if len(self._revolute):
            angles = joints[:, self._revolute_columns, None, None]
            child2parent[:, self._revolute_links, :3, :3] = (
                self._rot_fixed + np.sin(angles) * self._rot_sin - np.cos(angles) * self._rot_cos
            )
        if len(self._sliding):
            shift = child2parent[..., :3, 3]  # a view: (n, n_chain, 3)
            shift[:, self._sliding_chain] += joints[:, self._sliding, None] * self._slide_directions
        return chain_link_frames(self.base2world, child2parent)

    def joint_axes(self, joints) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        # A joint's motion keeps its axis (given in the child frame) fixed, and the
        # child origin stays on the axis: both come from the child link frames.
        link2world = self.link_frames(joints)
        child2world = link2world[:, self._moving_children]
        axes = (child2world[..., :3, :3] @ self._moving_axes[..., None])[..., 0]
        return link2world, axes, child2world[..., :3, 3]

    def ik_batch(self, flange2world, reference=None) -> tuple[np.ndarray, np.ndarray]:
        """Numerical IK from ``ik_seeds`` (``reference`` (dof,) replaces the home seed).

        Poses beyond the reach sphere (:meth:`sphere_deficit` > 0) are not attempted.

        Returns (n, n_seeds, dof) solutions and (n, n_seeds) valid; see
        :meth:`RobotModel.ik_batch`.
        """
        flange2world, _ = as_batch(flange2world, 2)
        seeds = self.ik_seeds
        if reference is not None:
            seeds = np.concatenate([np.asarray(reference, float)[None], seeds[1:]])
        restarts = np.random.default_rng(self.restart_seed)  # same pose, same answer
        solutions = np.full((len(flange2world), len(seeds), self.dof), np.nan)
        valid = np.zeros(solutions.shape[:2], dtype=bool)
        in_reach = self.sphere_deficit(flange2world) == 0.0  # skip hopeless poses
        if in_reach.any():
            solutions[in_reach], valid[in_reach] = numerical_ik_batch(
                self, flange2world[in_reach], seeds, self.ik_settings, restarts
            )
        return solutions, valid

    def reach_deficit(self, flange2world) -> np.ndarray:
        """Distance (m) the flange position stays from the target, orientation ignored.

        The larger of two estimates: how far the flange is beyond a sphere that
        bounds the reachable set (:meth:`sphere_deficit`, a lower bound), and the
        smallest position residual that position-only damped least squares from the
        IK seeds reaches (within the joint limits: a numerical search cannot ignore
        them; an upper bound on the distance if it found the best local minimum).
        0 when the position-only search converges.
        """
        flange2world, _ = as_batch(flange2world, 2)
        if len(flange2world) == 0:
            return np.zeros(0)
        return np.maximum(self.sphere_deficit(flange2world), self.position_residual(flange2world))

    def position_residual(self, flange2world) -> np.ndarray:
        """(n,) smallest flange-position error (m) of position-only DLS from the IK seeds
        toward (n, 4, 4) flange poses; 0 where it converged."""
        settings = replace(
            self.ik_settings,
            rotation_weight=0.0,
            max_iterations=min(self.ik_settings.max_iterations, POSITION_ONLY_ITERATIONS),
            first_solution_only=True,
        )
        n, n_seeds = len(flange2world), len(self.ik_seeds)
        targets = np.repeat(flange2world, n_seeds, axis=0)
        joints, converged = damped_least_squares(
            self,
            targets,
            np.tile(self.ik_seeds, (n, 1)),
            settings,
            None,
            np.arange(len(targets)) // n_seeds,
        )
        gap = np.linalg.norm(self.flange2world(joints)[:, :3, 3] - targets[:, :3, 3], axis=1)
        return np.where(converged, 0.0, gap).reshape(n, n_seeds).min(axis=1)

    def sphere_deficit(self, flange2world) -> np.ndarray:
        """Distance (m) of the flange beyond a sphere that bounds the reachable set.

        The sphere is centred on the first moving joint's origin (fixed in the base)
        with radius the sum of the later joint offsets (plus prismatic travel), so
        0 for every reachable pose; poses inside the sphere may still be unreachable.
        """
        flange2world, _ = as_batch(flange2world, 2)
        flange2base = self.world2base @ flange2world
        first = self.moving[0]
        joint2world = self.link_frames(self.home)[0, first] @ self._origins[first]
        joint2base = self.world2base @ joint2world
        radius = sum(np.linalg.norm(j.child2joint_zero[:3, 3]) for j in self.chain[first + 1 :])
        travel = np.abs(self.joint_limits[self._is_prismatic]).max(axis=1, initial=0.0).sum()
        distance = np.linalg.norm(flange2base[:, :3, 3] - joint2base[:3, 3], axis=1)
        return np.maximum(distance - radius - travel, 0.0)
