"""separating_plane when fcl gives no contact normal (mesh pairs) for overlapping
shapes: a finite unit normal, no RuntimeWarning (it used to divide 0 by 0)."""

from __future__ import annotations

import warnings

import fcl
import numpy as np
import pytest
import trimesh

from viewplan.geometry.collision import fcl_transform, mesh_geometry, separating_plane


def contact_position(geometry_a, a2world, geometry_b, b2world):
    """fcl's contact point and normal of two overlapping shapes."""
    contacts = fcl.CollisionResult()
    request = fcl.CollisionRequest(num_max_contacts=1, enable_contact=True)
    objects = [
        fcl.CollisionObject(g, fcl_transform(t))
        for g, t in ((geometry_a, a2world), (geometry_b, b2world))
    ]
    assert fcl.collide(*objects, request, contacts)
    return np.asarray(contacts.contacts[0].pos), np.asarray(contacts.contacts[0].normal)


def plane_without_warnings(*args):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return separating_plane(*args)


def test_concentric_box_and_mesh_box_get_a_unit_normal_through_the_contact():
    box, mesh_box, identity = fcl.Box(1, 1, 1), mesh_geometry(trimesh.creation.box()), np.eye(4)
    position, fcl_normal = contact_position(box, identity, mesh_box, identity)
    assert np.linalg.norm(fcl_normal) < 1e-9  # the case that used to give 0 / 0
    normal, offset = plane_without_warnings(box, identity, mesh_box, identity, (0, 0, 0))
    # Centres coincide, so the contact point gives the direction: from the inside
    # point (the origin) toward it, the plane through the midpoint.
    expected = position / np.linalg.norm(position)
    np.testing.assert_allclose(normal, expected, atol=1e-12)
    assert offset == pytest.approx(np.linalg.norm(position) / 2, abs=1e-12)
    assert offset > normal @ np.zeros(3)  # the inside point is on a's (negative) side
