"""Reading a URDF as published: strict parsing, checked numbers, the kinematic tree.

Rules (also in docs/scene-format.md):

* The file must be well-formed XML with one ``<robot>``; links and joints form one
  tree (one root link, every other link the child of exactly one joint, no cycle).
  Every number used (origins, axes, limits, shape sizes, mesh scales) is finite, and
  shape sizes are positive.
* The **chain** runs from the root link to the flange: ``flange_link`` if given, else
  the default flange: (1) the arm's end is the child link of the moving joint with
  the most moving joints from the root (ties: first in the file), where a hand's
  fingers (moving joints that share their parent link with another moving joint)
  do not count; (2) if a link named ``tool0`` (the ROS-Industrial tool flange, z
  out) rides on the arm's end through fixed joints, it is the flange; (3) else the
  flange is the arm's end, followed along fixed joints while a link has exactly one
  child (a tool plate, a bracket; not past a branch such as a hand with fingers).
  Chain joints may be revolute, continuous, prismatic or fixed, and at least one
  must move. (Without any moving joint: the deepest leaf, and an error.)
* Links **off the chain** (tool plates, camera brackets, fixed grippers, the fingers
  of a hand) ride rigidly with the chain link they hang from, their own joints frozen
  at 0 (clipped into the joint limits); their collision shapes belong to that chain
  link's rigid body but keep their own link name.
* Chain links before the first moving joint (``world`` -> ``base_link`` -> ...) are
  static with the base.
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yourdfpy

from viewplan.errors import SceneError
from viewplan.robots.xml import read_xml

MOVING_JOINT_TYPES = ("revolute", "continuous", "prismatic")
SUPPORTED_JOINT_TYPES = (*MOVING_JOINT_TYPES, "fixed")


@dataclass(frozen=True)
class ChainJoint:
    """One joint of the serial chain.

    Parameters
    ----------
    name : URDF joint name.
    kind : ``"revolute"``, ``"prismatic"`` or ``"fixed"`` (continuous -> revolute).
    child2joint_zero : (4, 4) the joint ``origin`` (child -> parent at q = 0).
    axis : (3,) unit axis in the child frame.
    continuous : True for a URDF ``continuous`` joint.
    """

    name: str
    kind: str
    child2joint_zero: np.ndarray
    axis: np.ndarray
    continuous: bool = False


def load_urdf(path: Path) -> yourdfpy.URDF:
    """Parse ``path`` strictly (see :func:`viewplan.robots.xml.read_xml`), check its
    numbers and tree; no scene graphs, no meshes loaded."""
    data, root = read_xml(path, "URDF")
    file = str(path)
    if root.tag != "robot":
        raise SceneError(f"URDF root element is <{root.tag}>, not <robot>", file=file, field="urdf")
    try:
        urdf = yourdfpy.URDF.load(
            io.BytesIO(data),
            build_scene_graph=False,
            build_collision_scene_graph=False,
            load_meshes=False,
            load_collision_meshes=False,
        )
    except Exception as error:  # yourdfpy raises many types for a bad file
        message = " ".join(str(error).split()) or type(error).__name__
        raise SceneError(f"cannot read URDF: {message}", file=file, field="urdf") from None
    check_tree(urdf, file)
    check_numbers(urdf, file)
    return urdf


def check_tree(urdf: yourdfpy.URDF, file: str) -> None:
    """SceneError unless the links and joints form one tree."""
    links = [link.name for link in urdf.robot.links]
    if not links:
        raise SceneError("the URDF has no links", file=file, field="urdf")
    if len(set(links)) != len(links):
        duplicate = next(name for name in links if links.count(name) > 1)
        raise SceneError(f"link {duplicate!r} is defined twice", file=file, field="urdf")
    known, parent_of = set(links), {}
    for joint in urdf.robot.joints:
        for end in (joint.parent, joint.child):
            if end not in known:
                raise SceneError(
                    f"joint {joint.name!r} names an undefined link {end!r}",
                    file=file,
                    field=f"joints.{joint.name}",
                )
        if joint.child in parent_of:
            raise SceneError(
                f"link {joint.child!r} is the child of two joints", file=file, field="urdf"
            )
        parent_of[joint.child] = joint.parent
    roots = [name for name in links if name not in parent_of]
    if len(roots) != 1:
        detail = "a cycle of joints" if not roots else f"{len(roots)} root links {roots[:4]}"
        raise SceneError(f"the URDF links do not form one tree ({detail})", file=file, field="urdf")
    children: dict[str, list[str]] = {}
    for child, parent in parent_of.items():
        children.setdefault(parent, []).append(child)
    reached, pending = {roots[0]}, [roots[0]]
    while pending:  # with one parent per link, links off the root's tree form cycles
        for child in children.get(pending.pop(), ()):
            reached.add(child)
            pending.append(child)
    if len(reached) != len(links):
        raise SceneError(
            "the URDF links do not form one tree (a cycle of joints)", file=file, field="urdf"
        )


def _finite(values, what: str, file: str, field: str, positive: bool = False) -> None:
    array = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(array)) or (positive and not np.all(array > 0)):
        rule = "finite and positive" if positive else "finite"
        raise SceneError(
            f"{what} must be {rule}, got {np.array2string(array.ravel(), separator=' ')}",
            file=file,
            field=field,
        )


def check_numbers(urdf: yourdfpy.URDF, file: str) -> None:
    """SceneError unless every origin, axis, limit and shape size is finite (sizes > 0)."""
    for joint in urdf.robot.joints:
        field = f"joints.{joint.name}"
        if joint.origin is not None:
            _finite(joint.origin, f"joint {joint.name!r} origin", file, f"{field}.origin")
        if joint.axis is not None:
            _finite(joint.axis, f"joint {joint.name!r} axis", file, f"{field}.axis")
        limit = joint.limit
        if limit is not None:
            for bound in (limit.lower, limit.upper):
                if bound is not None and math.isnan(float(bound)):
                    raise SceneError(
                        f"joint {joint.name!r} limit is NaN", file=file, field=f"{field}.limit"
                    )
    for link in urdf.robot.links:
        for index, collision in enumerate(link.collisions):
            field = f"links.{link.name}.collision.{index}"
            what = f"link {link.name!r} collision"
            if collision.origin is not None:
                _finite(collision.origin, f"{what} origin", file, f"{field}.origin")
            geometry = collision.geometry
            if geometry.box is not None:
                _finite(geometry.box.size, f"{what} box size", file, field, positive=True)
            elif geometry.cylinder is not None:
                sizes = (geometry.cylinder.radius, geometry.cylinder.length)
                _finite(sizes, f"{what} cylinder radius and length", file, field, positive=True)
            elif geometry.sphere is not None:
                _finite(geometry.sphere.radius, f"{what} sphere radius", file, field, positive=True)
            elif geometry.mesh is not None and geometry.mesh.scale is not None:
                _finite(geometry.mesh.scale, f"{what} mesh scale", file, field, positive=True)


TOOL_FRAME = "tool0"
"""The ROS-Industrial name of the tool-flange frame (z out of the flange): preferred as
the default flange where it rides on the arm's last moving link."""


