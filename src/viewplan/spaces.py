"""Search spaces: a box of parameters <-> candidate camera placements.

A driver minimises over a box; a :class:`SearchSpace` says what a point of that box
means. Three spaces are registered by name (``viewplan.spaces.space_names()``):

``upright`` (3D, the paper's space)
    camera position ``(x, y, z)`` in world metres; the camera looks at the task's aim
    point (``task.aim``, default the centre of its hull) with world +z "up" in the
    image, except within 30 degrees of the vertical, where the image x axis turns
    toward the task's long side (:func:`viewplan.geometry.transforms.level_up`), so a
    top-down view has the same, useful roll every time.
    A Cartesian box was chosen over spherical (azimuth, elevation, distance) about the
    task by measurement: on the demo (150 evaluations, seeds 0-4) the probabilistic
    search's median final badness was 1.78 in the Cartesian box against 4.40 in a
    spherical box (azimuth +-pi, elevation 0..pi/2, distance 0.5 near..1.25 far), and
    Nelder-Mead's 1.76 against 3.29. The box maps straight onto the arm's reach and the
    workspace planes, and has no azimuth seam or pole for the drivers to trip over.
``pose`` (6D)
    position ``(x, y, z)`` as in ``upright`` plus a rotation vector ``(rx, ry, rz)``
    (radians, camera frame) applied to the look-at orientation:
    ``cam2world = look_at(...) @ rot(r)``, each component within ``+-max_rotation``.
``joints`` (dof-D)
    the camera robot's joint values (radians or metres) inside its joint limits; the
    evaluator gets the joints and runs forward kinematics itself.

The pose and joints spaces are searched in stages by default (:mod:`viewplan.staging`):
the upright space first (:meth:`SearchSpace.staged_from`), then locally from its best
views lifted into the space (:meth:`SearchSpace.lift`).

The position box is the intersection of (a) a cube around the task origin whose
half-size is the task's far viewing distance times ``distance_margin``, (b) the box
around the camera arm's base enclosing every camera position its joints can give
(estimated from a fixed sample of joint vectors), and (c) the workspace planes whose
normal is a coordinate axis. ``bounds=`` overrides the box.

Options (keyword arguments after ``scene, robot``; :meth:`SearchSpace.option_names`):
``bounds`` for every space, ``distance_margin`` (default 1.25) for ``upright`` and
``pose``, ``max_rotation`` (rad, default 0.35) for ``pose``. A scene file's ``search``
section can set them (see :func:`viewplan.planner.resolve_search`).
"""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np

from viewplan.errors import SceneError, ViewplanValueError
from viewplan.geometry.transforms import MIN_LOOK_DISTANCE, level_up, look_at
from viewplan.optimize.api import check_positive
from viewplan.registry import Registry

_SPACES: Registry[type[SearchSpace]] = Registry("search space")

#: Joint vectors sampled to estimate where the camera can get to.
REACH_SAMPLES = 4096


def register_space(name: str) -> Callable[[type[SearchSpace]], type[SearchSpace]]:
    """Class decorator adding a search space to the registry; refuses name collisions."""
    return _SPACES.register(name)


def space_names() -> list[str]:
    """Registered search space names, sorted."""
    return _SPACES.names()


def make_space(name: str, scene, robot, **options) -> SearchSpace:
    """Build the search space ``name`` for ``scene`` whose camera is carried by ``robot``.

    Parameters
    ----------
    name : a name from :func:`space_names`.
    scene : the :class:`viewplan.scene.model.Scene`.
    robot : the camera robot's ``RobotModel``.
    options : space options, e.g. ``bounds`` (d, 2) to override the derived box.
    """
    return get_space(name)(scene, robot, **options)


def get_space(name: str) -> type[SearchSpace]:
    """The search space class registered as ``name``; ViewplanValueError if unknown."""
    return _SPACES.get(name)


