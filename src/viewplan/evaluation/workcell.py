"""Static per-scene data the view tests share, built once per :class:`Evaluator`.

Collision rule: the moving shapes are the camera robot's link shapes on its moving
links (``link >= robot.n_static_links``) plus the camera body (a box on the flange,
centred on the camera frame). The camera robot's static links (its base, and links
fixed to it before the first moving joint) are mounted on whatever they stand on, so
they take no part in any collision test. The environment is every obstacle
(``occludes`` or not) plus every link of the other robots at their scene ``joints``
(default home). Self pairs are moving pairs the robot does not allow to touch
(:meth:`RobotModel.touching_allowed`: same or adjacent links, SRDF pairs), not in the
scene's ``allowed_collisions`` and not already touching at home.

Image objects (for occlusion and clutter) are the obstacles with ``occludes``, the
other robots' link shapes and all the camera robot's link shapes (its static links as
static objects; not the camera body). Each images as the convex hull of its mesh; a mesh that
is not convex (or not closed) also keeps its triangles as :class:`Facets`, which
replace the hull wherever the hull comes near the task in the image (true silhouette
and depth, see :mod:`viewplan.evaluation.overlap`). A closed mesh within
:data:`~viewplan.geometry.convexity.HULL_TOLERANCE` of its hull counts as convex
(:func:`~viewplan.geometry.convexity.images_as_hull`). Obstacles with ``clutter: false``
still occlude but are no clutter. Robot shapes are named ``"<robot>.<link>"`` (the URDF
link name, or ``link<i>`` for built-in models).
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from itertools import combinations
from typing import cast

import numpy as np
import trimesh
from scipy.spatial import ConvexHull

from viewplan.errors import SceneError
from viewplan.fixed_mount import camera_carrier
from viewplan.geometry.collision import (
    CollisionWorld,
    fcl_transform,
    mesh_geometry,
    placed_object,
    separating_plane_of,
    shape_geometry,
)
from viewplan.geometry.convexity import images_as_hull
from viewplan.geometry.link_mesh import link_shape_mesh
from viewplan.geometry.projection import Z_NEAR
from viewplan.geometry.separation import polytope_axes, polytope_plane, triangle_planes
from viewplan.geometry.transforms import invert, transform_points
from viewplan.robots.base import LinkShape, RobotModel
from viewplan.scene.model import Scene, Task
from viewplan.scene.presets import (
    task_aim_point,
    task_hull_vertices,
    task_long_axis,
    view_preference,
)
from viewplan.scene.shapes import obstacle_mesh

CAMERA_BODY = "camera body"


@dataclass(frozen=True)
class ImageObjects:
    """Convex objects to project, stacked for vectorised projection.

    names : one per object (k objects).
    vertices : (N, 3) hull vertices of all objects, object after object.
    starts : (k,) index of each object's first vertex in ``vertices``.
    owner : (N,) object index of each vertex.
    edges : (E, 2) hull edges as indices into ``vertices``; edge_owner : (E,).
    """

    names: tuple[str, ...]
    vertices: np.ndarray
    starts: np.ndarray
    owner: np.ndarray
    edges: np.ndarray
    edge_owner: np.ndarray

    @classmethod
    def stack(cls, names, hulls: list[trimesh.Trimesh], frames=None) -> ImageObjects:
        """From convex hull meshes, each moved by its (4, 4) frame if ``frames`` given."""
        vertex_sets = [np.asarray(hull.vertices, dtype=float) for hull in hulls]
        if frames is not None:
            vertex_sets = [transform_points(f, v) for f, v in zip(frames, vertex_sets, strict=True)]
        sizes = np.array([len(v) for v in vertex_sets], dtype=int)
        starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(int)
        edge_sets = [hull.edges_unique + start for hull, start in zip(hulls, starts, strict=False)]
        return cls(
            names=tuple(names),
            vertices=np.concatenate(vertex_sets) if hulls else np.empty((0, 3)),
            starts=starts[: len(hulls)],
            owner=np.repeat(np.arange(len(hulls)), sizes),
            edges=np.concatenate(edge_sets) if hulls else np.empty((0, 2), int),
            edge_owner=np.repeat(np.arange(len(hulls)), [len(e) for e in edge_sets]),
        )

    def __add__(self, other: ImageObjects) -> ImageObjects:
        """Both object sets, ``self``'s first."""
        vertices, objects = len(self.vertices), len(self.names)
        return ImageObjects(
            names=self.names + other.names,
            vertices=np.concatenate([self.vertices, other.vertices]),
            starts=np.concatenate([self.starts, other.starts + vertices]),
            owner=np.concatenate([self.owner, other.owner + objects]),
            edges=np.concatenate([self.edges, other.edges + vertices]),
            edge_owner=np.concatenate([self.edge_owner, other.edge_owner + objects]),
        )


