"""Collision primitives sit on the links they belong to."""

from __future__ import annotations

import numpy as np
from tests.robots.helpers import REPO, random_joints

from viewplan.robots import build_robot
from viewplan.scene.io import load_scene

D3 = 0.15005


def capsule_ends(link2world, shape):
    """(n, 2, 3) world end points of a capsule/cylinder axis over configurations."""
    shape2world = link2world[:, shape.link] @ shape.shape2link
    half = 0.5 * shape.size[1] * shape2world[:, :3, 2]
    return np.stack([shape2world[:, :3, 3] - half, shape2world[:, :3, 3] + half], axis=1)


def test_puma_arm_capsules_span_their_links(puma):
    link2world = puma.link_frames(random_joints(puma, 30, np.random.default_rng(0)))
    by_link = {shape.link: shape for shape in puma.shapes}
    # Upper arm: from the shoulder axis point at offset d3 to the elbow axis point.
    shoulder = link2world[:, 1, :3, 3] + D3 * link2world[:, 1, :3, 2]
    elbow = link2world[:, 2, :3, 3] + D3 * link2world[:, 2, :3, 2]
    ends = capsule_ends(link2world, by_link[2])
    np.testing.assert_allclose(ends[:, 0], shoulder, atol=1e-12)
    np.testing.assert_allclose(ends[:, 1], elbow, atol=1e-12)
    # Forearm: from the frame-3 origin to the wrist centre (frame 4 origin).
    ends = capsule_ends(link2world, by_link[3])
    np.testing.assert_allclose(ends[:, 0], link2world[:, 3, :3, 3], atol=1e-12)
    np.testing.assert_allclose(ends[:, 1], link2world[:, 4, :3, 3], atol=1e-12)
    # Wrist: from the wrist centre to the flange.
    ends = capsule_ends(link2world, by_link[5])
    np.testing.assert_allclose(ends[:, 1], link2world[:, 6, :3, 3], atol=1e-12)


def test_puma_shapes_are_valid(puma):
    assert {shape.kind for shape in puma.shapes} <= {"capsule", "cylinder"}
    for shape in puma.shapes:
        assert 0 <= shape.link < puma.n_links
        assert all(size > 0 for size in shape.size)
        rotation = shape.shape2link[:3, :3]
        np.testing.assert_allclose(rotation @ rotation.T, np.eye(3), atol=1e-12)
        assert np.linalg.det(rotation) > 0


def test_example_scene_builds_the_urdf_arm():
    scene = load_scene(REPO / "examples" / "inspection_urdf.yaml")
    robot = build_robot(scene.camera_robot(), scene)
    assert robot.dof == 6 and robot.link_names[-1] == "tool0"
    np.testing.assert_allclose(robot.base2world[:3, 3], scene.camera_robot().base.xyz)