class SearchSpace:
    """A box of parameters and the map from a point of it to a candidate placement.

    Attributes
    ----------
    bounds : (d, 2) float, (low, high) per parameter.
    names : d parameter names, e.g. ``("x", "y", "z")``.
    """

    name: ClassVar[str] = "?"
    names: tuple[str, ...] = ()
    poses: ClassVar[bool] = False
    """Whether points map to camera poses (:meth:`to_cam2world`, vectorised over
    points); else :meth:`to_candidate` gives joints."""

    def __init__(self, scene, robot, *, bounds=None):
        self.scene = scene
        self.robot = robot
        box = self._default_bounds() if bounds is None else np.asarray(bounds, dtype=float)
        if box.shape != (len(self.names), 2):
            raise ViewplanValueError(
                f"{self.name} space: bounds must have shape ({len(self.names)}, 2), got {box.shape}"
            )
        if not np.all(np.isfinite(box)) or np.any(box[:, 1] <= box[:, 0]):
            raise ViewplanValueError(f"{self.name} space: every bound needs finite low < high")
        self.bounds = box

    @property
    def dim(self) -> int:
        return len(self.names)

    @classmethod
    def parameter_names(cls, robot) -> tuple[str, ...]:
        """Names of the d parameters the space has for a camera robot ``robot``."""
        return cls.names

    @classmethod
    def option_names(cls) -> tuple[str, ...]:
        """Keyword options the space takes besides ``bounds``, e.g. ``distance_margin``."""
        parameters = inspect.signature(cls.__init__).parameters.values()
        return tuple(p.name for p in parameters if p.kind is p.KEYWORD_ONLY and p.name != "bounds")

    def _default_bounds(self) -> np.ndarray:
        raise NotImplementedError

    def to_candidate(self, params) -> dict[str, np.ndarray]:
        """Keyword arguments for ``Evaluator.evaluate``: ``cam2world`` or ``joints``."""
        raise NotImplementedError

    def to_cam2world(self, params) -> np.ndarray:
        """cam2world (n, 4, 4) for params (n, d); only for spaces of camera poses."""
        raise NotImplementedError(f"the {self.name} space does not map params to poses")

    def staged_from(self) -> tuple[str, dict[str, Any]] | None:
        """Name and options of the space whose best views start a staged search of this
        one (:mod:`viewplan.staging`), or None: searched in one stage."""
        return None

    def lift(self, source: SearchSpace, params) -> list[np.ndarray]:
        """For each point of ``params`` (k, d0) of the space ``source``
        (:meth:`staged_from`), the points (m, d) of this box giving its camera pose
        (m may be 0)."""
        raise NotImplementedError(f"the {self.name} space is not searched in stages")

    def embed(self, source: SearchSpace, params) -> np.ndarray:
        """(k, d) the one point of this space that is each point of ``params`` (k, d0) of
        ``source``, the same candidate; NaN rows where there is none (a joint space has
        no single joint vector for a pose)."""
        return np.full((len(np.atleast_2d(params)), self.dim), np.nan)


def task_origin(scene) -> np.ndarray:
    """(3,) world position of the task frame origin (metres): where cameras aim."""
    return scene.task.frame.matrix()[:3, 3].copy()


def camera_reach_box(scene, robot, *, samples: int = REACH_SAMPLES) -> np.ndarray:
    """(3, 2) world box enclosing every camera position the camera robot can give.

    Estimated from ``samples`` joint vectors drawn uniformly in the joint limits
    (fixed seed, so the box is reproducible), grown by 5 % of its reach radius to
    cover the extremes the sample misses.
    """
    rng = np.random.default_rng(0)
    limits = finite_joint_limits(robot)
    joints = rng.uniform(limits[:, 0], limits[:, 1], size=(samples, len(limits)))
    cam2flange = scene.camera.camera_to_flange.matrix()
    flange2world = robot.flange2world(joints)
    cam_xyz = flange2world[:, :3, :3] @ cam2flange[:3, 3] + flange2world[:, :3, 3]
    base_xyz = robot.base2world[:3, 3]
    radius = float(np.max(np.linalg.norm(cam_xyz - base_xyz, axis=1)))
    low, high = cam_xyz.min(axis=0), cam_xyz.max(axis=0)
    return np.stack([low - 0.05 * radius, high + 0.05 * radius], axis=1)


