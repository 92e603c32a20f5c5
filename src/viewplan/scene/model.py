"""The validated scene model (pydantic). Units: metres, radians, pixels; world z up.

A scene file is YAML mapping onto :class:`Scene`. Unknown keys are errors
(``extra="forbid"``). Poses are ``{xyz: [x, y, z], rpy: [roll, pitch, yaw]}`` or
``{matrix: 4x4}``; both give ``.matrix()`` -> (4, 4) child-to-parent transform.
"""

from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, PositiveFloat, PositiveInt, model_validator

from viewplan.geometry.transforms import make_transform, rpy_to_matrix

Vec3 = tuple[float, float, float]
TEST_NAMES = (
    "kinematics",
    "workspace",
    "focus",
    "resolution",
    "axis_offset",
    "task_view",
    "visibility",
    "occlusion",
    "clutter",
    "collision",
)


class Model(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class Pose(Model):
    """A rigid transform child->parent: translation ``xyz`` (m) and ``rpy`` (rad,
    R = Rz(yaw) Ry(pitch) Rx(roll)), or a full 4x4 ``matrix``."""

    xyz: Vec3 = (0.0, 0.0, 0.0)
    rpy: Vec3 = (0.0, 0.0, 0.0)
    matrix_: tuple[tuple[float, float, float, float], ...] | None = Field(
        default=None, alias="matrix"
    )

    @model_validator(mode="after")
    def _check_matrix(self) -> Pose:
        if self.matrix_ is not None:
            m = np.asarray(self.matrix_, dtype=float)
            if m.shape != (4, 4):
                raise ValueError(f"matrix must be 4x4, got {m.shape[0]} rows")
            rot = m[:3, :3]
            if not np.allclose(rot @ rot.T, np.eye(3), atol=1e-6) or np.linalg.det(rot) < 0:
                raise ValueError("matrix rotation part is not a rotation")
            if not np.allclose(m[3], [0, 0, 0, 1]):
                raise ValueError("matrix last row must be [0, 0, 0, 1]")
        return self

    def matrix(self) -> np.ndarray:
        """(4, 4) float transform."""
        if self.matrix_ is not None:
            return np.asarray(self.matrix_, dtype=float)
        return make_transform(rpy_to_matrix(self.rpy), self.xyz)


class Intrinsics(Model):
    """Pinhole intrinsics in pixels."""

    fx: PositiveFloat
    fy: PositiveFloat
    cx: float
    cy: float


class Lens(Model):
    """Thin-lens model: focal length (m), f-number, focus distance (m), acceptable
    circle of confusion on the sensor (m)."""

    focal_length: PositiveFloat = 0.008
    f_number: PositiveFloat = 4.0
    focus_distance: PositiveFloat = 0.8
    circle_of_confusion: PositiveFloat = 1.0e-5


class Camera(Model):
    """A calibrated camera carried by one robot.

    Give ``intrinsics`` or ``horizontal_fov`` (rad; square pixels, centred principal
    point). ``min_resolution`` is pixels per millimetre needed on the task.
    ``body`` is the camera housing as a box (m) centred on the camera frame for collision.
    """

    image_size: tuple[PositiveInt, PositiveInt] = (640, 480)
    intrinsics: Intrinsics | None = None
    horizontal_fov: Annotated[float, Field(gt=0.0, lt=np.pi)] | None = None
    lens: Lens = Lens()
    min_resolution: PositiveFloat = 1.0
    robot: str
    flange_to_camera: Pose = Pose()
    body: tuple[PositiveFloat, PositiveFloat, PositiveFloat] = (0.06, 0.06, 0.08)

    @model_validator(mode="after")
    def _one_intrinsics(self) -> Camera:
        if (self.intrinsics is None) == (self.horizontal_fov is None):
            raise ValueError("give exactly one of intrinsics or horizontal_fov")
        return self

    def matrix(self) -> np.ndarray:
        """(3, 3) calibration matrix K (pixels)."""
        if self.intrinsics is not None:
            k = self.intrinsics
            return np.array([[k.fx, 0.0, k.cx], [0.0, k.fy, k.cy], [0.0, 0.0, 1.0]])
        width, height = self.image_size
        f = 0.5 * width / np.tan(0.5 * self.horizontal_fov)
        return np.array([[f, 0.0, 0.5 * width], [0.0, f, 0.5 * height], [0.0, 0.0, 1.0]])


class Robot(Model):
    """A robot: the built-in ``model`` (e.g. ``puma560``) or a ``urdf`` file path
    (relative to the scene file). ``joints`` are the current joint values (rad), used
    for robots that do not carry the camera; ``home`` (default: zeros or the model's
    home) is the configuration IK prefers. ``joint_limits`` overrides the model's."""

    name: str
    model: str | None = None
    urdf: str | None = None
    base: Pose = Pose()
    joints: tuple[float, ...] | None = None
    home: tuple[float, ...] | None = None
    joint_limits: tuple[tuple[float, float], ...] | None = None

    @model_validator(mode="after")
    def _one_source(self) -> Robot:
        if (self.model is None) == (self.urdf is None):
            raise ValueError("give exactly one of model or urdf")
        if self.joint_limits is not None:
            for low, high in self.joint_limits:
                if not low < high:
                    raise ValueError("each joint limit needs low < high")
        return self


class BoxShape(Model):
    size: tuple[PositiveFloat, PositiveFloat, PositiveFloat]


class CylinderShape(Model):
    """Cylinder along its local z axis, centred on its frame."""

    radius: PositiveFloat
    length: PositiveFloat


class SphereShape(Model):
    radius: PositiveFloat


class MeshShape(Model):
    """A mesh file (STL, OBJ, PLY), path relative to the scene file."""

    file: str
    scale: PositiveFloat = 1.0


class Obstacle(Model):
    """A fixed obstacle: exactly one of ``box``, ``cylinder``, ``sphere``, ``mesh``,
    placed by ``pose`` (shape frame -> world)."""

    name: str
    pose: Pose = Pose()
    box: BoxShape | None = None
    cylinder: CylinderShape | None = None
    sphere: SphereShape | None = None
    mesh: MeshShape | None = None
    occludes: bool = True

    @model_validator(mode="after")
    def _one_shape(self) -> Obstacle:
        given = [s for s in (self.box, self.cylinder, self.sphere, self.mesh) if s is not None]
        if len(given) != 1:
            raise ValueError("give exactly one shape: box, cylinder, sphere or mesh")
        return self

    @property
    def shape(self) -> BoxShape | CylinderShape | SphereShape | MeshShape:
        return next(s for s in (self.box, self.cylinder, self.sphere, self.mesh) if s)


class Plane(Model):
    """Workspace clipping plane: the camera must satisfy normal . p >= offset."""

    normal: Vec3
    offset: float = 0.0

    @model_validator(mode="after")
    def _nonzero(self) -> Plane:
        if np.linalg.norm(self.normal) < 1e-12:
            raise ValueError("normal must be nonzero")
        return self


TaskType = Literal["inspection", "location", "servoing", "monitoring"]


class ViewPreference(Model):
    """A task's own viewing preference in the task frame.

    direction : preferred viewing direction from the task origin toward the camera.
    cone : half-angle (rad) around ``direction`` within which badness is <= 1.
    distance : (near, far) preferred camera-task distance range (m).
    fill : (low, high) preferred fraction of the image area the task covers.
    """

    direction: Vec3 = (0.0, 0.0, 1.0)
    cone: Annotated[float, Field(gt=0.0, le=np.pi)] = 0.8
    distance: tuple[PositiveFloat, PositiveFloat] = (0.4, 1.2)
    fill: tuple[Annotated[float, Field(ge=0, le=1)], Annotated[float, Field(ge=0, le=1)]] = (
        0.05,
        0.5,
    )


class ViewOverride(Model):
    """Fields of :class:`ViewPreference` to override in the task type's preset."""

    direction: Vec3 | None = None
    cone: Annotated[float, Field(gt=0.0, le=np.pi)] | None = None
    distance: tuple[PositiveFloat, PositiveFloat] | None = None
    fill: tuple[Annotated[float, Field(ge=0, le=1)], Annotated[float, Field(ge=0, le=1)]] | None = (
        None
    )


class Task(Model):
    """The region to be seen: ``box`` (size, centred on the task frame) or
    ``vertices`` (n, 3) in the task frame; its convex hull is used. ``view``
    overrides fields of the task type's preset."""

    type: TaskType = "inspection"
    frame: Pose = Pose()
    box: tuple[PositiveFloat, PositiveFloat, PositiveFloat] | None = None
    vertices: tuple[Vec3, ...] | None = None
    view: ViewOverride = ViewOverride()

    @model_validator(mode="after")
    def _one_region(self) -> Task:
        if (self.box is None) == (self.vertices is None):
            raise ValueError("give exactly one of box or vertices")
        return self


class EvaluatorSettings(Model):
    """Per-test weights (missing tests keep weight 1), the discard cut-off on the
    running weighted sum, and the optional soft terms."""

    weights: dict[str, Annotated[float, Field(ge=0.0)]] = Field(default_factory=dict)
    cutoff: PositiveFloat = 1.0e3
    infeasible: PositiveFloat = 1.0e4
    soft_kinematics: bool = True
    clearance: Annotated[float, Field(ge=0.0)] = 0.03
    clutter_margin: Annotated[float, Field(ge=0.0)] = 0.1

    @model_validator(mode="after")
    def _known_tests(self) -> EvaluatorSettings:
        unknown = sorted(set(self.weights) - set(TEST_NAMES))
        if unknown:
            raise ValueError(f"unknown test(s) {', '.join(unknown)}; known: {', '.join(TEST_NAMES)}")
        return self


class Scene(Model):
    """A whole workcell."""

    name: str = "scene"
    camera: Camera
    robots: tuple[Robot, ...]
    obstacles: tuple[Obstacle, ...] = ()
    workspace: tuple[Plane, ...] = ()
    task: Task
    evaluator: EvaluatorSettings = EvaluatorSettings()

    @model_validator(mode="after")
    def _camera_robot_exists(self) -> Scene:
        names = [r.name for r in self.robots]
        if len(set(names)) != len(names):
            raise ValueError("robot names must be unique")
        if self.camera.robot not in names:
            raise ValueError(f"camera.robot {self.camera.robot!r} is not one of {names}")
        return self

    def camera_robot(self) -> Robot:
        return next(r for r in self.robots if r.name == self.camera.robot)
