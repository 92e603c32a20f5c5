from __future__ import annotations

import fcl
import numpy as np
import pytest
import trimesh

from viewplan.geometry.collision import (
    CollisionWorld,
    mesh_geometry,
    separating_plane,
    shape_geometry,
)
from viewplan.geometry.transforms import make_transform


def at(x, y=0.0, z=0.0):
    return make_transform(None, (x, y, z))


@pytest.fixture
def world():
    environment = [("wall", fcl.Box(0.2, 2.0, 2.0), at(1.0)), ("ball", fcl.Sphere(0.1), at(-1.0))]
    moving = [
        ("probe", shape_geometry("sphere", (0.05,))),
        ("rod", shape_geometry("capsule", (0.02, 0.2))),
    ]
    return CollisionWorld(environment, moving)


def test_collision_names_the_pair(world):
    report = world.check(np.stack([at(0.95), at(0.0, 5.0)]))
    assert report.colliding
    assert report.pair == ("probe", "wall")


def test_clearance_is_the_nearest_gap(world):
    # probe surface at x = 0.55, wall face at x = 0.9: gap 0.35; rod far away.
    report = world.check(np.stack([at(0.5), at(0.0, 5.0)]))
    assert not report.colliding
    assert report.clearance == pytest.approx(0.35, abs=1e-6)
    assert report.nearest == ("probe", "wall")


def test_self_pairs_only_when_listed():
    moving = [("a", fcl.Sphere(0.1)), ("b", fcl.Sphere(0.1))]
    overlapping = np.stack([at(0.0), at(0.05)])
    assert not CollisionWorld([], moving).check(overlapping).colliding
    report = CollisionWorld([], moving, self_pairs=[(0, 1)]).check(overlapping)
    assert report.colliding and report.pair == ("a", "b")


@pytest.mark.parametrize("b_is_mesh", [False, True])
def test_separating_plane_disjoint_and_touching(b_is_mesh):
    unit = mesh_geometry(trimesh.creation.box()) if b_is_mesh else fcl.Box(1, 1, 1)
    a = (fcl.Box(1, 1, 1), at(0), unit)
    normal, offset = separating_plane(a[0], a[1], a[2], at(0, 0, 2.0), (0, 0, 0))
    np.testing.assert_allclose(normal, [0, 0, 1], atol=1e-9)
    assert offset == pytest.approx(1.0)  # midway between z = 0.5 and z = 1.5
    normal, offset = separating_plane(a[0], a[1], a[2], at(0, 0, -1.0), (0, 0, 0))
    np.testing.assert_allclose(normal, [0, 0, -1], atol=1e-9)
    assert offset == pytest.approx(0.5)  # the shared face z = -0.5
