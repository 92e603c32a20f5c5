"""View-pose evaluation (paper section 4): a cascade of view tests with early discard.

``Evaluator(scene).evaluate(cam2world)`` returns an :class:`Evaluation`; each test is
one module here, named and ordered in :mod:`viewplan.evaluation.registry`. The names
below are imported on first use, so the scene model can read the registry cheaply.
"""

from __future__ import annotations

from importlib import import_module
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from viewplan.evaluation.base import TestResult, ViewTest
    from viewplan.evaluation.evaluator import Evaluation, Evaluator

__all__ = ["Evaluation", "Evaluator", "TestResult", "ViewTest"]

_HOMES = {
    "Evaluation": "evaluator",
    "Evaluator": "evaluator",
    "TestResult": "base",
    "ViewTest": "base",
}


def __getattr__(name: str) -> Any:
    if name not in _HOMES:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    return getattr(import_module(f"viewplan.evaluation.{_HOMES[name]}"), name)