def default_flange(urdf: yourdfpy.URDF) -> str:
    """The default flange link (rule in the module docstring)."""
    joint_to_child = {joint.child: joint for joint in urdf.robot.joints}
    children: dict[str, list] = {}
    for joint in urdf.robot.joints:
        children.setdefault(joint.parent, []).append(joint)

    def moving(joint) -> bool:
        return joint.type in MOVING_JOINT_TYPES

    def finger(joint) -> bool:  # one of several moving joints on one link: a hand's
        return moving(joint) and sum(map(moving, children[joint.parent])) > 1

    def arm_joints(link: str) -> int:
        count = 0
        while link in joint_to_child:
            joint = joint_to_child[link]
            count += moving(joint) and not finger(joint)
            link = joint.parent
        return count

    ends = [joint.child for joint in urdf.robot.joints if moving(joint) and not finger(joint)]
    if not ends:  # no arm: the deepest leaf (chain_to_tip then says what is wrong)
        leaves = [link.name for link in urdf.robot.links if link.name not in children]
        return max(leaves, key=lambda leaf: len(chain_links(urdf, leaf)))
    link = max(ends, key=arm_joints)  # first in file among equals
    rigid, pending = [], [link]
    while pending:  # links riding rigidly on the arm's end
        for joint in children.get(pending.pop(), ()):
            if joint.type == "fixed":
                rigid.append(joint.child)
                pending.append(joint.child)
    if TOOL_FRAME in rigid:
        return TOOL_FRAME
    while len(children.get(link, ())) == 1 and children[link][0].type == "fixed":
        link = children[link][0].child
    return link


def chain_links(urdf: yourdfpy.URDF, tip: str) -> list[str]:
    """Links from the root to ``tip``."""
    joint_to_child = {joint.child: joint for joint in urdf.robot.joints}
    links = [tip]
    while links[-1] in joint_to_child:
        links.append(joint_to_child[links[-1]].parent)
    return links[::-1]


def chain_to_tip(urdf: yourdfpy.URDF, flange_link: str | None, file: str) -> list:
    """The URDF joints from the root to ``flange_link`` (default: :func:`default_flange`).

    Raises SceneError for an unknown ``flange_link`` (listing the default chain's
    links) and for a chain without a movable joint.
    """
    joint_to_child = {joint.child: joint for joint in urdf.robot.joints}
    if flange_link is None:
        flange_link = default_flange(urdf)
    elif flange_link not in urdf.link_map:
        chain = ", ".join(chain_links(urdf, default_flange(urdf)))
        raise SceneError(
            f"flange_link {flange_link!r} is not a link of the URDF; the chain's links: {chain}",
            file=file,
            field="flange_link",
        )
    joints: list = []
    link = flange_link
    while link in joint_to_child:
        joints.append(joint_to_child[link])
        link = joint_to_child[link].parent
    joints = joints[::-1]
    for joint in joints:
        chain_joint(joint, file)  # unsupported types are named before "no movable joint"
    if not any(joint.type in MOVING_JOINT_TYPES for joint in joints):
        raise SceneError(
            f"the URDF has no movable joint (revolute, continuous or prismatic) between its "
            f"root {link!r} and the flange {flange_link!r}",
            file=file,
            field="urdf",
        )
    return joints


