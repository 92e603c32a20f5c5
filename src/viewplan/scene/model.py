"""The validated scene model (pydantic). Units: metres, radians, pixels; world z up.

A scene file is YAML mapping onto :class:`Scene`; load it with
:func:`viewplan.scene.io.load_scene`, which turns every validation failure into one
:class:`~viewplan.errors.SceneError` line naming the file and the dotted field path.
Unknown keys are errors (``extra="forbid"``); every number must be finite.

Poses are ``{xyz: [x, y, z], rpy: [roll, pitch, yaw]}`` or ``{matrix: 4x4}``; both give
``.matrix()`` -> (4, 4) child-to-parent transform (``a2b`` maps a-coordinates to
b-coordinates, see :mod:`viewplan.geometry.transforms`). So ``Robot.base`` is
``base2world``, ``Obstacle.pose`` is ``obstacle2world``, ``Task.frame`` is ``task2world``
and ``Camera.camera_to_flange`` is the camera frame expressed in the flange frame,
``cam2flange``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Literal

import numpy as np
from pydantic import (
    AfterValidator,
    BaseModel,
    BeforeValidator,
    ConfigDict,
    Field,
    PrivateAttr,
    model_validator,
)

from viewplan.errors import ViewplanValueError
from viewplan.evaluation.registry import check_test_name
from viewplan.geometry.transforms import make_transform, rpy_to_matrix
from viewplan.robots.models import ROBOT_MODELS

#: Built-in robot model names (the registry :data:`viewplan.robots.models.ROBOT_MODELS`).
BUILTIN_ROBOTS: tuple[str, ...] = tuple(ROBOT_MODELS.names())

#: Tolerance on ``R R^T = I`` for a user-given 4x4 matrix (typed-in values such as
#: 0.7071 are accepted; :meth:`Pose.matrix` returns the nearest exact rotation).
ROTATION_TOLERANCE = 1.0e-4


class FieldError(ValueError):
    """A validation failure pinned to ``field``, a dotted path below the model that
    raises it (``"joints.2"``, ``"robots.1.name"``). :mod:`viewplan.scene.io` joins it
    to the model's own location to name the exact field."""

    def __init__(self, field: str, message: str):
        super().__init__(message)
        self.field = field


# --- value types -----------------------------------------------------------------------


def _as_list(value):
    """Let numpy arrays stand in for lists (scenes built in Python)."""
    return value.tolist() if isinstance(value, np.ndarray) else value


def _length(n: int, what: str):
    """Before-validator: a list must have exactly ``n`` items, described as ``what``."""

    def check(value):
        value = _as_list(value)
        if isinstance(value, (list, tuple)) and len(value) != n:
            raise ValueError(f"expected {what}, got {len(value)} value(s)")
        return value

    return BeforeValidator(check)


def _ordered(strict: bool):
    """After-validator: a ``(low, high)`` pair with low < high (strict) or low <= high."""

    def check(pair):
        low, high = pair
        if low > high or (strict and low == high):
            relation = "<" if strict else "<="
            raise ValueError(f"needs low {relation} high, got [{low}, {high}]")
        return pair

    return AfterValidator(check)


def _nonzero(vector):
    if math.hypot(*vector) < 1e-12:
        raise ValueError("must be a nonzero vector")
    return vector


def _matrix_shape(value):
    value = _as_list(value)
    if isinstance(value, (list, tuple)):
        rows = [len(row) if isinstance(row, (list, tuple)) else 1 for row in value]
        if rows != [4, 4, 4, 4]:
            raise ValueError(f"expected a 4x4 matrix (4 rows of 4 numbers), got rows {rows}")
    return value


#: Largest magnitude of any number in a scene: larger values (1e308, say) overflow the
#: geometry libraries (fcl, Qhull, GEOS) instead of meaning anything.
MAX_MAGNITUDE = 1.0e6
#: Coordinates, sizes and bounds (m; rad for angles and joint values) lie within
#: +-MAX_COORDINATE: 10 km is far beyond any workcell.
MAX_COORDINATE = 1.0e4
#: Smallest size of a solid (box edge, radius, length, task thickness), m: 1 um,
#: below which collision and hull computations lose their precision.
MIN_SIZE = 1.0e-6
#: Longest name (scene, robot, obstacle, task ...), characters.
MAX_NAME_LENGTH = 200