@dataclass(frozen=True)
class Facets:
    """The triangles of the non-convex image objects.

    triangles : (P, 3, 3) corners (m; world frame for static objects, link frame for
        the camera robot's own links). normals : (P, 3) unit normals, outward for
        closed meshes. closed : (P,) the owner's mesh is closed, so its back faces
        are hidden behind its front faces. owner : (P,) image-object index.
    """

    triangles: np.ndarray
    normals: np.ndarray
    closed: np.ndarray
    owner: np.ndarray

    @classmethod
    def of(cls, meshes: list[tuple[int, trimesh.Trimesh]]) -> Facets:
        """From (image-object index, mesh in its frame) pairs."""
        if not meshes:
            return cls(np.empty((0, 3, 3)), np.empty((0, 3)), np.empty(0, bool), np.empty(0, int))
        return cls(
            triangles=np.concatenate([np.asarray(m.triangles, float) for _, m in meshes]),
            normals=np.concatenate([np.asarray(m.face_normals, float) for _, m in meshes]),
            closed=np.concatenate([np.full(len(m.faces), m.is_watertight) for _, m in meshes]),
            owner=np.concatenate([np.full(len(m.faces), i, dtype=int) for i, m in meshes]),
        )

    def ranges_of(self, objects: np.ndarray) -> np.ndarray:
        """(k, 2) first and end facet rows of image objects ``objects`` (k,) (:meth:`of`
        stacks the facets object after object, so each object's rows are a range)."""
        return np.column_stack(
            [np.searchsorted(self.owner, objects, side=side) for side in ("left", "right")]
        )

    def rows_of(self, objects: np.ndarray) -> np.ndarray:
        """Facet rows of image objects ``objects`` (ascending), ascending."""
        ranges = [np.arange(a, b) for a, b in self.ranges_of(objects)]
        return np.concatenate(ranges) if ranges else np.empty(0, int)


def link_hull(shape: LinkShape) -> trimesh.Trimesh:
    """Convex hull (link frame, m) of a robot link shape's mesh, for projection."""
    return link_shape_mesh(shape).convex_hull


