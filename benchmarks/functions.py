"""Standard low-dimensional global-optimisation test functions with known minima.

Domains and minima as in Jones, Perttunen & Stuckman (1993), "Lipschitzian optimization
without the Lipschitz constant", Table 1 (Dixon & Szego's set plus six-hump camel and
Shubert). Every function takes points ``x`` of shape (..., d) and returns values of
shape (...).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class BenchmarkFunction:
    """A benchmark function: name, vectorised ``fun``, box ``bounds`` (d, 2), ``f_min``."""

    name: str
    fun: Callable[[np.ndarray], np.ndarray]
    bounds: tuple[tuple[float, float], ...]
    f_min: float

    @property
    def dim(self) -> int:
        return len(self.bounds)


def branin(x):
    x1, x2 = np.moveaxis(np.asarray(x, dtype=float), -1, 0)
    b, c, t = 5.1 / (4 * np.pi**2), 5 / np.pi, 1 / (8 * np.pi)
    return (x2 - b * x1**2 + c * x1 - 6) ** 2 + 10 * (1 - t) * np.cos(x1) + 10


def goldstein_price(x):
    x1, x2 = np.moveaxis(np.asarray(x, dtype=float), -1, 0)
    a = 1 + (x1 + x2 + 1) ** 2 * (19 - 14 * x1 + 3 * x1**2 - 14 * x2 + 6 * x1 * x2 + 3 * x2**2)
    b = 30 + (2 * x1 - 3 * x2) ** 2 * (
        18 - 32 * x1 + 12 * x1**2 + 48 * x2 - 36 * x1 * x2 + 27 * x2**2
    )
    return a * b


def six_hump_camel(x):
    x1, x2 = np.moveaxis(np.asarray(x, dtype=float), -1, 0)
    return (4 - 2.1 * x1**2 + x1**4 / 3) * x1**2 + x1 * x2 + (-4 + 4 * x2**2) * x2**2


def shubert(x):
    x = np.asarray(x, dtype=float)[..., None]  # (..., 2, 1) against j = 1..5
    j = np.arange(1, 6)
    return np.prod(np.sum(j * np.cos((j + 1) * x + j), axis=-1), axis=-1)


def _hartmann(alpha, shape, centres):
    alpha, shape, centres = (np.asarray(a, dtype=float) for a in (alpha, shape, centres))

    def hartmann(x):
        x = np.asarray(x, dtype=float)[..., None, :]  # (..., 1, d) against 4 centres
        return -np.sum(alpha * np.exp(-np.sum(shape * (x - centres) ** 2, axis=-1)), axis=-1)

    return hartmann


hartmann3 = _hartmann(
    [1.0, 1.2, 3.0, 3.2],
    [[3, 10, 30], [0.1, 10, 35], [3, 10, 30], [0.1, 10, 35]],
    1e-4
    * np.array([[3689, 1170, 2673], [4699, 4387, 7470], [1091, 8732, 5547], [381, 5743, 8828]]),
)

hartmann6 = _hartmann(
    [1.0, 1.2, 3.0, 3.2],
    [
        [10, 3, 17, 3.5, 1.7, 8],
        [0.05, 10, 17, 0.1, 8, 14],
        [3, 3.5, 1.7, 10, 17, 8],
        [17, 8, 0.05, 10, 0.1, 14],
    ],
    1e-4
    * np.array(
        [
            [1312, 1696, 5569, 124, 8283, 5886],
            [2329, 4135, 8307, 3736, 1004, 9991],
            [2348, 1451, 3522, 2883, 3047, 6650],
            [4047, 8828, 8732, 5743, 1091, 381],
        ]
    ),
)

_SHEKEL_CENTRES = np.array(
    [
        [4, 4, 4, 4],
        [1, 1, 1, 1],
        [8, 8, 8, 8],
        [6, 6, 6, 6],
        [3, 7, 3, 7],
        [2, 9, 2, 9],
        [5, 5, 3, 3],
        [8, 1, 8, 1],
        [6, 2, 6, 2],
        [7, 3.6, 7, 3.6],
    ],
    dtype=float,
)
_SHEKEL_WIDTHS = 0.1 * np.array([1, 2, 2, 4, 4, 6, 3, 7, 5, 5], dtype=float)


def _shekel(m: int):
    centres, widths = _SHEKEL_CENTRES[:m], _SHEKEL_WIDTHS[:m]

    def shekel(x):
        x = np.asarray(x, dtype=float)[..., None, :]  # (..., 1, 4) against m centres
        return -np.sum(1.0 / (np.sum((x - centres) ** 2, axis=-1) + widths), axis=-1)

    return shekel


FUNCTIONS: dict[str, BenchmarkFunction] = {
    f.name: f
    for f in [
        BenchmarkFunction("branin", branin, ((-5.0, 10.0), (0.0, 15.0)), 0.397887),
        BenchmarkFunction("goldstein-price", goldstein_price, ((-2.0, 2.0),) * 2, 3.0),
        BenchmarkFunction("six-hump-camel", six_hump_camel, ((-3.0, 3.0), (-2.0, 2.0)), -1.0316285),
        BenchmarkFunction("shubert", shubert, ((-10.0, 10.0),) * 2, -186.7309),
        BenchmarkFunction("hartmann3", hartmann3, ((0.0, 1.0),) * 3, -3.86278),
        BenchmarkFunction("hartmann6", hartmann6, ((0.0, 1.0),) * 6, -3.32237),
        BenchmarkFunction("shekel5", _shekel(5), ((0.0, 10.0),) * 4, -10.1532),
        BenchmarkFunction("shekel7", _shekel(7), ((0.0, 10.0),) * 4, -10.4029),
        BenchmarkFunction("shekel10", _shekel(10), ((0.0, 10.0),) * 4, -10.5364),
    ]
}