def chain_joint(joint, file: str) -> ChainJoint:
    """Check one chain joint and convert it."""
    if joint.type not in SUPPORTED_JOINT_TYPES:
        raise SceneError(
            f"joint {joint.name!r} of type {joint.type!r} is not supported on the chain "
            f"({', '.join(SUPPORTED_JOINT_TYPES)})",
            file=file,
            field=f"joints.{joint.name}",
        )
    if joint.mimic is not None:
        raise SceneError(
            f"mimic joint {joint.name!r} is not supported on the chain",
            file=file,
            field=f"joints.{joint.name}",
        )
    axis = np.array([1.0, 0.0, 0.0]) if joint.axis is None else np.asarray(joint.axis, float)
    axis_length = np.linalg.norm(axis)
    if joint.type in MOVING_JOINT_TYPES and not axis_length > 1e-12:
        raise SceneError(
            f"joint {joint.name!r} has a zero axis {axis.tolist()}",
            file=file,
            field=f"joints.{joint.name}.axis",
        )
    origin = np.eye(4) if joint.origin is None else np.asarray(joint.origin, float)
    kind = "revolute" if joint.type == "continuous" else joint.type
    unit_axis = axis / axis_length if axis_length > 0 else axis
    return ChainJoint(joint.name, kind, origin, unit_axis, joint.type == "continuous")


def joint_limits_of(joints: list, file: str) -> np.ndarray:
    """(dof, 2) limits of the moving chain joints (rad or m): continuous joints one turn
    each way (+-2 pi); for revolute and prismatic joints a missing ``lower`` or
    ``upper`` (or ``<limit>``) is 0, as in the URDF specification, and lower < upper
    is required; an infinite bound is cut to +-2 pi (revolute) or refused (prismatic)."""
    limits = []
    for joint in joints:
        if joint.type not in MOVING_JOINT_TYPES:
            continue
        if joint.type == "continuous":
            limits.append((-2 * np.pi, 2 * np.pi))
            continue
        limit = joint.limit
        lower = 0.0 if limit is None or limit.lower is None else float(limit.lower)
        upper = 0.0 if limit is None or limit.upper is None else float(limit.upper)
        if joint.type == "revolute":
            lower, upper = max(lower, -2 * np.pi), min(upper, 2 * np.pi)
        if not (np.isfinite(lower) and np.isfinite(upper) and lower < upper):
            raise SceneError(
                f"{joint.type} joint {joint.name!r} needs limit lower < upper, both finite, "
                f"got [{lower}, {upper}] (a missing bound is 0)",
                file=file,
                field=f"joints.{joint.name}.limit",
            )
        limits.append((lower, upper))
    return np.array(limits, dtype=float).reshape(-1, 2)


def frozen_joint2parent(joint) -> np.ndarray:
    """(4, 4) child -> parent of an off-chain joint frozen at 0 clipped into its limits
    (fixed, floating and planar joints: the origin alone)."""
    origin = np.eye(4) if joint.origin is None else np.asarray(joint.origin, float)
    if joint.type not in MOVING_JOINT_TYPES or joint.axis is None:
        return origin
    limit = joint.limit
    low = -np.inf if limit is None or limit.lower is None else float(limit.lower)
    high = np.inf if limit is None or limit.upper is None else float(limit.upper)
    value = 0.0 if joint.type == "continuous" else float(np.clip(0.0, low, high))
    axis = np.asarray(joint.axis, float)
    axis = axis / max(np.linalg.norm(axis), 1e-12)
    motion = np.eye(4)
    if joint.type == "prismatic":
        motion[:3, 3] = value * axis
    else:
        cross = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
        motion[:3, :3] = np.eye(3) + np.sin(value) * cross + (1 - np.cos(value)) * cross @ cross
    return origin @ motion


def attachments(urdf: yourdfpy.URDF, chain_links: list[str]) -> dict[str, tuple[int, np.ndarray]]:
    """Every link -> (index of the chain link it rides with, (4, 4) link -> that chain
    link's frame); chain links map to themselves with the identity."""
    children: dict[str, list] = {}
    for joint in urdf.robot.joints:
        children.setdefault(joint.parent, []).append(joint)
    found = {name: (i, np.eye(4)) for i, name in enumerate(chain_links)}
    pending = [chain_links[0]]  # walk the tree from the root (iteratively: no recursion)
    while pending:
        link = pending.pop()
        frame, link2frame = found[link]
        for joint in children.get(link, ()):
            if joint.child not in found:
                found[joint.child] = (frame, link2frame @ frozen_joint2parent(joint))
            pending.append(joint.child)
    return found
