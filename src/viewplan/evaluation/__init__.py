"""View-pose evaluation (paper section 4): a cascade of view tests with early discard.

``Evaluator(scene).evaluate(cam2world)`` returns an :class:`Evaluation`; each test is
one module here, registered in :data:`viewplan.evaluation.evaluator.REGISTRY`.
"""

from __future__ import annotations

from viewplan.evaluation.base import TestResult, ViewTest
from viewplan.evaluation.evaluator import REGISTRY, Evaluation, Evaluator

__all__ = ["REGISTRY", "Evaluation", "Evaluator", "TestResult", "ViewTest"]
