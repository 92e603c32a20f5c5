"""The view-test interface, its result type, and the per-candidate context.

A view test looks at one aspect of a candidate camera pose and returns a nonnegative
badness: 0 is ideal, 1 is marginal, larger is worse (paper section 4). The evaluator
weights and sums them like chi-square terms.

Tests that are cheap and need no polygons (``kinematics`` ... ``task_view``) implement
:meth:`ViewTest.measure` on a :class:`CandidateBatch` of many poses at once, so the
single and the batch evaluation share one implementation.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Any, ClassVar, cast

import numpy as np

from viewplan.geometry.polygons import polygon_area
from viewplan.geometry.projection import outline_polygon, task_outlines

if TYPE_CHECKING:
    import shapely

    from viewplan.evaluation.workcell import Workcell


@dataclass(frozen=True)
class TestResult:
    """badness : >= 0, unweighted (0 ideal, 1 marginal). detail : JSON-ready facts,
    except for geometries (shapely, or lazy
    :class:`~viewplan.geometry.polygons.PolygonUnion`), which :meth:`Evaluation.to_dict`
    converts."""

    __test__ = False  # not a pytest test class

    badness: float
    detail: dict[str, Any] = field(default_factory=dict)


class ViewTest:
    """Base of every view test.

    Subclasses register with ``@register(name)`` (:mod:`viewplan.evaluation.registry`,
    which sets ``name`` and holds the cascade order) and implement :meth:`__call__`;
    vectorised tests implement :meth:`measure` instead and inherit ``__call__``.
    """

    name: ClassVar[str]
    vectorised: ClassVar[bool] = False
    binary: ClassVar[bool] = False
    """True for the pass/fail tests (kinematics, workspace, collision) whose reaching
    ``settings.infeasible`` makes a candidate infeasible; the others only score."""
    uses_joints: ClassVar[bool] = False
    """True for tests that look at the camera robot's links (rerun if the collision
    stage settles on another IK branch than the one they saw)."""

    def __init__(self, workcell: Workcell):
        self.workcell = workcell
        self.weight = float(workcell.settings.weights.get(self.name, 1.0))

    def measure(self, batch: CandidateBatch) -> dict[str, np.ndarray]:
        """(n,) arrays for n candidates, including ``"badness"``."""
        raise NotImplementedError

    def __call__(self, context: Context) -> TestResult:
        return self.result_at(self.measure(context.batch), 0)

    @staticmethod
    def result_at(measured: dict[str, np.ndarray], index: int) -> TestResult:
        """Candidate ``index``'s :class:`TestResult` from :meth:`measure` arrays."""
        detail = {key: float(values[index]) for key, values in measured.items()}
        return TestResult(detail.pop("badness"), detail)


class CandidateBatch:
    """n candidate camera poses and the task seen from each, computed on demand.

    Parameters
    ----------
    workcell : the static scene data.
    cam2world : (n, 4, 4).
    """

    def __init__(self, workcell: Workcell, cam2world: np.ndarray):
        self.workcell = workcell
        self.cam2world = np.asarray(cam2world, dtype=float).reshape(-1, 4, 4)

    def __len__(self) -> int:
        return len(self.cam2world)

    @cached_property
    def camera_position(self) -> np.ndarray:
        """(n, 3) camera centres in the world (m)."""
        return self.cam2world[:, :3, 3]

    @cached_property
    def optical_axis(self) -> np.ndarray:
        """(n, 3) unit optical axes (camera +z) in the world."""
        return self.cam2world[:, :3, 2]

    @cached_property
    def task_cam(self) -> np.ndarray:
        """(n, v, 3) task vertices in each camera frame (m)."""
        offsets = self.workcell.task_vertices[None] - self.camera_position[:, None]
        return offsets @ self.cam2world[:, :3, :3]

    @cached_property
    def task_depth_range(self) -> tuple[np.ndarray, np.ndarray]:
        """(n,), (n,) nearest and farthest task vertex depth along the optical axis (m)."""
        depths = self.task_cam[..., 2]
        return depths.min(axis=1), depths.max(axis=1)

    @cached_property
    def to_aim_point(self) -> np.ndarray:
        """(n, 3) vectors camera centre -> the task's aim point (m)."""
        return self.workcell.aim_point[None] - self.camera_position

    @cached_property
    def to_task_origin(self) -> np.ndarray:
        """(n, 3) vectors camera centre -> task origin (m)."""
        return self.workcell.task_origin[None] - self.camera_position


