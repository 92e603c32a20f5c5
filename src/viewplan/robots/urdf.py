"""Serial robots read from URDF files (parsed with yourdfpy, kinematics in numpy).

How a published URDF is read (chain, flange, static base links, links off the
chain) is in :mod:`viewplan.robots.urdf_structure`. Every chain link is one frame of
:meth:`UrdfRobot.link_frames` (fixed joints included), link 0 the root, the last the
flange. Forward kinematics composes the joint origins and joint motions with numpy
for all configurations at once; yourdfpy is used only to parse the file. IK is
closed-form where the arm's axes have a known shape (6R: :mod:`viewplan.robots.analytic`;
7R with joint 7 sampled: :mod:`viewplan.robots.redundant`), else numerical
(:mod:`viewplan.robots.numerical_ik`).

Self-collision: shapes on one rigid body (chain links joined by fixed joints, and
the links riding with them) never collide with each other, nor with the bodies one
moving joint away (adjacent links); further pairs named in an SRDF's
``disable_collisions`` or given to :meth:`UrdfRobot.allow_touching` are skipped too.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import replace
from pathlib import Path
from typing import cast

import numpy as np
import trimesh
import yourdfpy

from viewplan.errors import SceneError, ViewplanValueError
from viewplan.geometry.transforms import invert
from viewplan.robots.analytic import (
    ClosedForm,
    closed_form_ik,
    detect_closed_form,
    settle_branches,
)
from viewplan.robots.base import (
    JointChain,
    LinkShape,
    RobotModel,
    as_batch,
    limit_violation,
)
from viewplan.robots.dh import chain_link_frames
from viewplan.robots.numerical_ik import (
    DEFAULT_DLS_SETTINGS,
    DlsSettings,
    damped_least_squares,
    draw_seeds,
    numerical_ik_batch,
)
from viewplan.robots.packages import resolve_mesh_file
from viewplan.robots.redundant import RedundantGeometry, free_samples, redundant_ik
from viewplan.robots.srdf import disabled_pairs
from viewplan.robots.urdf_structure import (
    attachments,
    chain_joint,
    chain_to_tip,
    joint_limits_of,
    load_urdf,
)
from viewplan.scene.model import MAX_COORDINATE

POSITION_ONLY_ITERATIONS = 12
"""Iteration budget of the position-only solves behind :meth:`UrdfRobot.reach_deficit`
(3 equations, 6 unknowns: most runs converge or stall within it; a residual left
unconverged may be a few mm above that of a longer run)."""


def link_shapes(
    urdf: yourdfpy.URDF,
    chain_links: list[str],
    urdf_path: Path,
    package_dirs: Sequence[Path] = (),
) -> tuple[LinkShape, ...]:
    """Collision geometry of every link as :class:`LinkShape` on the chain link it
    rides with (meshes loaded), named by its own URDF link."""
    shapes = []
    for link_name, (index, link2frame) in attachments(urdf, chain_links).items():
        for collision in urdf.link_map[link_name].collisions:
            origin = np.eye(4) if collision.origin is None else np.asarray(collision.origin)
            shape2link = link2frame @ origin
            geometry = collision.geometry
            if geometry.box is not None:
                kind, size, mesh = "box", tuple(map(float, geometry.box.size)), None
            elif geometry.cylinder is not None:
                size = (float(geometry.cylinder.radius), float(geometry.cylinder.length))
                kind, mesh = "cylinder", None
            elif geometry.sphere is not None:
                kind, size, mesh = "sphere", (float(geometry.sphere.radius),), None
            elif geometry.mesh is not None:
                kind, size = "mesh", ()
                mesh = load_mesh(geometry.mesh, urdf_path, package_dirs)
            else:
                continue
            shapes.append(LinkShape(index, kind, size, shape2link, mesh, link_name))
    return tuple(shapes)


def load_mesh(mesh_geometry, urdf_path: Path, package_dirs: Sequence[Path] = ()):
    """Load a URDF ``<mesh>`` (see :mod:`viewplan.robots.packages`) and scale it."""
    filename = resolve_mesh_file(mesh_geometry.filename, urdf_path, package_dirs)
    try:
        mesh = trimesh.load(filename, force="mesh")
    except Exception as error:  # trimesh raises many types for a bad or missing file
        message = " ".join(str(error).split()) or type(error).__name__
        raise SceneError(
            f"cannot load collision mesh {mesh_geometry.filename!r}: {message}",
            file=str(urdf_path),
            field="mesh",
        ) from None
    if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
        raise SceneError(
            f"collision mesh {mesh_geometry.filename!r} has no triangles",
            file=str(urdf_path),
            field="mesh",
        )
    if not np.all(np.isfinite(mesh.vertices)):
        raise SceneError(
            f"collision mesh {mesh_geometry.filename!r} has non-finite vertices",
            file=str(urdf_path),
            field="mesh",
        )
    if mesh_geometry.scale is not None:
        mesh.apply_scale(mesh_geometry.scale)
    extent = float(np.abs(mesh.vertices).max())
    if not extent <= MAX_COORDINATE:  # also NaN from a non-finite scale
        raise SceneError(
            f"collision mesh {mesh_geometry.filename!r} has vertices {extent:.3g} m from its "
            f"origin after scaling (at most {MAX_COORDINATE:g} m)",
            file=str(urdf_path),
            field="mesh",
        )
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
    flange_link : the link the camera is mounted on (default: ``tool0`` or the arm's
        end, see :func:`~viewplan.robots.urdf_structure.default_flange`).
    package_dirs : folders searched first for ``package://`` URIs.
    srdf : an SRDF file whose ``disable_collisions`` pairs are skipped.
    rng : draws the random IK seeds and the seed of the restart generator once, so
        repeated IK calls on the same poses agree.
    n_seeds : IK seeds per pose: ``home`` plus ``n_seeds - 1`` uniform in the limits.
    ik_settings : damped-least-squares settings.
    closed_form : use closed-form IK when the arm's axes have a known shape
        (:attr:`closed_form` holds it, None for numerical IK); False forces numerical.
    n_free_samples : values of the free joint 7 a redundant closed form
        (:class:`~viewplan.robots.redundant.RedundantGeometry`) solves at: the
        reference (default ``home``) value, then the rest spread over its range.
    """

    def __init__(
        self,
        path,
        name: str | None = None,
        base2world=None,
        flange_link: str | None = None,
        package_dirs: Sequence = (),
        srdf=None,
        rng: np.random.Generator | None = None,
        n_seeds: int = 8,
        ik_settings: DlsSettings = DEFAULT_DLS_SETTINGS,
        closed_form: bool = True,
        n_free_samples: int = 24,
    ):
        path = Path(path)
        file = str(path)
        urdf = load_urdf(path)
        urdf_joints = chain_to_tip(urdf, flange_link, file)
        self.chain = [chain_joint(joint, file) for joint in urdf_joints]
        self.link_names = [urdf_joints[0].parent] + [joint.child for joint in urdf_joints]
        self.moving = [i for i, joint in enumerate(self.chain) if joint.kind != "fixed"]
        self.name = name or urdf.robot.name
        self.dof = len(self.moving)
        self.joint_names = [self.chain[i].name for i in self.moving]
        self.joint_limits = joint_limits_of(urdf_joints, file)
        self.home = np.clip(np.zeros(self.dof), self.joint_limits[:, 0], self.joint_limits[:, 1])
        self.base2world = np.eye(4) if base2world is None else np.asarray(base2world, float)
        self.n_static_links = self.moving[0] + 1
        # Rigid body of each chain frame: frames joined by fixed joints share one.
        moves = [joint.kind != "fixed" for joint in self.chain]
        self.link_bodies = np.concatenate([[0], np.cumsum(moves)]).astype(int)
        self.all_link_names = frozenset(link.name for link in urdf.robot.links)
        self.allowed_pairs: set[frozenset[str]] = set()
        if srdf is not None:
            self.allowed_pairs |= disabled_pairs(Path(srdf), set(self.all_link_names))
        self.shapes = link_shapes(urdf, self.link_names, path, [Path(p) for p in package_dirs])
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
        kinds = {"fixed": 0, "revolute": 1, "prismatic": 2}
        columns = np.full(len(self.chain), -1, dtype=np.int64)
        columns[moving] = np.arange(self.dof)
        self._joint_chain = JointChain(
            origin_rotations=np.ascontiguousarray(self._origins[:, :3, :3]),
            origin_shifts=np.ascontiguousarray(self._origins[:, :3, 3]),
            kinds=np.array([kinds[joint.kind] for joint in self.chain], dtype=np.int64),
            axes=np.stack([joint.axis for joint in self.chain]).astype(float),
            columns=columns,
        )
        # The reach spheres (sphere_deficit, wrist_deficit): centre the first moving
        # joint's origin (base frame; only fixed joints before it), radius the later
        # joint offsets up to the flange, or up to the last moving joint's origin
        # (rigid with the flange: last_in_flange).
        first, last = self.moving[0], self.moving[-1]
        self._reach_centre = np.linalg.multi_dot([np.eye(4), *self._origins[: first + 1]])[:3, 3]
        offsets = np.linalg.norm(self._origins[:, :3, 3], axis=1)
        self._reach_radius = float(offsets[first + 1 :].sum())
        self._wrist_radius = float(offsets[first + 1 : last + 1].sum())
        last2flange = np.linalg.multi_dot([np.eye(4), np.eye(4), *self._origins[last + 1 :]])
        self._last_in_flange = invert(last2flange)[:3, 3]
        self.n_free_samples = n_free_samples
        self._spread_free_joint()
        self.closed_form = self._detect_closed_form() if closed_form else None

    def _detect_closed_form(self) -> ClosedForm | RedundantGeometry | None:
        """The closed form of a 6R arm (:mod:`viewplan.robots.analytic`: UR-type or
        spherical wrist) or a 7R one (:mod:`viewplan.robots.redundant`) whose
        zero-configuration axes have that shape, else None."""
        if self.dof not in (6, 7) or self._is_prismatic.any():
            return None
        link2world, axes, points = self.joint_axes(np.zeros(self.dof))
        rotation, shift = self.world2base[:3, :3], self.world2base[:3, 3]
        flange2base = self.world2base @ link2world[0, -1]
        axes, points = axes[0] @ rotation.T, points[0] @ rotation.T + shift
        if self.dof == 7:
            return RedundantGeometry.detect(axes, points, flange2base)
        return detect_closed_form(axes, points, flange2base)

    def free_joint_samples(self, reference=None) -> np.ndarray:
        """(n_free_samples,) joint-7 values of the redundant closed form: the
        ``reference`` (default ``home``) value first, then the others spread evenly over
        the joint's search range (:meth:`search_limits`), nearest it first."""
        first = float((self.home if reference is None else np.asarray(reference, float))[-1])
        samples = self._free_spread.copy()
        samples[0] = first
        return samples

    def _spread_free_joint(self) -> None:
        """Keep :meth:`free_joint_samples`'s spread for the current limits and home."""
        low, high = self.search_limits()[-1]
        self._free_spread = free_samples(self.home[-1], low, high, self.n_free_samples)

    def closed_form_branches(
        self, flange2world: np.ndarray, reference=None
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every closed-form branch of (n, 4, 4) flange poses, joint limits ignored:
        (n, m, dof) joints, (n, m) reachable, (n, m) gap (m); m = 8, or 8 per sample of
        the free joint (:meth:`free_joint_samples`). ``reference`` (default ``home``)
        gives the angles left free at singularities."""
        geometry = cast(ClosedForm | RedundantGeometry, self.closed_form)
        reference = self.home if reference is None else np.asarray(reference, float)
        flange2base = self.world2base @ flange2world
        if isinstance(geometry, RedundantGeometry):
            free = self.free_joint_samples(reference)
            return redundant_ik(geometry, flange2base, free, reference)
        return closed_form_ik(geometry, flange2base, reference)

    @property
    def prismatic(self) -> np.ndarray:
        return self._is_prismatic

    def joint_chain(self) -> JointChain:
        """The chain as arrays: numerical IK runs compiled
        (:func:`~viewplan.robots.numerical_ik.compiled_least_squares`)."""
        return self._joint_chain

    def allow_touching(self, pairs: Iterable[tuple[str, str]]) -> None:
        """Skip the self-collision check of these URDF link-name pairs.

        Raises ViewplanValueError naming a link the URDF does not have.
        """
        for pair in pairs:
            unknown = [name for name in pair if name not in self.all_link_names]
            if unknown:
                raise ViewplanValueError(
                    f"robot {self.name!r} has no link {unknown[0]!r}; links: "
                    + ", ".join(sorted(self.all_link_names))
                )
            self.allowed_pairs.add(frozenset(pair))

    def touching_allowed(self, first: LinkShape, second: LinkShape) -> bool:
        """Shapes on one rigid body or on bodies one moving joint apart, and pairs
        of an SRDF / :meth:`allow_touching`, are never checked against each other."""
        gap = abs(self.link_bodies[first.link] - self.link_bodies[second.link])
        names = frozenset((first.link_name, second.link_name))
        return gap <= 1 or names in self.allowed_pairs

    def set_limits_and_home(self, joint_limits=None, home=None) -> None:
        """As :meth:`RobotModel.set_limits_and_home`; the IK seeds are redrawn with the
        same random numbers mapped into the new limits, and seed 0 is the new home."""
        old_low, old_span = self.joint_limits[:, 0], np.ptp(self.joint_limits, axis=1)
        unit_seeds = (self.ik_seeds - old_low) / old_span
        super().set_limits_and_home(joint_limits, home)
        self.ik_seeds = self.joint_limits[:, 0] + unit_seeds * np.ptp(self.joint_limits, axis=1)
        self.ik_seeds[0] = self.home
        self._spread_free_joint()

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
        """Closed-form IK (:meth:`closed_form_branches`) if :attr:`closed_form`, else
        numerical IK from ``ik_seeds`` (``reference`` (dof,) replaces the home seed).

        ``reference`` (default ``home``) gives the closed form its free angles at
        singularities and its first joint-7 sample; the redundant form returns, of
        each of its 8 branches, the joint-7 sample nearest ``home`` within the
        limits. Numerically, poses beyond the reach sphere (:meth:`wrist_deficit` > 0)
        are not attempted.

        Returns (n, m, dof) solutions and (n, m) valid (m = 8 or ``n_seeds``),
        nearest ``home`` first; see :meth:`RobotModel.ik_batch`.
        """
        flange2world, _ = as_batch(flange2world, 2)
        if self.closed_form is not None:
            joints, reachable, _ = self.closed_form_branches(flange2world, reference)
            families = 8 if isinstance(self.closed_form, RedundantGeometry) else 0
            return settle_branches(joints, reachable, self.joint_limits, self.home, families)
        seeds = self.ik_seeds
        if reference is not None:
            seeds = np.concatenate([np.asarray(reference, float)[None], seeds[1:]])
        restarts = np.random.default_rng(self.restart_seed)  # same pose, same answer
        solutions = np.full((len(flange2world), len(seeds), self.dof), np.nan)
        valid = np.zeros(solutions.shape[:2], dtype=bool)
        in_reach = self.wrist_deficit(flange2world) == 0.0  # skip hopeless poses
        if in_reach.any():
            solutions[in_reach], valid[in_reach] = numerical_ik_batch(
                self, flange2world[in_reach], seeds, self.ik_settings, restarts
            )
        return solutions, valid

    def reach_deficit(self, flange2world) -> np.ndarray:
        """Distance (m) the pose stays out of reach, joint limits ignored.

        With the closed form (:attr:`closed_form`): the least, over the 8 branches, of
        how far (m) the wrist point misses the shoulder equation plus how far the
        axis-4 point (UR-type) or wrist centre (spherical wrist) lies outside the
        elbow's annulus (0 iff some branch reaches); for the redundant form, the
        least over the branches at every joint-7 sample of the elbow's distance gap,
        or where there is none the wrist turns' (0 iff a branch reaches at one of
        the samples).
        Else, orientation ignored, the larger of two estimates: how far the flange
        is beyond a sphere that bounds the reachable set (:meth:`sphere_deficit`, a
        lower bound), and the smallest position residual that position-only damped
        least squares from the IK seeds reaches (within the joint limits: a
        numerical search cannot ignore them; an upper bound on the distance if it
        found the best local minimum).
        0 when the position-only search converges.
        """
        flange2world, _ = as_batch(flange2world, 2)
        if len(flange2world) == 0:
            return np.zeros(0)
        if self.closed_form is not None:
            return self.closed_form_branches(flange2world)[2].min(axis=1)
        return np.maximum(self.sphere_deficit(flange2world), self.position_residual(flange2world))

    def limit_excess(self, flange2world) -> np.ndarray:
        """See :meth:`RobotModel.limit_excess`: with the closed form, the least summed
        limit violation over the branches that reach the pose. Numerically, the least
        over the solutions that damped least squares finds from the IK seeds with the
        limits lifted (revolute joints within half a turn of ``home``, prismatic ones
        free): an upper bound on the least violation, ``inf`` where no run converged."""
        flange2world, _ = as_batch(flange2world, 2)
        if self.closed_form is not None:
            joints, reachable, _ = self.closed_form_branches(flange2world)
            excess = np.where(reachable, limit_violation(joints, self.joint_limits), np.inf)
            return excess.min(axis=1)
        n, n_seeds = len(flange2world), len(self.ik_seeds)
        lifted = np.column_stack([self.home - np.pi, self.home + np.pi])
        lifted[self._is_prismatic] = [-np.inf, np.inf]
        joints, converged, _ = damped_least_squares(
            self,
            np.repeat(flange2world, n_seeds, axis=0),
            np.tile(self.ik_seeds, (n, 1)),
            replace(self.ik_settings, first_solution_only=False),
            None,
            np.arange(n * n_seeds) // n_seeds,
            lifted,
        )
        revolute, limits = ~self._is_prismatic, self.joint_limits
        excess = limit_violation(joints[:, revolute], limits[revolute])
        sliding = joints[:, self._is_prismatic]
        low, high = limits[self._is_prismatic, 0], limits[self._is_prismatic, 1]
        excess += (np.maximum(low - sliding, 0.0) + np.maximum(sliding - high, 0.0)).sum(axis=1)
        return np.where(converged, excess, np.inf).reshape(n, n_seeds).min(axis=1)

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
        _, converged, residual = damped_least_squares(
            self,
            np.repeat(flange2world, n_seeds, axis=0),
            np.tile(self.ik_seeds, (n, 1)),
            settings,
            None,
            np.arange(n * n_seeds) // n_seeds,
        )
        return np.where(converged, 0.0, residual).reshape(n, n_seeds).min(axis=1)

    def sphere_deficit(self, flange2world) -> np.ndarray:
        """Distance (m) of the flange beyond a sphere that bounds the reachable set.

        The sphere is centred on the first moving joint's origin (fixed in the base)
        with radius the sum of the later joint offsets (plus prismatic travel), so
        0 for every reachable pose; poses inside the sphere may still be unreachable.
        """
        flange2world, _ = as_batch(flange2world, 2)
        return self._beyond(flange2world[:, :3, 3], self._reach_radius)

    def wrist_deficit(self, flange2world) -> np.ndarray:
        """Distance (m) the last moving joint's origin lies beyond the sphere it can
        reach (as :meth:`sphere_deficit`, radius the joint offsets up to it).

        That origin is rigid with the flange (the joint turns about it or slides its
        child, the flange's frame), so a pose whose origin lies outside is unreachable
        in position and orientation; tighter than :meth:`sphere_deficit` by the offsets
        after the last moving joint (Panda: 0.107 m), but not a bound on the flange
        position alone.
        """
        flange2world, _ = as_batch(flange2world, 2)
        origin = flange2world[:, :3, :3] @ self._last_in_flange + flange2world[:, :3, 3]
        return self._beyond(origin, self._wrist_radius)

    def _beyond(self, points: np.ndarray, radius: float) -> np.ndarray:
        """(n,) distance (m) of (n, 3) world points beyond ``radius`` plus the prismatic
        travel from the first moving joint's origin."""
        centre = self.base2world[:3, :3] @ self._reach_centre + self.base2world[:3, 3]
        travel = np.abs(self.joint_limits[self._is_prismatic]).max(axis=1, initial=0.0).sum()
        distance = np.linalg.norm(points - centre, axis=1)
        return np.maximum(distance - radius - travel, 0.0)
