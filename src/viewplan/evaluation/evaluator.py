"""The view-pose evaluator: the cascade of view tests with early discard (paper sec. 4).

Tests run in the registry's cascade order (cheapest first,
:mod:`viewplan.evaluation.registry`); weighted badnesses are summed like chi-square
terms. As soon as the running sum exceeds ``settings.cutoff`` the candidate is discarded
(unless ``full=True``), and the evaluation says at which test.

IK branches: the image tests see the camera robot at the branch nearest home; the
collision stage tries branches in that order and keeps the first collision-free one.
If that is another branch, occlusion and clutter are re-run for it, so an evaluation
always describes the joints it reports, and the cut-off is judged on the re-run sums.

Feasibility is decided by the binary tests alone (``ViewTest.binary``: kinematics,
workspace, collision); the other tests only score.

Three entry points: :meth:`Evaluator.evaluate` (one candidate, any space),
:meth:`Evaluator.evaluate_many` (many ``cam2world``; the cheap stages and IK run
vectorised first, results equal to ``evaluate``) and :meth:`Evaluator.evaluate_batch`
(the cheap stages only, fully vectorised, for screening).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, field
from typing import Any, cast

import numpy as np
import shapely

from viewplan.errors import ViewplanValueError
from viewplan.evaluation.base import CandidateBatch, Context, TestResult, ViewTest
from viewplan.evaluation.kinematics import Kinematics
from viewplan.evaluation.overlap import image_overlaps
from viewplan.evaluation.registry import view_tests
from viewplan.evaluation.workcell import Workcell
from viewplan.geometry.projection import task_outlines
from viewplan.robots import RobotModel, build_robot
from viewplan.scene.model import Scene


@dataclass
class Evaluation:
    """One evaluated candidate.

    badness : total weighted badness (0 ideal; a failed binary test alone adds
        ``settings.infeasible``, but scoring tests can sum past it too).
    breakdown : test name -> weighted badness, for the tests that ran, in order.
    feasible : every binary test (kinematics, workspace, collision; ``ViewTest.binary``)
        ran and none returned ``settings.infeasible``; the scoring tests never decide it.
        A candidate discarded before the last binary test ran is reported infeasible
        (unknown).
    discarded_at : the test after which the running sum passed the cut-off, or None.
        After a change of IK branch (see above) the cut-off is judged on the re-run
        sums.
    joints : (dof,) chosen configuration, or None if unreachable.
    cam2world, flange2world : (4, 4).
    worst_occluder : name of the object hiding most of the task, or None.
    details : test name -> that test's detail dict.
    """

    badness: float
    breakdown: dict[str, float]
    feasible: bool
    discarded_at: str | None
    joints: np.ndarray | None
    cam2world: np.ndarray
    flange2world: np.ndarray
    worst_occluder: str | None = None
    details: dict[str, dict[str, Any]] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready: arrays as lists, polygons as coordinate lists, inf as None."""
        return _json_ready(
            {
                "badness": self.badness,
                "breakdown": self.breakdown,
                "feasible": self.feasible,
                "discarded_at": self.discarded_at,
                "joints": self.joints,
                "cam2world": self.cam2world,
                "flange2world": self.flange2world,
                "worst_occluder": self.worst_occluder,
                "details": self.details,
            }
        )