def finite_joint_limits(robot) -> np.ndarray:
    """(dof, 2) joint ranges searched: each revolute joint one turn centred on home
    within its limits (:meth:`~viewplan.robots.base.RobotModel.search_limits`)."""
    return robot.search_limits()


def position_box(scene, robot, *, distance_margin: float = 1.25) -> np.ndarray:
    """(3, 2) world box of camera positions worth searching (see module docstring)."""
    from viewplan.scene.presets import view_preference

    far = view_preference(scene.task).distance[1] * distance_margin
    centre = task_origin(scene)
    box = np.stack([centre - far, centre + far], axis=1)
    reach = camera_reach_box(scene, robot)
    box[:, 0] = np.maximum(box[:, 0], reach[:, 0])
    box[:, 1] = np.minimum(box[:, 1], reach[:, 1])
    for plane in scene.workspace:
        normal = np.asarray(plane.normal, dtype=float)  # any length: n . p >= offset
        axis = int(np.argmax(np.abs(normal)))
        if abs(normal[axis]) < (1.0 - 1e-9) * np.linalg.norm(normal):
            continue  # oblique planes are left to the evaluator's workspace test
        bound = plane.offset / normal[axis]
        if normal[axis] > 0:
            box[axis, 0] = max(box[axis, 0], bound)
        else:
            box[axis, 1] = min(box[axis, 1], bound)
    if np.any(box[:, 1] <= box[:, 0]):
        raise SceneError(
            f"camera robot {scene.camera.robot!r} cannot bring the camera within "
            f"{far:.2f} m of the task inside the workspace planes",
            file=None if scene.source is None else str(scene.source),
            field="camera.robot",
        )
    return box


@register_space("upright")
class UprightSpace(SearchSpace):
    """Camera position (x, y, z) in metres, aimed at the task's aim point; image up =
    world z, or u along the task's long side near the vertical."""

    names: tuple[str, ...] = ("x", "y", "z")
    poses = True

    def __init__(self, scene, robot, *, bounds=None, distance_margin: float = 1.25):
        self.distance_margin = check_positive("distance_margin", distance_margin)
        super().__init__(scene, robot, bounds=bounds)
        from viewplan.scene.presets import task_aim_point, task_long_axis

        self.target = task_aim_point(scene.task, scene)
        self.long_axis, _ = task_long_axis(scene.task, scene)

    def _default_bounds(self) -> np.ndarray:
        return position_box(self.scene, self.robot, distance_margin=self.distance_margin)

    def to_cam2world(self, params) -> np.ndarray:
        """(n, 4, 4) cam2world of positions ``params`` (n, 3). The default box is
        centred on the task origin, where the look-at direction is undefined: a
        position there keeps its place and looks straight down (world -z), so it is
        scored as what it is, a camera inside the task."""
        eye = np.atleast_2d(np.asarray(params, dtype=float))[:, :3]
        target = np.array(np.broadcast_to(self.target, eye.shape))
        at_target = ~(np.linalg.norm(target - eye, axis=1) >= MIN_LOOK_DISTANCE)
        target[at_target] = eye[at_target] - [0.0, 0.0, 1.0]
        return look_at(eye, target, up=level_up(target - eye, self.long_axis))

    def to_candidate(self, params) -> dict[str, np.ndarray]:
        return {"cam2world": self.to_cam2world(params)[0]}


