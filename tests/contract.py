"""Contracts the tests hold the code to, spelled out here rather than imported from it."""

#: The result.json keys, in order: DESIGN.md's contract plus ``stop`` and ``space``, then
#: the robot-ready entries (joint names, IK branch, flange/camera poses, units, path).
RESULT_KEYS = (
    "camera_to_world",
    "joints",
    "badness",
    "breakdown",
    "feasible",
    "worst_occluder",
    "evaluations",
    "seconds",
    "stop",
    "method",
    "seed",
    "space",
    "scene",
    "robot",
    "joint_names",
    "ik_branch",
    "flange_pose",
    "camera_pose",
    "units",
    "path",
)
