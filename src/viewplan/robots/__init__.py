"""Robot kinematics: the built-in Puma-type arm (closed-form IK) and URDF robots.

``build_robot(spec, scene)`` turns a :class:`viewplan.scene.model.Robot` into a
:class:`RobotModel`; the built-in models are the registry
:data:`viewplan.robots.models.ROBOT_MODELS`.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, cast

import numpy as np

from viewplan.errors import SceneError, ViewplanValueError
from viewplan.robots.base import LinkShape, RobotModel
from viewplan.robots.models import ROBOT_MODELS
from viewplan.robots.puma import puma560

if TYPE_CHECKING:
    from viewplan.robots.urdf import UrdfRobot
    from viewplan.scene.model import Robot

__all__ = ["ROBOT_MODELS", "LinkShape", "RobotModel", "UrdfRobot", "build_robot", "puma560"]


def __getattr__(name: str):
    """``UrdfRobot`` on first use: yourdfpy is imported only when a URDF is read."""
    if name == "UrdfRobot":
        from viewplan.robots.urdf import UrdfRobot

        return UrdfRobot
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def build_robot(spec: Robot, scene=None) -> RobotModel:
    """Build the kinematic model a scene's robot entry describes.

    Parameters
    ----------
    spec : the robot entry: a built-in ``model`` or a ``urdf`` path (with its
        ``flange_link``, ``srdf`` and ``package_dirs``), the ``base`` pose
        (base -> world), optional ``joint_limits`` and ``home`` overrides (rad) and
        the ``joint_margin`` that shrinks the limits on both sides.
    scene : the scene; file paths are resolved with ``scene.resolve_path`` when the
        scene has that method, else relative to the working directory.

    Raises
    ------
    SceneError : unknown model, unreadable URDF or SRDF, overrides of the wrong size,
        ``joints``/``home`` outside the limits, a margin leaving no joint range.
    """
    names = [robot.name for robot in getattr(scene, "robots", ())]
    field = f"robots.{names.index(spec.name)}" if spec.name in names else f"robots.{spec.name}"
    source = getattr(scene, "source", None)
    file = None if source is None else str(source)
    base2world = spec.base.matrix()
    if spec.model is not None:
        try:
            model = ROBOT_MODELS.get(spec.model)
        except ViewplanValueError as error:
            raise SceneError(str(error), file=file, field=f"{field}.model") from None
        robot = model.build(name=spec.name, base2world=base2world)
    else:
        resolve = getattr(scene, "resolve_path", None)

        def resolved(name: str) -> Path:
            return Path(resolve(name)) if callable(resolve) else Path(name)

        from viewplan.robots.urdf import UrdfRobot

        robot = UrdfRobot(
            resolved(cast(str, spec.urdf)),  # no model: the scene gives a urdf
            name=spec.name,
            base2world=base2world,
            flange_link=spec.flange_link,
            package_dirs=[resolved(folder) for folder in spec.package_dirs],
            srdf=None if spec.srdf is None else resolved(spec.srdf),
        )
    for key, override in (
        ("joint_limits", {"joint_limits": spec.joint_limits}),
        ("home", {"home": spec.home}),
    ):
        try:
            robot.set_limits_and_home(**override)
        except ViewplanValueError as error:
            raise SceneError(str(error), file=file, field=f"{field}.{key}") from error
    if spec.joints is not None:
        joints = np.asarray(spec.joints, dtype=float)
        if joints.shape != (robot.dof,) or not robot.within_limits(joints):
            raise SceneError(
                f"joints must be {robot.dof} values within the joint limits",
                file=file,
                field=f"{field}.joints",
            )
    if spec.joint_margin > 0:
        try:
            keep_inside(robot, spec.joint_margin)
        except ViewplanValueError as error:
            raise SceneError(str(error), file=file, field=f"{field}.joint_margin") from None
    return robot


def keep_inside(robot: RobotModel, margin: float) -> None:
    """Shrink the robot's joint limits by ``margin`` (rad or m) on both sides and
    clip ``home`` into them; ViewplanValueError if a joint has no range left."""
    limits = robot.joint_limits + np.array([margin, -margin])
    empty = np.flatnonzero(limits[:, 0] >= limits[:, 1])
    if len(empty):
        raise ViewplanValueError(
            f"joint_margin {margin} leaves no range for joint(s) {empty.tolist()}"
        )
    robot.set_limits_and_home(limits, np.clip(robot.home, limits[:, 0], limits[:, 1]))