Real = Annotated[
    float, Field(strict=True, allow_inf_nan=False, ge=-MAX_MAGNITUDE, le=MAX_MAGNITUDE)
]
"""A finite number within +-MAX_MAGNITUDE (ints accepted; strings, booleans, NaN and
inf rejected)."""
Coordinate = Annotated[Real, Field(ge=-MAX_COORDINATE, le=MAX_COORDINATE)]
"""A coordinate (m) or angle (rad) within +-MAX_COORDINATE."""
Size = Annotated[Real, Field(ge=MIN_SIZE, le=MAX_COORDINATE)]
"""A size of a solid (m) in [MIN_SIZE, MAX_COORDINATE]."""
Positive = Annotated[Real, Field(gt=0.0)]
NonNegative = Annotated[Real, Field(ge=0.0)]
Fraction = Annotated[Real, Field(ge=0.0, le=1.0)]
Reals = Annotated[tuple[Real, ...], BeforeValidator(_as_list)]
Vec3 = Annotated[tuple[Coordinate, Coordinate, Coordinate], _length(3, "[x, y, z] (3 numbers)")]
Direction = Annotated[Vec3, AfterValidator(_nonzero)]
Size3 = Annotated[tuple[Size, Size, Size], _length(3, "[x, y, z] sizes (3 numbers)")]
Row4 = tuple[Coordinate, Coordinate, Coordinate, Coordinate]
Matrix4 = Annotated[tuple[Row4, Row4, Row4, Row4], BeforeValidator(_matrix_shape)]
Interval = Annotated[
    tuple[Coordinate, Coordinate], _length(2, "[low, high] (2 numbers)"), _ordered(strict=True)
]
DistanceRange = Annotated[
    tuple[Positive, Positive], _length(2, "[near, far] (2 numbers)"), _ordered(strict=True)
]
FillRange = Annotated[
    tuple[Fraction, Fraction], _length(2, "[low, high] (2 numbers)"), _ordered(strict=False)
]
Angle = Annotated[Real, Field(gt=0.0, le=math.pi)]
#: Largest image side, pixels.
MAX_IMAGE_SIDE = 20_000
Pixels = Annotated[int, Field(gt=0, le=MAX_IMAGE_SIDE)]
Name = Annotated[str, Field(min_length=1, max_length=MAX_NAME_LENGTH)]


class Model(BaseModel):
    """Base of every scene model: frozen, unknown keys forbidden."""

    model_config = ConfigDict(extra="forbid", frozen=True)


# --- poses -----------------------------------------------------------------------------


class Pose(Model):
    """A rigid transform child->parent: translation ``xyz`` (m) and ``rpy`` (rad,
    R = Rz(yaw) Ry(pitch) Rx(roll)), or a full 4x4 ``matrix`` (not both)."""

    xyz: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 = (0.0, 0.0, 0.0)
    matrix_: Matrix4 | None = Field(default=None, alias="matrix")

    @model_validator(mode="after")
    def _check_matrix(self) -> Pose:
        if self.matrix_ is None:
            return self
        if self.model_fields_set & {"xyz", "rpy"}:
            raise ValueError("give either matrix or xyz/rpy, not both")
        m = np.asarray(self.matrix_, dtype=float)
        rot = m[:3, :3]
        if (
            not np.allclose(rot @ rot.T, np.eye(3), atol=ROTATION_TOLERANCE)
            or np.linalg.det(rot) < 0
        ):
            raise FieldError("matrix", "upper-left 3x3 block is not a rotation matrix")
        if not np.allclose(m[3], [0.0, 0.0, 0.0, 1.0]):
            raise FieldError("matrix", "last row must be [0, 0, 0, 1]")
        return self

    def matrix(self) -> np.ndarray:
        """(4, 4) float child->parent transform; a given matrix's rotation block is
        projected onto the nearest exact rotation."""
        if self.matrix_ is None:
            return make_transform(rpy_to_matrix(self.rpy), self.xyz)
        m = np.asarray(self.matrix_, dtype=float)
        u, _, vt = np.linalg.svd(m[:3, :3])
        return make_transform(u @ vt, m[:3, 3])


# --- camera ----------------------------------------------------------------------------


