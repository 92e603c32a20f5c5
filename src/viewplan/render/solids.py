"""World-frame meshes of everything solid in a workcell, for drawing.

Obstacles come from :func:`viewplan.scene.shapes.obstacle_world_mesh`; robot links from
:func:`viewplan.geometry.link_mesh.link_shape_mesh` (the tessellation the evaluator
projects) placed by forward kinematics. The camera robot is posed at the planned
joints, the others at their scene ``joints`` (or home).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from viewplan.geometry.link_mesh import link_shape_mesh
from viewplan.render.colours import COLOURS, OBSTACLE_PALETTE

CAMERA_ROBOT = "camera robot"
OTHER_ROBOT = "robot"
OBSTACLE = "obstacle"


@dataclass(frozen=True)
class Solid:
    """One drawable solid.

    name : obstacle name, or ``"<robot>.link<i>"``.
    group : :data:`OBSTACLE`, :data:`CAMERA_ROBOT` or :data:`OTHER_ROBOT`.
    mesh : the solid in world coordinates (metres).
    colour : ``"#rrggbb"`` face colour.
    """

    name: str
    group: str
    mesh: trimesh.Trimesh
    colour: str


def robot_solids(robot, joints, group: str) -> list[Solid]:
    """Solids of ``robot`` at ``joints`` (dof,), each link shape placed in the world."""
    link2world = robot.link_frames(np.asarray(joints, dtype=float))[0]
    solids = []
    for shape in robot.shapes:
        mesh = link_shape_mesh(shape)
        mesh.apply_transform(link2world[shape.link])
        solids.append(Solid(f"{robot.name}.{shape.label}", group, mesh, COLOURS[group]))
    return solids


def scene_solids(scene, robots: dict, camera_joints) -> list[Solid]:
    """Every obstacle and robot link of ``scene`` as world meshes.

    Parameters
    ----------
    scene : the Scene.
    robots : robot name -> RobotModel, for every robot of the scene.
    camera_joints : (dof,) the camera robot's joints, or ``None`` to use its home.
    """
    from viewplan.scene.shapes import obstacle_world_mesh

    prefixes = list(dict.fromkeys(o.name.split(".")[0] for o in scene.obstacles))
    solids = [
        Solid(
            o.name,
            OBSTACLE,
            obstacle_world_mesh(o, scene),
            OBSTACLE_PALETTE[prefixes.index(o.name.split(".")[0]) % len(OBSTACLE_PALETTE)],
        )
        for o in scene.obstacles
    ]
    for spec in scene.robots:
        robot = robots[spec.name]
        if spec.name == scene.camera.robot:
            joints = robot.home if camera_joints is None else camera_joints
            solids += robot_solids(robot, joints, CAMERA_ROBOT)
        else:
            joints = robot.home if spec.joints is None else spec.joints
            solids += robot_solids(robot, joints, OTHER_ROBOT)
    return solids


def camera_body_mesh(scene, cam2world) -> trimesh.Trimesh:
    """The camera housing box (``scene.camera.body``) in the world (metres)."""
    mesh = trimesh.creation.box(extents=scene.camera.body)
    mesh.apply_transform(np.asarray(cam2world, dtype=float))
    return mesh