class Evaluator:
    """Evaluates camera poses of ``scene``.

    Parameters
    ----------
    scene : the validated scene.
    robots : robot name -> model; default builds every scene robot.
    """

    def __init__(self, scene: Scene, robots: dict[str, RobotModel] | None = None):
        if robots is None:
            robots = {spec.name: build_robot(spec, scene) for spec in scene.robots}
        self.scene = scene
        self.settings = scene.evaluator
        self.workcell = Workcell(scene, robots)
        self.tests: list[ViewTest] = [test(self.workcell) for test in view_tests()]
        self.cheap_tests = [test for test in self.tests if test.vectorised]
        self._binary = [test.name for test in self.tests if test.binary]

    def evaluate(
        self, cam2world=None, *, flange2world=None, joints=None, full: bool = False
    ) -> Evaluation:
        """Evaluate one candidate given in task (``cam2world``), end-effector
        (``flange2world``) or joint space (``joints``); give exactly one.
        ``full=True`` runs every test even past the cut-off."""
        candidates = {"cam2world": cam2world, "flange2world": flange2world, "joints": joints}
        given = {name: value for name, value in candidates.items() if value is not None}
        if len(given) != 1:
            raise ViewplanValueError("give exactly one of cam2world, flange2world, joints")
        ((name, value),) = given.items()
        shape = (self.workcell.camera_robot.dof,) if name == "joints" else (4, 4)
        if np.shape(value) != shape or not np.all(np.isfinite(value)):
            raise ViewplanValueError(f"{name} must be finite with shape {shape}")
        return self._cascade(Context(self.workcell, cam2world, flange2world, joints), full, {})

    def evaluate_many(self, candidates: Iterable, *, full: bool = False) -> list[Evaluation]:
        """Evaluations of many ``cam2world`` (4, 4) candidates, in order, each equal to
        :meth:`evaluate` of it. Kinematics and the other cheap tests run vectorised over
        all candidates first (one IK call), then each candidate's cascade goes on."""
        cam2world = _pose_stack(list(candidates))
        if len(cam2world) == 0:
            return []
        batch = CandidateBatch(self.workcell, cam2world)
        kinematics = next(test for test in self.tests if isinstance(test, Kinematics))
        settled, link2world, placed = kinematics.settle_batch(batch)
        measured = {
            test.name: test.measure(batch) for test in self.cheap_tests if test is not kinematics
        }
        evaluations = []
        task_cam, workcell = batch.task_cam, self.workcell
        whole, visible = task_outlines(
            task_cam, workcell.camera_matrix, workcell.z_near, workcell.image_size
        )
        world2cam = np.zeros_like(cam2world)
        world2cam[:, :3, :3] = np.swapaxes(cam2world[:, :3, :3], 1, 2)
        world2cam[:, :3, 3] = -np.einsum("nij,nj->ni", world2cam[:, :3, :3], cam2world[:, :3, 3])
        world2cam[:, 3, 3] = 1.0
        # The image parts of every candidate the cascade will reach, in one call: those
        # the cheap tests (a lower bound of the sum) do not already discard.
        imaged = np.arange(len(cam2world))
        if not full:
            floor = np.where(placed, 0.0, self.settings.infeasible) * kinematics.weight
            for test in self.cheap_tests:
                if test is not kinematics:
                    floor = floor + test.weight * measured[test.name]["badness"]
            imaged = np.flatnonzero(~(floor > self.settings.cutoff))
        overlaps: list[Any] = [None] * len(cam2world)
        if len(imaged) == len(cam2world):
            overlaps = image_overlaps(workcell, cam2world, world2cam, visible, link2world, placed)
        elif len(imaged):
            analyses = image_overlaps(
                workcell,
                cam2world[imaged],
                world2cam[imaged],
                visible.select(imaged),
                link2world[imaged],
                placed[imaged],
            )
            for index, overlap in zip(imaged.tolist(), analyses, strict=True):
                overlaps[index] = overlap
        areas = zip(whole.areas().tolist(), visible.areas().tolist(), strict=True)
        cheap = [(name, _results(arrays)) for name, arrays in measured.items()]
        for index, (pose, task_areas) in enumerate(zip(cam2world, areas, strict=True)):
            context = Context(self.workcell, pose)
            # seed the cached properties
            context.task_cam, context.world2cam = task_cam[index], world2cam[index]
            context.task_outlines = (whole[index], visible[index])
            context.task_areas = task_areas
            known = {kinematics.name: settled(context, index)}
            if overlaps[index] is not None:
                context.share("overlap", overlaps[index])
            for name, results in cheap:
                known[name] = results[index]
            evaluations.append(self._cascade(context, full, known))
        return evaluations

    def _cascade(self, context: Context, full: bool, known: dict[str, TestResult]) -> Evaluation:
        """Run the tests in order on ``context`` (taking results already ``known``),
        discarding past the cut-off unless ``full``."""
        breakdown: dict[str, float] = {}
        raw: dict[str, float] = {}
        details: dict[str, dict[str, Any]] = {}
        total, discarded_at = 0.0, None
        cutoff = math.inf if full else self.settings.cutoff
        for test in self.tests:
            name = test.name
            result = known.get(name)
            if result is None:
                result = test(context)
            raw[name] = result.badness
            breakdown[name] = weighted = test.weight * result.badness
            details[name] = result.detail
            total += weighted
            if total > cutoff:
                discarded_at = name
                break
        if context.joints_changed():
            # The collision stage chose another IK branch: the camera robot's own links
            # moved, so the image tests that saw them look again, and the cut-off is
            # judged again on the new running sums.
            context.forget_shared()
            for test in self.tests:
                if test.uses_joints and test.name in breakdown:
                    result = test(context)
                    raw[test.name] = result.badness
                    breakdown[test.name] = test.weight * result.badness
                    details[test.name] = result.detail
            total = sum(breakdown.values())
            discarded_at = None if full else self._passes_cutoff_at(breakdown)
        infeasible = self.settings.infeasible
        feasible = all(raw.get(name, infeasible) < infeasible for name in self._binary)
        return Evaluation(
            badness=total,
            breakdown=breakdown,
            feasible=feasible,
            discarded_at=discarded_at,
            joints=None if context.joints is None else context.joints.copy(),
            # Kinematics, the first stage, sets both poses.
            cam2world=cast(np.ndarray, context.cam2world),
            flange2world=cast(np.ndarray, context.flange2world),
            worst_occluder=details.get("occlusion", {}).get("worst_occluder"),
            details=details,
        )

    def _passes_cutoff_at(self, breakdown: dict[str, float]) -> str | None:
        """The first test (in cascade order) at which the running sum of ``breakdown``
        exceeds ``settings.cutoff``, or None."""
        running = np.cumsum(list(breakdown.values()))
        passed = np.flatnonzero(running > self.settings.cutoff)
        return list(breakdown)[passed[0]] if len(passed) else None

    def evaluate_batch(self, cam2world) -> np.ndarray:
        """Weighted badness (n,) of the vectorised cheap tests (kinematics, workspace,
        focus, resolution, axis_offset, task_view) for (n, 4, 4) candidates, without
        early discard; equal to the sum of those tests in :meth:`evaluate`."""
        batch = CandidateBatch(self.workcell, _pose_stack(cam2world))
        total = np.zeros(len(batch))
        for test in self.cheap_tests:
            total += test.weight * test.measure(batch)["badness"]
        return total