class Intrinsics(Model):
    """Pinhole intrinsics (pixels): focal lengths ``fx``, ``fy`` and principal point
    ``cx``, ``cy`` (must lie inside the image)."""

    fx: Positive
    fy: Positive
    cx: Real
    cy: Real


class Lens(Model):
    """Thin-lens model: ``focal_length`` (m), ``f_number`` (dimensionless),
    ``focus_distance`` (m, > focal length), acceptable ``circle_of_confusion`` on the
    sensor (m)."""

    focal_length: Positive = 0.008
    f_number: Positive = 4.0
    focus_distance: Positive = 0.8
    circle_of_confusion: Positive = 1.0e-5

    @model_validator(mode="after")
    def _focus_beyond_focal_length(self) -> Lens:
        if self.focus_distance <= self.focal_length:
            raise FieldError(
                "focus_distance",
                f"focus distance {self.focus_distance} m must exceed the focal length "
                f"{self.focal_length} m",
            )
        return self


class MountBox(Model):
    """A box of camera positions: ``center`` (m, world) and edge lengths ``size`` (m,
    along the world axes)."""

    center: Vec3
    size: Size3


class MountRectangle(Model):
    """A flat patch of a wall or ceiling: the camera centre is ``origin + s u + t v``
    (m, world) for s, t in [0, 1]; ``u`` and ``v`` are its two edges (not parallel)."""

    origin: Vec3
    u: Direction
    v: Direction

    @model_validator(mode="after")
    def _not_parallel(self) -> MountRectangle:
        if np.linalg.norm(np.cross(self.u, self.v)) < 1e-9 * math.hypot(*self.u) * math.hypot(
            *self.v
        ):
            raise FieldError("v", "edges u and v are parallel: the rectangle has no area")
        return self


class Bracket(Model):
    """A candidate bracket a fixed camera can be bolted to: its ``name`` and the camera
    centre ``xyz`` (m, world); the orientation is searched."""

    name: Name
    xyz: Vec3


