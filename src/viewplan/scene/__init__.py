"""Scenes: the validated model, scene files, task presets and obstacle meshes.

``viewplan.scene.shapes`` (obstacle meshes, needs trimesh) is imported on its own.
"""

from __future__ import annotations

from viewplan.scene.io import demo_scene, dump_scene, load_scene, scene_from_dict, scene_schema
from viewplan.scene.model import (
    BUILTIN_ROBOTS,
    Camera,
    Obstacle,
    Pose,
    Robot,
    Scene,
    Task,
    ViewPreference,
)
from viewplan.scene.presets import task_hull_vertices, task_vertices, view_preference

__all__ = [
    "BUILTIN_ROBOTS",
    "Camera",
    "Obstacle",
    "Pose",
    "Robot",
    "Scene",
    "Task",
    "ViewPreference",
    "demo_scene",
    "dump_scene",
    "load_scene",
    "scene_from_dict",
    "scene_schema",
    "task_hull_vertices",
    "task_vertices",
    "view_preference",
]
