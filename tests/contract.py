"""Contracts the tests hold the code to, spelled out here rather than imported from it."""

#: The result.json keys, in order: DESIGN.md's contract plus ``stop`` and ``space``.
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
)