class Context:
    """Everything known about one candidate, shared by the tests and filled lazily.

    Attributes
    ----------
    cam2world, flange2world : (4, 4), or None until kinematics fills them in.
    branches : (k, dof) IK solutions within limits, nearest home first (may be empty).
    joints : (dof,) the chosen configuration, or None if unreachable.
    """

    def __init__(self, workcell: Workcell, cam2world=None, flange2world=None, joints=None):
        self.workcell = workcell
        self.cam2world = None if cam2world is None else np.asarray(cam2world, dtype=float)
        self.flange2world = None if flange2world is None else np.asarray(flange2world, float)
        self.joints = None if joints is None else np.asarray(joints, dtype=float)
        self.branches = np.empty((0, workcell.camera_robot.dof))
        self._shared: dict[str, Any] = {}
        self._shared_joints: np.ndarray | None = None

    def shared(self, key: str, compute: Callable[[Context], Any]) -> Any:
        """``compute(self)``, computed once per candidate (and per joints) and shared
        between tests."""
        if key not in self._shared:
            self._shared[key] = compute(self)
            self._shared_joints = self.joints
        return self._shared[key]

    def share(self, key: str, value: Any) -> None:
        """Give the shared result ``key``, computed elsewhere for the current joints."""
        self._shared[key] = value
        self._shared_joints = self.joints

    def joints_changed(self) -> bool:
        """Whether :attr:`joints` changed since the shared results were computed."""
        seen = self._shared_joints
        if not self._shared or (seen is None and self.joints is None):
            return False
        return seen is None or self.joints is None or not np.array_equal(seen, self.joints)

    def forget_shared(self) -> None:
        """Drop the shared results (after the joints changed)."""
        self._shared.clear()

    @property
    def _pose(self) -> np.ndarray:
        """:attr:`cam2world` once known (the camera tests run after kinematics set it)."""
        return cast(np.ndarray, self.cam2world)

    @cached_property
    def batch(self) -> CandidateBatch:
        """This candidate as a batch of one (for the vectorised tests)."""
        return CandidateBatch(self.workcell, self._pose[None])

    @cached_property
    def world2cam(self) -> np.ndarray:
        """(4, 4) world -> camera (the rigid inverse of :attr:`cam2world`)."""
        rotation = self._pose[:3, :3].T
        world2cam = np.eye(4)
        world2cam[:3, :3] = rotation
        world2cam[:3, 3] = -rotation @ self._pose[:3, 3]
        return world2cam

    @cached_property
    def task_cam(self) -> np.ndarray:
        """(v, 3) task vertices in the camera frame (m); set by ``evaluate_many`` from
        its batch."""
        cam2world = self._pose
        return (self.workcell.task_vertices - cam2world[:3, 3]) @ cam2world[:3, :3]

    @cached_property
    def task_outlines(self) -> tuple[np.ndarray, np.ndarray]:
        """(m, 2) counter-clockwise task convex hull image (pixels), near-plane clipped
        (m < 3: nothing of it in front), and (p, 2) its part inside the image; set by
        ``evaluate_many`` from its batch."""
        workcell = self.workcell
        whole, visible = task_outlines(
            self.task_cam[None], workcell.camera_matrix, workcell.z_near, workcell.image_size
        )
        return whole[0], visible[0]

    @cached_property
    def task_areas(self) -> tuple[float, float]:
        """Areas (pixels^2) of :attr:`task_outline` and :attr:`visible_task_outline`;
        set by ``evaluate_many`` from its batch."""
        return polygon_area(self.task_outline), polygon_area(self.visible_task_outline)

    @property
    def task_outline(self) -> np.ndarray:
        """(m, 2) the task's image, not image clipped (see :attr:`task_outlines`)."""
        return self.task_outlines[0]

    @property
    def visible_task_outline(self) -> np.ndarray:
        """(p, 2) the part of :attr:`task_outline` inside the image (pixels)."""
        return self.task_outlines[1]

    @property
    def task_polygon(self) -> shapely.Polygon:
        """:attr:`task_outline` as a shapely polygon (for drawing and checks)."""
        return outline_polygon(self.task_outline)

    @property
    def visible_task_polygon(self) -> shapely.Polygon:
        """:attr:`visible_task_outline` as a shapely polygon."""
        return outline_polygon(self.visible_task_outline)

    @cached_property
    def branch_link2world(self) -> np.ndarray:
        """(k, n_links, 4, 4) camera-robot link frames of every IK branch."""
        return self.workcell.camera_robot.link_frames(self.branches)

    def link2world(self) -> np.ndarray | None:
        """(n_links, 4, 4) camera-robot link frames at :attr:`joints`, or None."""
        if self.joints is None:
            return None
        for branch, link2world in zip(self.branches, self.branch_link2world, strict=True):
            if np.array_equal(branch, self.joints):
                return link2world
        return self.workcell.camera_robot.link_frames(self.joints)[0]