@register_space("pose")
class PoseSpace(UprightSpace):
    """Camera position (x, y, z) plus a small rotation offset from the look-at orientation.

    The offset is a rotation vector (rx, ry, rz) in radians in the camera frame,
    ``cam2world = look_at(...) @ rot(r)``, each component within +-``max_rotation``.
    """

    names = ("x", "y", "z", "rx", "ry", "rz")

    def __init__(
        self,
        scene,
        robot,
        *,
        bounds=None,
        distance_margin: float = 1.25,
        max_rotation: float = 0.35,
    ):
        self.max_rotation = check_positive("max_rotation", max_rotation)
        super().__init__(scene, robot, bounds=bounds, distance_margin=distance_margin)

    def staged_from(self) -> tuple[str, dict[str, Any]] | None:
        """The upright space over this box's positions."""
        return "upright", {"bounds": self.bounds[:3], "distance_margin": self.distance_margin}

    def _default_bounds(self) -> np.ndarray:
        rotation = np.tile([-self.max_rotation, self.max_rotation], (3, 1))
        return np.vstack([super()._default_bounds(), rotation])

    def embed(self, source: SearchSpace, params) -> np.ndarray:
        """Upright positions (k, 3) as poses with rotation offset 0 (the same cam2world);
        NaN rows when the box's rotation range leaves out 0 or the position is outside."""
        eye = np.atleast_2d(np.asarray(params, dtype=float))[:, :3]
        points = np.hstack([eye, np.zeros((len(eye), 3))])
        inside = np.all((points >= self.bounds[:, 0]) & (points <= self.bounds[:, 1]), axis=1)
        points[~inside] = np.nan
        return points

    def lift(self, source: SearchSpace, params) -> list[np.ndarray]:
        return [
            row[None] if np.isfinite(row).all() else row[:0] for row in self.embed(source, params)
        ]

    def to_cam2world(self, params) -> np.ndarray:
        params = np.atleast_2d(np.asarray(params, dtype=float))
        cam2world = super().to_cam2world(params[:, :3])
        from scipy.spatial.transform import Rotation  # scipy.spatial: ~0.4 s to import

        offset = Rotation.from_rotvec(params[:, 3:6]).as_matrix()
        cam2world[:, :3, :3] = cam2world[:, :3, :3] @ offset
        return cam2world


@register_space("joints")
class JointSpace(SearchSpace):
    """The camera robot's joint vector inside its joint limits (one turn at most)."""

    def __init__(self, scene, robot, *, bounds=None):
        self.names = self.parameter_names(robot)
        super().__init__(scene, robot, bounds=bounds)

    @classmethod
    def parameter_names(cls, robot) -> tuple[str, ...]:
        return tuple(f"q{i + 1}" for i in range(robot.dof))

    def staged_from(self) -> tuple[str, dict[str, Any]] | None:
        """The upright space with its default box."""
        return "upright", {}

    def _default_bounds(self) -> np.ndarray:
        return finite_joint_limits(self.robot)

    def lift(self, source: SearchSpace, params) -> list[np.ndarray]:
        """Every IK branch (m, dof) inside the box reaching the camera pose of each
        point of ``params`` (k, d0) of the pose space ``source``, nearest home first."""
        cam2world = source.to_cam2world(params)
        flange2cam = np.linalg.inv(self.scene.camera.camera_to_flange.matrix())
        solutions, valid = self.robot.ik_batch(cam2world @ flange2cam)
        inside = np.all((solutions >= self.bounds[:, 0]) & (solutions <= self.bounds[:, 1]), axis=2)
        return [branches[ok] for branches, ok in zip(solutions, valid & inside, strict=True)]

    def to_candidate(self, params) -> dict[str, np.ndarray]:
        return {"joints": np.asarray(params, dtype=float).reshape(-1)[: self.dim].copy()}