class Mount(Model):
    """Where a fixed camera (no robot) may be placed: exactly one of ``box`` (anywhere
    inside), ``rectangles`` (wall or ceiling patches) or ``brackets`` (a list of
    candidate positions). The orientation is searched in every case."""

    box: MountBox | None = None
    rectangles: Annotated[tuple[MountRectangle, ...], Field(min_length=1)] | None = None
    brackets: Annotated[tuple[Bracket, ...], Field(min_length=1)] | None = None

    @model_validator(mode="after")
    def _one_region(self) -> Mount:
        given = [k for k in ("box", "rectangles", "brackets") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("give exactly one of box, rectangles or brackets")
        if self.brackets is not None:
            _check_unique("brackets", [b.name for b in self.brackets])
        return self


class Camera(Model):
    """A calibrated camera, carried by one robot (``robot``) or fixed (``mount``).

    Give ``intrinsics`` or ``horizontal_fov`` (rad; square pixels, centred principal
    point). ``image_size`` is (width, height) in pixels. ``min_resolution`` is the
    pixels per millimetre needed on the task. ``robot`` names the carrying robot;
    ``mount`` instead gives the region a fixed camera may be placed in (exactly one).
    ``camera_to_flange`` is the camera frame (OpenCV: +z optical axis, +x image right,
    +y image down) expressed in the robot's flange frame: its ``.matrix()`` is
    ``cam2flange`` (identity for a mounted camera). ``body`` is the camera housing as a
    box (m) centred on the camera frame, used for collision.
    """

    image_size: tuple[Pixels, Pixels] = (640, 480)
    intrinsics: Intrinsics | None = None
    horizontal_fov: Annotated[Real, Field(gt=0.0, lt=math.pi)] | None = None
    lens: Lens = Lens()
    min_resolution: Positive = 1.0
    robot: Name | None = None
    mount: Mount | None = None
    camera_to_flange: Pose = Pose()
    body: Size3 = (0.06, 0.06, 0.08)

    @model_validator(mode="after")
    def _one_intrinsics(self) -> Camera:
        if (self.intrinsics is None) == (self.horizontal_fov is None):
            raise ValueError("give exactly one of intrinsics or horizontal_fov")
        if (self.robot is None) == (self.mount is None):
            raise FieldError("robot", "give exactly one of robot (a robot-carried camera) or mount")
        if self.mount is not None and "camera_to_flange" in self.model_fields_set:
            raise FieldError("camera_to_flange", "a mounted camera has no flange")
        if self.intrinsics is not None:
            width, height = self.image_size
            if not 0.0 <= self.intrinsics.cx <= width:
                raise FieldError("intrinsics.cx", f"principal point outside image width {width}")
            if not 0.0 <= self.intrinsics.cy <= height:
                raise FieldError("intrinsics.cy", f"principal point outside image height {height}")
        return self

    def matrix(self) -> np.ndarray:
        """(3, 3) calibration matrix K (pixels)."""
        if self.intrinsics is not None:
            k = self.intrinsics
            return np.array([[k.fx, 0.0, k.cx], [0.0, k.fy, k.cy], [0.0, 0.0, 1.0]])
        width, height = self.image_size
        assert self.horizontal_fov is not None  # the validator demands one of the two
        f = 0.5 * width / np.tan(0.5 * self.horizontal_fov)
        return np.array([[f, 0.0, 0.5 * width], [0.0, f, 0.5 * height], [0.0, 0.0, 1.0]])


# --- robots ----------------------------------------------------------------------------


class Robot(Model):
    """A robot: the built-in ``model`` (one of :data:`BUILTIN_ROBOTS`) or a ``urdf``
    file path (relative to the scene file), placed by ``base`` (``base2world``).
    ``joints`` are the current joint values (rad or m), used for robots that do not
    carry the camera; ``home`` (default: zeros or the model's home) is the
    configuration IK prefers. ``joint_limits`` ([low, high] per joint) overrides the
    model's; given limits must contain ``joints`` and ``home``. ``joint_margin`` (rad
    or m) keeps every joint that far inside its limits.

    URDF robots only: ``flange_link`` (the link the camera is mounted on; default the
    arm's end, see :func:`viewplan.robots.urdf_structure.default_flange`), ``srdf`` (a
    MoveIt SRDF whose ``disable_collisions`` pairs are not checked), ``package_dirs``
    (folders searched first for ``package://`` URIs; relative to the scene file)."""

    name: Name
    model: str | None = None
    urdf: str | None = None
    base: Pose = Pose()
    joints: Reals | None = None
    home: Reals | None = None
    joint_limits: Annotated[tuple[Interval, ...], BeforeValidator(_as_list)] | None = None
    joint_margin: NonNegative = 0.0
    flange_link: Name | None = None
    srdf: Name | None = None
    package_dirs: Annotated[tuple[Name, ...], BeforeValidator(_as_list)] = ()

    @model_validator(mode="after")
    def _check_robot(self) -> Robot:
        if (self.model is None) == (self.urdf is None):
            raise ValueError("give exactly one of model or urdf")
        if self.model is not None:
            try:
                ROBOT_MODELS.get(self.model)
            except ViewplanValueError as error:
                raise FieldError("model", str(error)) from None
            for key in ("flange_link", "srdf", "package_dirs"):
                if key in self.model_fields_set:
                    raise FieldError(key, f"{key} is for URDF robots, not built-in models")
        dof = self.dof
        for key in ("joint_limits", "joints", "home"):
            values = getattr(self, key)
            if dof is not None and values is not None and len(values) != dof:
                raise FieldError(
                    key, f"has {len(values)} value(s) but robot {self.name!r} has {dof} joints"
                )
        if self.joint_limits is not None:
            for key in ("joints", "home"):
                self._check_within_limits(key)
        return self

    def _check_within_limits(self, key: str) -> None:
        values = getattr(self, key)
        if values is None or self.joint_limits is None:
            return
        for index, (value, (low, high)) in enumerate(zip(values, self.joint_limits, strict=True)):
            if not low <= value <= high:
                raise FieldError(
                    f"{key}.{index}", f"value {value} is outside the joint limits [{low}, {high}]"
                )

    @property
    def dof(self) -> int | None:
        """Number of joints when known from the scene (built-in model or given limits);
        ``None`` for a URDF robot without ``joint_limits`` (known once the URDF loads)."""
        if self.model is not None:
            return ROBOT_MODELS.get(self.model).dof
        return None if self.joint_limits is None else len(self.joint_limits)


# --- obstacles -------------------------------------------------------------------------


class BoxShape(Model):
    """Box of edge lengths ``size`` (m) along its frame's x, y, z, centred on its frame."""

    size: Size3

    def primitive(self) -> tuple[str, tuple[float, ...]]:
        """(kind, size) as :func:`viewplan.geometry.collision.shape_geometry` takes them."""
        return "box", self.size


class CylinderShape(Model):
    """Cylinder along its local z axis, centred on its frame: ``radius``, ``length`` (m)."""

    radius: Size
    length: Size

    def primitive(self) -> tuple[str, tuple[float, ...]]:
        """(kind, size) as :func:`viewplan.geometry.collision.shape_geometry` takes them."""
        return "cylinder", (self.radius, self.length)


class SphereShape(Model):
    """Sphere of ``radius`` (m) centred on its frame."""

    radius: Size

    def primitive(self) -> tuple[str, tuple[float, ...]]:
        """(kind, size) as :func:`viewplan.geometry.collision.shape_geometry` takes them."""
        return "sphere", (self.radius,)


class MeshShape(Model):
    """A mesh file (STL, OBJ, PLY, ...), path relative to the scene file; vertex
    coordinates are multiplied by ``scale`` (e.g. 0.001 for a file in millimetres)."""

    file: Annotated[str, Field(min_length=1, max_length=4096)]
    scale: Positive = 1.0

    def primitive(self) -> tuple[str, tuple[float, ...]]:
        """``("mesh", ())``: the triangles come from the file
        (:func:`viewplan.scene.shapes.load_obstacle_mesh`)."""
        return "mesh", ()


class Obstacle(Model):
    """A fixed obstacle: exactly one of ``box``, ``cylinder``, ``sphere``, ``mesh``,
    placed by ``pose`` (``obstacle2world``). ``occludes: false`` keeps it out of the
    image tests altogether (it still collides: e.g. the inspected part itself);
    ``clutter: false`` lets it hide the task but not count as background clutter
    (supports, fixtures, bins)."""

    name: Name
    pose: Pose = Pose()
    box: BoxShape | None = None
    cylinder: CylinderShape | None = None
    sphere: SphereShape | None = None
    mesh: MeshShape | None = None
    occludes: bool = True
    clutter: bool = True

    @model_validator(mode="after")
    def _one_shape(self) -> Obstacle:
        given = [s for s in (self.box, self.cylinder, self.sphere, self.mesh) if s is not None]
        if len(given) != 1:
            raise ValueError("give exactly one shape: box, cylinder, sphere or mesh")
        return self

    @property
    def shape(self) -> BoxShape | CylinderShape | SphereShape | MeshShape:
        """The one shape given."""
        return next(s for s in (self.box, self.cylinder, self.sphere, self.mesh) if s)


class Plane(Model):
    """Workspace clipping plane (world frame): the camera centre p must satisfy
    ``normal . p >= offset`` (``normal`` need not be unit length; ``offset`` is in
    metres times its length)."""

    normal: Direction
    offset: Real = 0.0


# --- task ------------------------------------------------------------------------------

TaskType = Literal["inspection", "location", "servoing", "monitoring"]


class ViewPreference(Model):
    """A task's own viewing preference in the task frame.

    direction : preferred viewing direction from the task origin toward the camera
        (nonzero, need not be unit length).
    cone : half-angle (rad) around ``direction`` within which badness is <= 1.
    distance : (near, far) preferred camera-task distance range (m), near < far.
    fill : (low, high) preferred fraction of the image area the task covers (0..1).
    alignment : weight (>= 0) of the preference for the task's long side (task x or
        y) along the image's long axis.
    """

    direction: Direction = (0.0, 0.0, 1.0)
    cone: Angle = 0.8
    distance: DistanceRange = (0.4, 1.2)
    fill: FillRange = (0.05, 0.5)
    alignment: NonNegative = 0.0


class ViewOverride(Model):
    """Fields of :class:`ViewPreference` to override in the task type's preset
    (see :func:`viewplan.scene.presets.view_preference`)."""

    direction: Direction | None = None
    cone: Angle | None = None
    distance: DistanceRange | None = None
    fill: FillRange | None = None
    alignment: NonNegative | None = None


class Task(Model):
    """The region to be seen, placed by ``frame`` (``task2world``): ``box`` (edge
    lengths, m, centred on the task frame), ``vertices`` (n >= 4, (n, 3) in the task
    frame, not all coplanar; their convex hull) or ``mesh`` (a part's surface, whose
    faces the coverage test scores; its convex hull stands in for the region in the
    other tests). ``type`` picks the viewing preset; ``view`` overrides fields of it.
    ``aim`` (task frame, m) is the point the upright space looks at and the axis-offset
    test measures from (default: the centroid of the hull). ``name`` labels the task in
    results (default ``task``, or ``task<i>`` counting from 1 in a ``tasks`` list);
    ``weight`` is its share in a view serving several tasks."""

    name: Name | None = None
    weight: Positive = 1.0
    type: TaskType = "inspection"
    frame: Pose = Pose()
    box: Size3 | None = None
    vertices: Annotated[tuple[Vec3, ...], BeforeValidator(_as_list)] | None = None
    mesh: MeshShape | None = None
    view: ViewOverride = ViewOverride()
    aim: Vec3 | None = None

    @model_validator(mode="after")
    def _one_region(self) -> Task:
        if sum(region is not None for region in (self.box, self.vertices, self.mesh)) != 1:
            raise ValueError("give exactly one of box, vertices or mesh")
        if self.vertices is not None:
            _check_solid(np.asarray(self.vertices, dtype=float))
        return self


def _check_solid(vertices: np.ndarray) -> None:
    """Raise FieldError unless ``vertices`` (n, 3) span a hull of nonzero volume: the
    centred point cloud must have rank 3 (relative tolerance 1e-9 on its singular
    values, i.e. flatness below a billionth of its extent counts as flat), and its
    thickness across its thinnest principal axis must be at least MIN_SIZE."""
    if len(vertices) < 4:
        raise FieldError("vertices", f"need at least 4 vertices for a solid, got {len(vertices)}")
    centred = vertices - vertices.mean(axis=0)
    _, singular, axes = np.linalg.svd(centred)
    rank = int(np.count_nonzero(singular > 1e-9 * singular[0])) if singular[0] > 0 else 0
    if rank < 3:
        kind = ("coincident", "collinear", "coplanar")[rank]
        raise FieldError("vertices", f"vertices are {kind}: their convex hull has zero volume")
    thickness = float(np.ptp(centred @ axes[2]))
    if thickness < MIN_SIZE:
        raise FieldError(
            "vertices",
            f"the region is {thickness:.3g} m thin; a solid must be at least {MIN_SIZE} m",
        )


# --- evaluator -------------------------------------------------------------------------


class EvaluatorSettings(Model):
    """Per-test ``weights`` (missing tests keep weight 1), the discard ``cutoff`` on the
    running weighted sum, the value ``infeasible`` returned by failed binary tests, and
    the optional soft terms: ``soft_kinematics`` (guide toward reach), ``clearance``
    (m, collision margin), ``clutter_margin`` (unitless: the image-plane band around the
    task in which objects count as clutter is this factor times the square root of the
    task's image area, i.e. a fraction of the task's apparent size in pixels)."""

    weights: dict[str, NonNegative] = Field(default_factory=dict)
    cutoff: Positive = 1.0e3
    infeasible: Positive = 1.0e4
    soft_kinematics: bool = True
    clearance: NonNegative = 0.03
    clutter_margin: Annotated[NonNegative, Field(le=10.0)] = 0.1

    @model_validator(mode="after")
    def _known_tests(self) -> EvaluatorSettings:
        for name in self.weights:
            try:
                check_test_name(name)
            except ValueError as exc:
                raise FieldError(f"weights.{name}", str(exc)) from None
        return self


# --- search ----------------------------------------------------------------------------

Count = Annotated[int, Field(strict=True, ge=1)]
Seed = Annotated[int, Field(strict=True, ge=0)]
Bounds = Annotated[tuple[Interval, ...], BeforeValidator(_as_list), Field(min_length=1)]


class SearchSettings(Model):
    """What :func:`viewplan.planner.plan` searches when its caller does not say: every
    key is optional (``None``: the planner's built-in default) and an argument given to
    ``plan()`` (or a CLI flag) wins over it.

    space, method : search space and driver names; checked by the planner against its
        registries (``viewplan.spaces.space_names()``, ``viewplan.optimize.methods()``).
    max_evals : evaluation budget (>= 1). seed : random seed (>= 0).
    bounds : (d, 2) ``[low, high]`` box in the coordinates of ``space`` (``upright``
        when not given), replacing the derived one; d is checked by the planner.
    distance_margin : factor on the task's far viewing distance giving the half-size of
        the position box (``upright`` and ``pose`` spaces).
    max_rotation : bound (rad) on each rotation-vector component (``pose`` space).
    """

    space: Name | None = None
    method: Name | None = None
    max_evals: Count | None = None
    seed: Seed | None = None
    bounds: Bounds | None = None
    distance_margin: Positive | None = None
    max_rotation: Angle | None = None


# --- scene -----------------------------------------------------------------------------


class Scene(Model):
    """A whole workcell, and optionally how to search it (``search``).
    ``allowed_collisions`` lists pairs of the camera robot's shapes, named as in
    collision reports (``"<robot>.<link>"``, ``"camera body"``), that may touch. ``source`` is the
    file it was loaded from (relative paths resolve against its directory); two scenes
    are equal when content and source are."""

    name: Annotated[str, Field(max_length=MAX_NAME_LENGTH)] = "scene"
    camera: Camera
    robots: tuple[Robot, ...] = ()
    obstacles: tuple[Obstacle, ...] = ()
    workspace: tuple[Plane, ...] = ()
    task: Task | None = None
    tasks: Annotated[tuple[Task, ...], Field(min_length=1)] | None = None
    evaluator: EvaluatorSettings = EvaluatorSettings()
    search: SearchSettings = SearchSettings()
    allowed_collisions: Annotated[
        tuple[Annotated[tuple[Name, Name], _length(2, "[a, b] (2 names)")], ...],
        BeforeValidator(_as_list),
    ] = ()

    _source: Path | None = PrivateAttr(default=None)

    @model_validator(mode="after")
    def _check_names(self) -> Scene:
        for group in ("robots", "obstacles"):
            _check_unique(group, [item.name for item in getattr(self, group)])
        names = [r.name for r in self.robots]
        if self.camera.robot is not None and self.camera.robot not in names:
            raise FieldError(
                "camera.robot", f"camera robot {self.camera.robot!r} is not one of {names}"
            )
        if (self.task is None) == (self.tasks is None):
            raise FieldError("task", "give exactly one of task (one task) or tasks (a list)")
        if self.tasks is not None:
            _check_unique("tasks", self.task_names())
        return self

    def task_list(self) -> tuple[Task, ...]:
        """Every task: ``(task,)`` or ``tasks``."""
        return (self.task,) if self.task is not None else tuple(self.tasks or ())

    def task_names(self) -> list[str]:
        """The tasks' names, defaults filled in (``task``, or ``task<i>`` from 1)."""
        if self.task is not None:
            return [self.task.name or "task"]
        return [task.name or f"task{i + 1}" for i, task in enumerate(self.tasks or ())]

    def for_task(self, index: int) -> Scene:
        """This scene with task ``index`` of :meth:`task_list` as its one ``task``
        (same source), for evaluating views of that task alone."""
        if self.tasks is None and index == 0:
            return self
        scene = self.model_copy(update={"task": self.task_list()[index], "tasks": None})
        scene._source = self._source
        return scene

    @property
    def source(self) -> Path | None:
        """The scene file (or directory) relative paths resolve against, if any."""
        return self._source

    def with_source(self, source: str | Path | None) -> Scene:
        """A copy of this scene whose relative paths resolve against ``source``: a
        scene file (its directory is used) or a directory; stored as an absolute path
        so later changes of the working directory do not matter."""
        scene = self.model_copy()
        scene._source = None if source is None else Path(source).expanduser().absolute()
        return scene

    def resolve_path(self, relative: str | Path) -> Path:
        """Path of a file named in the scene: absolute paths (and ``~``) as given,
        relative ones against the directory of :attr:`source` (the current directory
        when the scene has no source)."""
        path = Path(relative).expanduser()
        if path.is_absolute() or self._source is None:
            return path
        base = self._source if self._source.is_dir() else self._source.parent
        return base / path

    def camera_robot(self) -> Robot | None:
        """The robot that carries the camera (``None`` for a mounted camera)."""
        return next((r for r in self.robots if r.name == self.camera.robot), None)


def _check_unique(group: str, names: list[str]) -> None:
    seen: set[str] = set()
    for index, name in enumerate(names):
        if name in seen:
            raise FieldError(f"{group}.{index}.name", f"duplicate name {name!r} in {group}")
        seen.add(name)