class Workcell:
    """Scene data every candidate shares.

    Parameters
    ----------
    scene : the validated scene.
    robots : robot name -> built model (from :func:`viewplan.robots.build_robot`).
    z_near : near clipping distance for projection (m).
    """

    def __init__(self, scene: Scene, robots: dict[str, RobotModel], z_near: float = Z_NEAR):
        self.scene = scene
        self.settings = scene.evaluator
        self.z_near = z_near
        camera = scene.camera
        self.camera_matrix = camera.matrix()
        self.focal = self.camera_matrix[[0, 1], [0, 1]]  # (fx, fy) pixels
        self.principal = self.camera_matrix[:2, 2]  # (cx, cy) pixels
        self.image_size = tuple(camera.image_size)
        self.lens = camera.lens
        self.min_resolution = camera.min_resolution
        self.cam2flange = camera.camera_to_flange.matrix()
        self.flange2cam = invert(self.cam2flange)
        self.robots = robots
        self.camera_robot = camera_carrier(scene, robots)
        self._init_task()
        self._init_workspace()
        self._init_environment()
        self._init_moving()

    # -- task ------------------------------------------------------------------------
    def _init_task(self) -> None:
        task = cast(Task, self.scene.task)  # one-task scenes only (Scene.for_task)
        self.task2world = task.frame.matrix()
        self.task_origin = self.task2world[:3, 3].copy()
        self.task_vertices = task_hull_vertices(task, self.scene)
        self.view = view_preference(task)
        self.view_direction = self.task2world[:3, :3] @ np.asarray(self.view.direction)
        self.task_triangles = closed_hull_triangles(self.task_vertices)
        self.task_centre = self.task_vertices.mean(axis=0)
        self.task_axes = polytope_axes(self.task_vertices)
        self.aim_point = task_aim_point(task, self.scene)
        self.long_axis, self.elongation = task_long_axis(task, self.scene)
        long_extent = np.ptp(self.task_vertices @ self.long_axis)
        # the long side's half-length segment through the aim point, for alignment
        self.long_half = 0.5 * long_extent * self.long_axis
        if task.box is not None:
            self.task_geometry = shape_geometry("box", task.box)
        else:
            local = transform_points(invert(self.task2world), self.task_vertices)
            self.task_geometry = mesh_geometry(trimesh.convex.convex_hull(local))
        self._task_object = placed_object(self.task_geometry, self.task2world)

    def _init_workspace(self) -> None:
        planes = self.scene.workspace
        normals = np.array([p.normal for p in planes], dtype=float).reshape(-1, 3)
        lengths = np.linalg.norm(normals, axis=1)  # nonzero: the scene model checks
        self.plane_normals = normals / lengths[:, None]
        self.plane_offsets = np.array([p.offset for p in planes], dtype=float) / lengths

    # -- environment -----------------------------------------------------------------
    def _init_environment(self) -> None:
        environment, image_hulls, image_frames, image_planes = [], [], [], []
        image_names: list[str] = []
        clutters, concave = [], []
        for obstacle in self.scene.obstacles:
            obstacle2world = obstacle.pose.matrix()
            mesh = obstacle_mesh(obstacle, self.scene)
            kind, size = obstacle.shape.primitive()
            geometry = shape_geometry(kind, size, mesh)
            environment.append((obstacle.name, geometry, obstacle2world))
            if obstacle.occludes:
                if kind == "mesh" and not images_as_hull(mesh):
                    concave.append((len(image_names), mesh.copy().apply_transform(obstacle2world)))
                image_names.append(obstacle.name)
                image_hulls.append(mesh.convex_hull)
                image_frames.append(obstacle2world)
                image_planes.append(self._task_plane(mesh.convex_hull, obstacle2world))
                clutters.append(obstacle.clutter)
        for robot in self.robots.values():
            carries_camera = robot is self.camera_robot
            spec = next(r for r in self.scene.robots if r.name == robot.name)
            joints = robot.home if spec.joints is None else np.asarray(spec.joints, float)
            link2world = robot.link_frames(joints)[0]
            for shape in robot.shapes:
                if carries_camera and shape.link >= robot.n_static_links:
                    continue  # moving: see _init_moving
                name = f"{robot.name}.{shape.label}"
                shape2world = link2world[shape.link] @ shape.shape2link
                geometry = shape_geometry(shape.kind, shape.size, shape.mesh)
                if not carries_camera:  # the camera robot's base is in no collision test
                    environment.append((name, geometry, shape2world))
                mesh = link_shape_mesh(shape)
                if shape.kind == "mesh" and not images_as_hull(mesh):
                    world_mesh = mesh.copy().apply_transform(link2world[shape.link])
                    concave.append((len(image_names), world_mesh))
                image_names.append(name)
                image_hulls.append(mesh.convex_hull)
                image_frames.append(link2world[shape.link])
                image_planes.append(self._task_plane(mesh.convex_hull, link2world[shape.link]))
                clutters.append(True)
        self.environment = environment
        self.static_objects = ImageObjects.stack(image_names, image_hulls, image_frames)
        planes = np.array([np.append(n, o) for n, o in image_planes]).reshape(-1, 4)
        self.static_plane_normals, self.static_plane_offsets = planes[:, :3], planes[:, 3]
        self.static_clutters = np.array(clutters, dtype=bool)
        self.static_facets = Facets.of(concave)
        self.static_facet_normals, self.static_facet_offsets = triangle_planes(
            self.static_facets.triangles, self.task_vertices, *self.task_axes
        )

    def _task_plane(self, hull: trimesh.Trimesh, hull2world) -> tuple[np.ndarray, float]:
        """Plane separating the task's hull (negative side) from a fixed object's hull
        (positive side), by the separating axis theorem (exact, also for touching
        shapes such as a part resting on a table)."""
        vertices = transform_points(hull2world, np.asarray(hull.vertices, dtype=float))
        return polytope_plane(vertices, self.task_vertices, self.task_axes)

    # -- the moving camera robot ------------------------------------------------------
    def _init_moving(self) -> None:
        robot = self.camera_robot
        flange_link = robot.n_links - 1
        moving_shapes = [s for s in robot.shapes if s.link >= robot.n_static_links]
        names = [f"{robot.name}.{s.label}" for s in moving_shapes]
        self.moving_links = np.array([s.link for s in moving_shapes] + [flange_link], dtype=int)
        self.moving_shape2link = np.array([s.shape2link for s in moving_shapes] + [self.cam2flange])
        geometries = [shape_geometry(s.kind, s.size, s.mesh) for s in moving_shapes]
        body = shape_geometry("box", self.scene.camera.body)
        self.moving_geometries = [*geometries, body]
        # Moving shapes placed per query by own_task_plane (not the collision world's).
        self._moving_plane_objects = [placed_object(g) for g in self.moving_geometries]
        self.moving_names = [*names, CAMERA_BODY]
        # Own links as image objects, in link frames (the camera body is not projected).
        meshes = [link_shape_mesh(s) for s in moving_shapes]
        self.own_objects = ImageObjects.stack(names, [m.convex_hull for m in meshes])
        self.all_objects = self.static_objects + self.own_objects
        self.own_object_links = np.array([s.link for s in moving_shapes], dtype=int)
        self._own_vertex_links = self.own_object_links[self.own_objects.owner]
        self.own_facets = Facets.of(
            [
                (i, mesh)
                for i, (shape, mesh) in enumerate(zip(moving_shapes, meshes, strict=True))
                if shape.kind == "mesh" and not images_as_hull(mesh)
            ]
        )
        static_count = len(self.static_objects.names)
        self.concave = np.zeros(len(self.all_objects.names), dtype=bool)
        self.concave[self.static_facets.owner] = True
        self.concave[static_count + self.own_facets.owner] = True
        self.clutters = np.concatenate([self.static_clutters, np.ones(len(meshes), dtype=bool)])
        camera_body = LinkShape(flange_link, "box", self.scene.camera.body, self.cam2flange)
        shapes = [*moving_shapes, replace(camera_body, link_name=CAMERA_BODY)]
        allowed = allowed_pairs(self.scene, self.moving_names)
        candidate_pairs = [
            (i, j)
            for i, j in combinations(range(len(shapes)), 2)
            if not robot.touching_allowed(shapes[i], shapes[j])
            and frozenset((self.moving_names[i], self.moving_names[j])) not in allowed
        ]
        world = CollisionWorld(
            self.environment, list(zip(self.moving_names, self.moving_geometries, strict=True))
        )
        world.set_poses(self.moving2world(robot.link_frames(robot.home)[0]))
        touching_at_home = set(world.self_contacts(candidate_pairs))
        world.self_pairs = tuple(p for p in candidate_pairs if p not in touching_at_home)
        self.collision_world = world

    def moving2world(self, link2world: np.ndarray) -> np.ndarray:
        """(m, 4, 4) moving shape -> world from camera-robot link frames (n_links, 4, 4)."""
        return link2world[self.moving_links] @ self.moving_shape2link

    def own_vertices_world(self, link2world: np.ndarray) -> np.ndarray:
        """(N, 3) world vertices of the camera robot's moving link hulls (m)."""
        frames = link2world[self._own_vertex_links]
        return (
            np.einsum("nij,nj->ni", frames[:, :3, :3], self.own_objects.vertices) + frames[:, :3, 3]
        )

    def own_facets_world(self, link2world: np.ndarray, objects: np.ndarray) -> Facets:
        """World-frame facets of the own image objects ``objects`` (ascending indices
        into ``own_objects``) at camera-robot link frames (n_links, 4, 4); ``owner`` as
        in ``own_facets``. One matrix product per object, on its facets only."""
        own, triangle_parts, normal_parts = self.own_facets, [], []
        for index, (start, stop) in zip(objects, own.ranges_of(objects), strict=True):
            frame = link2world[self.own_object_links[index]]
            rotation = frame[:3, :3].T
            corners = own.triangles[start:stop].reshape(-1, 3) @ rotation + frame[:3, 3]
            triangle_parts.append(corners.reshape(-1, 3, 3))
            normal_parts.append(own.normals[start:stop] @ rotation)
        rows = own.rows_of(objects)
        if len(rows) == 0:
            return Facets.of([])
        triangles, normals = np.concatenate(triangle_parts), np.concatenate(normal_parts)
        return Facets(triangles, normals, own.closed[rows], own.owner[rows])

    def own_task_plane(self, index: int, link2world: np.ndarray) -> tuple[np.ndarray, float]:
        """Plane separating the task from own moving link ``index`` at ``link2world``."""
        shape2world = link2world[self.moving_links[index]] @ self.moving_shape2link[index]
        shape = self._moving_plane_objects[index]
        shape.setTransform(fcl_transform(shape2world))
        return separating_plane_of(self._task_object, shape, self.task_centre)


def allowed_pairs(scene: Scene, moving_names: list[str]) -> set[frozenset[str]]:
    """The scene's ``allowed_collisions`` as name pairs; SceneError for a name that is
    not one of the camera robot's moving shapes (``moving_names``)."""
    pairs = set()
    for index, pair in enumerate(scene.allowed_collisions):
        unknown = [name for name in pair if name not in moving_names]
        if unknown:
            known = ", ".join(dict.fromkeys(moving_names))
            raise SceneError(
                f"{unknown[0]!r} is not a moving shape of the camera robot; known: {known}",
                file=None if scene.source is None else str(scene.source),
                field=f"allowed_collisions.{index}",
            )
        pairs.add(frozenset(pair))
    return pairs


def closed_hull_triangles(vertices: np.ndarray) -> np.ndarray:
    """(F, 3) vertex indices of the triangulated convex hull of (v, 3) points (the scene
    model guarantees a task hull of nonzero volume)."""
    return np.asarray(ConvexHull(vertices).simplices, dtype=int)