@register_space("mount")
class MountSpace(SearchSpace):
    """A fixed camera's place in its mounting region, aimed at the task with pan/tilt.

    Parameters, in order: the place in the region (``box``: x, y, z in metres;
    ``rectangles``: s, t in [0, 1] along the rectangle's edges, after an index
    ``i`` in [0, n) when there are n > 1 rectangles; ``brackets``: the index ``i`` in
    [0, n)); then ``pan`` and ``tilt`` (rad, each within +-``max_turn``): the
    look-at orientation toward the task's aim point (world +z up in the image) turned about
    the camera's y axis by pan, then about its x axis by tilt.
    """

    poses = True

    def __init__(self, scene, robot, *, bounds=None, max_turn: float = 0.35):
        from viewplan.fixed_mount import MountRegion

        if scene.camera.mount is None:
            raise ViewplanValueError("the mount space needs a camera with a mount (no robot)")
        self.max_turn = check_positive("max_turn", max_turn)
        self.region = MountRegion(scene.camera.mount)
        self.names = self._names(self.region)
        super().__init__(scene, robot, bounds=bounds)
        from viewplan.scene.presets import task_aim_point

        self.target = task_aim_point(scene.task, scene)

    @staticmethod
    def _names(region) -> tuple[str, ...]:
        if region.kind == "box":
            place: tuple[str, ...] = ("x", "y", "z")
        elif region.kind == "rectangles":
            place = ("i", "s", "t") if len(region.origins) > 1 else ("s", "t")
        else:
            place = ("i",)
        return (*place, "pan", "tilt")

    @classmethod
    def parameter_names(cls, robot) -> tuple[str, ...]:
        return cls._names(robot.region)

    def _default_bounds(self) -> np.ndarray:
        region, rows = self.region, []
        if region.kind == "box":
            rows += list(zip(region.low, region.high, strict=True))
        else:
            count = len(region.origins) if region.kind == "rectangles" else len(region.points)
            if region.kind == "brackets" or count > 1:
                rows.append((0.0, float(count)))
            if region.kind == "rectangles":
                rows += [(0.0, 1.0), (0.0, 1.0)]
        rows += [(-self.max_turn, self.max_turn)] * 2
        return np.array(rows, dtype=float)

    def positions(self, params) -> np.ndarray:
        """(n, 3) camera centres (m, world) of params (n, d)."""
        params = np.atleast_2d(np.asarray(params, dtype=float))
        region = self.region
        if region.kind == "box":
            return params[:, :3].copy()
        if region.kind == "brackets":
            index = np.clip(np.floor(params[:, 0]).astype(int), 0, len(region.points) - 1)
            return region.points[index]
        many = len(region.origins) > 1
        index = np.clip(np.floor(params[:, 0]).astype(int), 0, len(region.origins) - 1)
        index = index if many else np.zeros(len(params), dtype=int)
        st = params[:, 1:3] if many else params[:, 0:2]
        return region.origins[index] + np.einsum("nk,nkj->nj", st, region.edges[index])

    def to_cam2world(self, params) -> np.ndarray:
        """(n, 4, 4) cam2world of params (n, d); see the class docstring."""
        params = np.atleast_2d(np.asarray(params, dtype=float))
        eye = self.positions(params)
        target = np.array(np.broadcast_to(self.target, eye.shape))
        at_target = ~(np.linalg.norm(target - eye, axis=1) >= MIN_LOOK_DISTANCE)
        target[at_target] = eye[at_target] - [0.0, 0.0, 1.0]
        cam2world = look_at(eye, target)
        pan, tilt = params[:, -2], params[:, -1]
        from scipy.spatial.transform import Rotation

        turn = Rotation.from_euler("YX", np.stack([pan, tilt], axis=1)).as_matrix()
        cam2world[:, :3, :3] = cam2world[:, :3, :3] @ turn
        return cam2world

    def to_candidate(self, params) -> dict[str, np.ndarray]:
        return {"cam2world": self.to_cam2world(params)[0]}
