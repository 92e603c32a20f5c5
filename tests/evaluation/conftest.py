"""Test doubles and scene builders for the evaluator tests.

``PointerRobot`` is a free-flying 6-DOF "robot" whose joints are the flange position
(m) and roll/pitch/yaw (rad) in its base frame: every pose within ``reach`` of the base
is reachable by exactly one branch, so the tests control geometry exactly.
"""

from __future__ import annotations

import numpy as np
import pytest

from viewplan.evaluation.evaluator import Evaluator
from viewplan.geometry.transforms import make_transform, rpy_to_matrix
from viewplan.robots.base import LinkShape, RobotModel, as_batch
from viewplan.scene.model import (
    Camera,
    EvaluatorSettings,
    Intrinsics,
    Obstacle,
    Plane,
    Robot,
    Scene,
    Task,
)


class PointerRobot(RobotModel):
    def __init__(self, name="pointer", reach=3.0, shapes=()):
        self.name = name
        self.dof = 6
        self.reach = reach
        self.joint_limits = np.array([[-10.0, 10.0]] * 3 + [[-np.pi, np.pi]] * 3)
        self.joint_limits[4] = [-np.pi / 2, np.pi / 2]
        self.home = np.zeros(6)
        self.base2world = np.eye(4)
        self.shapes = tuple(shapes)

    def link_frames(self, joints):
        joints, _ = as_batch(joints, 1)
        frames = np.tile(np.eye(4), (len(joints), 2, 1, 1))
        for i, q in enumerate(joints):
            frames[i, 1] = make_transform(rpy_to_matrix(q[3:]), q[:3])
        return frames

    def joint_axes(self, joints):
        raise NotImplementedError("the pointer double has no Jacobian")

    def ik_batch(self, flange2world):
        flange2world, _ = as_batch(flange2world, 2)
        rot, position = flange2world[:, :3, :3], flange2world[:, :3, 3]
        pitch = np.arcsin(np.clip(-rot[:, 2, 0], -1, 1))
        roll = np.arctan2(rot[:, 2, 1], rot[:, 2, 2])
        yaw = np.arctan2(rot[:, 1, 0], rot[:, 0, 0])
        solutions = np.column_stack([position, roll, pitch, yaw])[:, None]
        valid = (np.linalg.norm(position, axis=1) <= self.reach)[:, None]
        return np.where(valid[..., None], solutions, np.nan), valid

    def reach_deficit(self, flange2world):
        flange2world, _ = as_batch(flange2world, 2)
        return np.maximum(np.linalg.norm(flange2world[:, :3, 3], axis=1) - self.reach, 0.0)


def box(name, centre, size, occludes=True):
    return Obstacle(
        name=name, pose={"xyz": tuple(centre)}, box={"size": tuple(size)}, occludes=occludes
    )


def make_scene(
    *,
    task=None,
    obstacles=(),
    workspace=(),
    lens=None,
    min_resolution=1.0,
    cx=320.0,
    camera_to_flange=None,
    robots=None,
    **settings,
):
    camera = {
        "image_size": (640, 480),
        "intrinsics": Intrinsics(fx=500.0, fy=500.0, cx=cx, cy=240.0),
        "robot": "pointer",
        "body": (0.01, 0.01, 0.01),
        "min_resolution": min_resolution,
    }
    if lens is not None:
        camera["lens"] = lens
    if camera_to_flange is not None:
        camera["camera_to_flange"] = camera_to_flange
    return Scene(
        camera=Camera(**camera),
        robots=robots or (Robot(name="pointer", model="puma560"),),
        obstacles=tuple(obstacles),
        workspace=tuple(Plane(**p) for p in workspace),
        task=task or Task(box=(0.4, 0.4, 0.02), frame={"xyz": (0.0, 0.0, 2.0)}),
        evaluator=EvaluatorSettings(**settings),
    )


def pointer_evaluator(scene, shapes=(), reach=3.0) -> Evaluator:
    return Evaluator(scene, robots={"pointer": PointerRobot(reach=reach, shapes=shapes)})


def sphere_on_flange(radius):
    return LinkShape(1, "sphere", (radius,), np.eye(4))


@pytest.fixture
def scene_builder():
    """``make_scene``: a camera on a pointer robot at the origin, a 0.4 m task 2 m up."""
    return make_scene


@pytest.fixture
def evaluator_for():
    """``pointer_evaluator(scene, shapes=(), reach=3.0)``."""
    return pointer_evaluator


@pytest.fixture
def obstacle():
    """``box(name, centre, size, occludes=True)`` obstacle factory."""
    return box


@pytest.fixture
def flange_sphere():
    return sphere_on_flange
