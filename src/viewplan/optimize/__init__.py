"""Black-box minimisers on a box, all behind :func:`minimize` and one registry."""

from viewplan.optimize.api import (
    Optimizer,
    OptimizeResult,
    get_method,
    methods,
    minimize,
    register,
)

__all__ = ["OptimizeResult", "Optimizer", "get_method", "methods", "minimize", "register"]