def _results(measured: dict[str, np.ndarray]) -> list[TestResult]:
    """One :class:`TestResult` per candidate from a vectorised test's ``measure``
    arrays (the ``badness`` and the detail columns, in their order)."""
    keys = [key for key in measured if key != "badness"]
    badness = measured["badness"].tolist()
    columns = [measured[key].tolist() for key in keys]
    rows = list(zip(*columns, strict=True)) if keys else [()] * len(badness)
    return [
        TestResult(value, dict(zip(keys, row, strict=True)))
        for value, row in zip(badness, rows, strict=True)
    ]


def _pose_stack(cam2world) -> np.ndarray:
    """(n, 4, 4) float array of candidate poses, checked (ViewplanValueError)."""
    poses = np.asarray(cam2world, dtype=float)
    if poses.size == 0:
        return poses.reshape(0, 4, 4)
    if poses.ndim != 3 or poses.shape[1:] != (4, 4) or not np.all(np.isfinite(poses)):
        raise ViewplanValueError("cam2world candidates must be finite (n, 4, 4) poses")
    return poses


def _json_ready(value: Any) -> Any:
    """``value`` with numpy arrays, numpy scalars, geometries (anything with a
    ``__geo_interface__``) and non-finite floats turned into JSON types."""
    if isinstance(value, dict):
        return {str(key): _json_ready(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_json_ready(item) for item in value]
    if isinstance(value, np.ndarray):
        return _json_ready(value.tolist())
    if hasattr(value, "__geo_interface__"):  # shapely geometries, PolygonUnion
        return _json_ready(shapely.geometry.mapping(value))
    if isinstance(value, np.generic):
        return _json_ready(value.item())
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value
