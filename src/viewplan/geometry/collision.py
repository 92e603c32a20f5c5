"""Collision and clearance queries with python-fcl.

The environment (obstacles, robots that do not move) lives in one
``fcl.DynamicAABBTreeCollisionManager`` built once; the moving shapes (the camera
robot's links and the camera body) live in a second manager whose transforms are
updated per query. Self-collision is checked only for the explicit moving pairs given.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import fcl
import numpy as np
import trimesh
from numpy.typing import ArrayLike

_PAIR_REQUEST = fcl.CollisionRequest()
"""Yes/no collision of one pair (fcl requests are read-only, so shared)."""
_CONTACT_REQUEST = fcl.CollisionRequest(num_max_contacts=1, enable_contact=True)
_NEAREST_POINTS_REQUEST = fcl.DistanceRequest(enable_nearest_points=True)


def shape_geometry(
    kind: str, size: Sequence[float], mesh: trimesh.Trimesh | None = None
) -> fcl.CollisionGeometry:
    """fcl geometry for a primitive or a mesh, in its own shape frame.

    Parameters
    ----------
    kind : ``"box"`` (size = full edges x, y, z), ``"cylinder"`` or ``"capsule"``
        (size = radius, length along local z; a capsule's length excludes its caps),
        ``"sphere"`` (size = radius,) or ``"mesh"`` (``mesh`` given). Metres.

    Returns
    -------
    fcl.CollisionGeometry
    """
    if kind == "box":
        return fcl.Box(*map(float, size))
    if kind == "cylinder":
        return fcl.Cylinder(float(size[0]), float(size[1]))
    if kind == "capsule":
        return fcl.Capsule(float(size[0]), float(size[1]))
    if kind == "sphere":
        return fcl.Sphere(float(size[0]))
    if kind == "mesh" and mesh is not None:
        return mesh_geometry(mesh)
    raise ValueError(f"unknown shape kind {kind!r} (or mesh missing)")


def mesh_geometry(mesh: trimesh.Trimesh) -> fcl.BVHModel:
    """fcl BVH model of a triangle mesh (vertices in metres)."""
    model = fcl.BVHModel()
    model.beginModel(len(mesh.vertices), len(mesh.faces))
    model.addSubModel(np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces, dtype=int))
    model.endModel()
    return model


def fcl_transform(a2world: np.ndarray) -> fcl.Transform:
    """fcl.Transform of a (4, 4) rigid transform."""
    return fcl.Transform(a2world[:3, :3], a2world[:3, 3])


def placed_object(
    geometry: fcl.CollisionGeometry, a2world: np.ndarray | None = None
) -> fcl.CollisionObject:
    """fcl object of ``geometry`` at ``a2world`` (4, 4) (identity when None; move it
    later with ``setTransform(fcl_transform(...))``)."""
    if a2world is None:
        return fcl.CollisionObject(geometry, fcl.Transform())
    return fcl.CollisionObject(geometry, fcl_transform(a2world))


@dataclass(frozen=True)
class CollisionReport:
    """Outcome of one collision query.

    colliding : any moving shape touches the environment or a checked self pair.
    pair : (moving shape, other shape) names of one colliding pair, or None.
    clearance : smallest moving-to-environment distance (m); 0 when colliding,
        ``inf`` when not computed or there is no environment.
    nearest : (moving shape, environment shape) names of the nearest pair, or None.
    """

    colliding: bool
    pair: tuple[str, str] | None
    clearance: float
    nearest: tuple[str, str] | None


class CollisionWorld:
    """Static environment plus named moving shapes.

    Parameters
    ----------
    environment : (name, geometry, shape2world (4, 4)) per fixed shape.
    moving : (name, geometry) per moving shape; poses are given per query.
    self_pairs : index pairs into ``moving`` to check against each other.
    """

    def __init__(
        self,
        environment: Sequence[tuple[str, fcl.CollisionGeometry, np.ndarray]],
        moving: Sequence[tuple[str, fcl.CollisionGeometry]],
        self_pairs: Sequence[tuple[int, int]] = (),
    ):
        self._names: dict[int, str] = {}
        self._environment = fcl.DynamicAABBTreeCollisionManager()
        self._env_objects = []
        for name, geometry, shape2world in environment:
            self._names[id(geometry)] = name
            self._env_objects.append(placed_object(geometry, shape2world))
        self._environment.registerObjects(self._env_objects)
        self._environment.setup()
        self._moving_names = [name for name, _ in moving]
        self._moving_ids = {id(geometry) for _, geometry in moving}
        self._moving_objects = []
        for name, geometry in moving:
            self._names[id(geometry)] = name
            self._moving_objects.append(placed_object(geometry))
        self._moving = fcl.DynamicAABBTreeCollisionManager()
        self._moving.registerObjects(self._moving_objects)
        self._moving.setup()
        self.self_pairs = tuple((int(i), int(j)) for i, j in self_pairs)

    def set_poses(self, moving2world: np.ndarray) -> None:
        """Place the moving shapes: (m, 4, 4) shape -> world, in ``moving`` order."""
        for obj, shape2world in zip(self._moving_objects, moving2world, strict=True):
            obj.setTransform(fcl_transform(shape2world))
        self._moving.update()

    def self_contacts(self, pairs: Sequence[tuple[int, int]]) -> list[tuple[int, int]]:
        """Those of ``pairs`` (indices into ``moving``) that touch at the current poses."""
        objects, request = self._moving_objects, _PAIR_REQUEST
        return [
            (i, j)
            for i, j in pairs
            if fcl.collide(objects[i], objects[j], request, fcl.CollisionResult())
        ]

    def check(self, moving2world: np.ndarray, *, with_clearance: bool = True) -> CollisionReport:
        """Collision (and clearance) of the moving shapes at ``moving2world`` (m, 4, 4)."""
        self.set_poses(moving2world)
        data = fcl.CollisionData(request=_CONTACT_REQUEST)
        self._environment.collide(self._moving, data, fcl.defaultCollisionCallback)
        if data.result.is_collision:
            contact = data.result.contacts[0]
            pair = self._ordered_pair(contact.o1, contact.o2)
            return CollisionReport(True, pair, 0.0, pair)
        for i, j in self.self_contacts(self.self_pairs):
            pair = (self._moving_names[i], self._moving_names[j])
            return CollisionReport(True, pair, 0.0, None)
        if not with_clearance or not self._env_objects:
            return CollisionReport(False, None, float("inf"), None)
        distance = fcl.DistanceData()
        self._environment.distance(self._moving, distance, fcl.defaultDistanceCallback)
        nearest = self._ordered_pair(distance.result.o1, distance.result.o2)
        return CollisionReport(False, None, max(float(distance.result.min_distance), 0.0), nearest)

    def _ordered_pair(
        self, geometry_a: fcl.CollisionGeometry, geometry_b: fcl.CollisionGeometry
    ) -> tuple[str, str]:
        """(moving name, environment name) of two fcl geometries."""
        name_a, name_b = self._names[id(geometry_a)], self._names[id(geometry_b)]
        return (name_a, name_b) if id(geometry_a) in self._moving_ids else (name_b, name_a)


def separating_plane(
    geometry_a: fcl.CollisionGeometry,
    a2world: np.ndarray,
    geometry_b: fcl.CollisionGeometry,
    b2world: np.ndarray,
    inside_a: ArrayLike,
) -> tuple[np.ndarray, float]:
    """A plane ``normal . x = offset`` with shape a on its negative side, b on its positive.

    Disjoint shapes: the perpendicular bisector of the nearest points. Touching or
    overlapping shapes: the plane through fcl's contact point with its contact normal
    (for two boxes resting on each other this is the shared face). fcl gives a zero
    contact normal for mesh pairs; then the normal points from ``inside_a`` to b's
    frame origin or, if that is ``inside_a`` too (e.g. shapes sharing a centre), to
    the contact point, through their midpoint; if even that coincides no direction
    is singled out and world +z is used.
    The plane is turned so that ``inside_a`` (a point inside shape a, world frame, m) is
    on the negative side: fcl reports mesh-primitive nearest points in either order.

    Returns
    -------
    normal : (3,) unit vector from a toward b.
    offset : float (m).
    """
    return separating_plane_of(
        placed_object(geometry_a, a2world), placed_object(geometry_b, b2world), inside_a
    )


def separating_plane_of(
    object_a: fcl.CollisionObject, object_b: fcl.CollisionObject, inside_a: ArrayLike
) -> tuple[np.ndarray, float]:
    """:func:`separating_plane` of two placed fcl objects (reusable across calls: set
    their transforms and ask again, without building new objects)."""
    b_origin = np.asarray(object_b.getTranslation(), dtype=float)
    result = fcl.DistanceResult()
    gap = fcl.distance(object_a, object_b, _NEAREST_POINTS_REQUEST, result)
    inside_a = np.asarray(inside_a, dtype=float)
    candidates = []  # (normal, point on the plane), best first
    contacts = fcl.CollisionResult()
    if gap > 1e-9:
        point_a, point_b = (np.asarray(p, dtype=float) for p in result.nearest_points)
        candidates.append((point_b - point_a, 0.5 * (point_a + point_b)))
    elif fcl.collide(object_a, object_b, _CONTACT_REQUEST, contacts):
        contact = contacts.contacts[0]
        position = np.asarray(contact.pos, dtype=float)
        candidates.append((np.asarray(contact.normal, dtype=float), position))
        candidates.append((b_origin - inside_a, 0.5 * (inside_a + b_origin)))
        candidates.append((position - inside_a, 0.5 * (inside_a + position)))
    else:
        candidates.append((b_origin - inside_a, 0.5 * (inside_a + b_origin)))
    candidates.append((np.array([0.0, 0.0, 1.0]), inside_a))
    normal, point = next(
        (direction, point)
        for direction, point in candidates
        if np.all(np.isfinite(direction))
        and np.all(np.isfinite(point))
        and np.linalg.norm(direction) > 1e-9
    )
    normal = normal / np.linalg.norm(normal)
    offset = float(normal @ point)
    if normal @ inside_a > offset:
        normal, offset = -normal, -offset
    return normal, offset
