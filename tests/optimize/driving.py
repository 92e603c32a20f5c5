"""A driver run by ask/tell to a number of samples, for tests that look inside it."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from viewplan.optimize import get_method


def driven(
    method: str, dim: int, fun: Callable[[np.ndarray], float], samples: int, *,
    batch: int = 1, rng: int = 0, **options: Any,
) -> Any:  # fmt: skip
    """Driver ``method`` on the unit cube of ``dim`` dimensions, asked ``batch`` points
    at a time and told ``fun`` of each until its history holds ``samples`` points."""
    driver = get_method(method)([(0.0, 1.0)] * dim, rng=rng, **options)
    while len(driver.history) < samples:
        asked = driver.ask(batch)
        driver.tell(asked, [fun(x) for x in asked.x])
    return driver
