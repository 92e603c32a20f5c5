"""The built-in robot models, by name: one registry, :data:`ROBOT_MODELS`.

Each entry is a :class:`BuiltinRobot` subclass that knows its joint count (the scene
layer checks ``joints``/``home`` lengths with it) and builds the kinematic model on
demand, importing its module only then. Adding a model: one subclass registered here
(``@ROBOT_MODELS.register("name")``) plus its module.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar

from viewplan.registry import Registry

if TYPE_CHECKING:
    import numpy as np

    from viewplan.robots.base import RobotModel


class BuiltinRobot:
    """A built-in robot model: its joint count and how to build it."""

    name: ClassVar[str]
    dof: ClassVar[int]

    @classmethod
    def build(cls, name: str, base2world: np.ndarray | None = None) -> RobotModel:
        """The model called ``name`` with its base at ``base2world`` (4, 4)."""
        raise NotImplementedError


ROBOT_MODELS: Registry[type[BuiltinRobot]] = Registry("robot model")


@ROBOT_MODELS.register("puma560")
class Puma560(BuiltinRobot):
    """The Puma-560-like arm of :mod:`viewplan.robots.puma` (closed-form IK)."""

    dof = 6

    @classmethod
    def build(cls, name: str, base2world=None) -> RobotModel:
        from viewplan.robots.puma import puma560

        return puma560(name=name, base2world=base2world)
