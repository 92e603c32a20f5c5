"""Black-box minimisers on a box, all behind :func:`minimize` and one registry."""

from viewplan.optimize.api import (
    Asked,
    Optimizer,
    OptimizeResult,
    Status,
    get_method,
    method_summary,
    methods,
    minimize,
    register,
)

__all__ = [
    "Asked",
    "OptimizeResult",
    "Optimizer",
    "Status",
    "get_method",
    "method_summary",
    "methods",
    "minimize",
    "register",
]
