"""Held-out global-optimisation test functions: never used to tune any viewplan default.

Twenty-eight standard functions in 2-6 D from the literature, with their known minima and
minimisers: the definitions and domains of the Virtual Library of Simulation Experiments
(Surjanovic & Bingham, https://www.sfu.ca/~ssurjano/optimization.html), Jamil & Yang
(2013, "A literature survey of benchmark functions for global optimisation problems")
and De Jong (1975) for the foxholes. None is in the Jones et al. (1993) set that
``functions.py`` holds and the defaults were tuned on.

Domains are the standard ones, except where the minimiser sits at the centre of the
standard box (Ackley, Rastrigin, Griewank, Matyas, three-hump camel) or at dyadic
fractions of it (Perm: 5/8, 3/4, 7/8, 1 of [-4, 4]): there a centre-sampling or
bisecting method (DIRECT, the region search's initial design, the 2^d-tree) would find
it within its first few samples, so the box is shifted or widened to put the minimiser
at a non-dyadic fraction of the sides. Every function takes points ``x`` of shape
(..., d) and returns values of shape (...).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

PI = math.pi


@dataclass(frozen=True)
class HeldoutFunction:
    """A test function: vectorised ``fun``, box ``bounds`` (d, 2), known minimum ``f_min``
    and the minimisers ``argmin`` (m, d) where it is attained (to the digits published)."""

    name: str
    fun: Callable[[np.ndarray], np.ndarray]
    bounds: tuple[tuple[float, float], ...]
    f_min: float
    argmin: tuple[tuple[float, ...], ...]

    @property
    def dim(self) -> int:
        return len(self.bounds)


def _split(x):
    return np.moveaxis(np.asarray(x, dtype=float), -1, 0)


def beale(x):
    x1, x2 = _split(x)
    return (
        (1.5 - x1 + x1 * x2) ** 2 + (2.25 - x1 + x1 * x2**2) ** 2 + (2.625 - x1 + x1 * x2**3) ** 2
    )


def booth(x):
    x1, x2 = _split(x)
    return (x1 + 2 * x2 - 7) ** 2 + (2 * x1 + x2 - 5) ** 2


def matyas(x):
    x1, x2 = _split(x)
    return 0.26 * (x1**2 + x2**2) - 0.48 * x1 * x2


def easom(x):
    x1, x2 = _split(x)
    return -np.cos(x1) * np.cos(x2) * np.exp(-((x1 - PI) ** 2) - (x2 - PI) ** 2)


def holder_table(x):
    x1, x2 = _split(x)
    return -np.abs(np.sin(x1) * np.cos(x2) * np.exp(np.abs(1 - np.hypot(x1, x2) / PI)))


def eggholder(x):
    x1, x2 = _split(x)
    return -(x2 + 47) * np.sin(np.sqrt(np.abs(x2 + x1 / 2 + 47))) - x1 * np.sin(
        np.sqrt(np.abs(x1 - (x2 + 47)))
    )


def bukin6(x):
    x1, x2 = _split(x)
    return 100 * np.sqrt(np.abs(x2 - 0.01 * x1**2)) + 0.01 * np.abs(x1 + 10)


def cross_in_tray(x):
    x1, x2 = _split(x)
    inner = np.abs(np.sin(x1) * np.sin(x2) * np.exp(np.abs(100 - np.hypot(x1, x2) / PI)))
    return -0.0001 * (inner + 1) ** 0.1


_FOXHOLE_A = np.array(
    [[-32, -16, 0, 16, 32] * 5, [v for v in (-32, -16, 0, 16, 32) for _ in range(5)]],
    dtype=float,
)


def foxholes(x):
    """De Jong's fifth function (Shekel's foxholes): 25 wells on a 16-spaced grid."""
    x = np.asarray(x, dtype=float)[..., :, None]  # (..., 2, 1) against 25 wells
    j = np.arange(1, 26)
    wells = j + np.sum((x - _FOXHOLE_A) ** 6, axis=-2)
    return 1.0 / (0.002 + np.sum(1.0 / wells, axis=-1))


def levy13(x):
    x1, x2 = _split(x)
    return (
        np.sin(3 * PI * x1) ** 2
        + (x1 - 1) ** 2 * (1 + np.sin(3 * PI * x2) ** 2)
        + (x2 - 1) ** 2 * (1 + np.sin(2 * PI * x2) ** 2)
    )


def michalewicz(x, m: int = 10):
    x = np.asarray(x, dtype=float)
    i = np.arange(1, x.shape[-1] + 1)
    return -np.sum(np.sin(x) * np.sin(i * x**2 / PI) ** (2 * m), axis=-1)


def mccormick(x):
    x1, x2 = _split(x)
    return np.sin(x1 + x2) + (x1 - x2) ** 2 - 1.5 * x1 + 2.5 * x2 + 1


def three_hump_camel(x):
    x1, x2 = _split(x)
    return 2 * x1**2 - 1.05 * x1**4 + x1**6 / 6 + x1 * x2 + x2**2


def rastrigin(x):
    x = np.asarray(x, dtype=float)
    return 10 * x.shape[-1] + np.sum(x**2 - 10 * np.cos(2 * PI * x), axis=-1)


def ackley(x):
    x = np.asarray(x, dtype=float)
    rms = np.sqrt(np.mean(x**2, axis=-1))
    return -20 * np.exp(-0.2 * rms) - np.exp(np.mean(np.cos(2 * PI * x), axis=-1)) + 20 + math.e


_SCHWEFEL = 418.9828872724338  # 420.9687463598... * sin(sqrt(420.9687463598...))


def schwefel(x):
    x = np.asarray(x, dtype=float)
    return _SCHWEFEL * x.shape[-1] - np.sum(x * np.sin(np.sqrt(np.abs(x))), axis=-1)


def levy(x):
    w = 1 + (np.asarray(x, dtype=float) - 1) / 4
    head = np.sin(PI * w[..., 0]) ** 2
    body = np.sum((w[..., :-1] - 1) ** 2 * (1 + 10 * np.sin(PI * w[..., :-1] + 1) ** 2), axis=-1)
    tail = (w[..., -1] - 1) ** 2 * (1 + np.sin(2 * PI * w[..., -1]) ** 2)
    return head + body + tail


def griewank(x):
    x = np.asarray(x, dtype=float)
    i = np.arange(1, x.shape[-1] + 1)
    return np.sum(x**2, axis=-1) / 4000 - np.prod(np.cos(x / np.sqrt(i)), axis=-1) + 1


def colville(x):
    x1, x2, x3, x4 = _split(x)
    return (
        100 * (x1**2 - x2) ** 2
        + (x1 - 1) ** 2
        + (x3 - 1) ** 2
        + 90 * (x3**2 - x4) ** 2
        + 10.1 * ((x2 - 1) ** 2 + (x4 - 1) ** 2)
        + 19.8 * (x2 - 1) * (x4 - 1)
    )


def powell(x):
    x1, x2, x3, x4 = _split(x)
    return (x1 + 10 * x2) ** 2 + 5 * (x3 - x4) ** 2 + (x2 - 2 * x3) ** 4 + 10 * (x1 - x4) ** 4


def rosenbrock(x):
    x = np.asarray(x, dtype=float)
    return np.sum(100 * (x[..., 1:] - x[..., :-1] ** 2) ** 2 + (x[..., :-1] - 1) ** 2, axis=-1)


def dixon_price(x):
    x = np.asarray(x, dtype=float)
    i = np.arange(2, x.shape[-1] + 1)
    return (x[..., 0] - 1) ** 2 + np.sum(i * (2 * x[..., 1:] ** 2 - x[..., :-1]) ** 2, axis=-1)


def perm(x, beta: float = 0.5):
    """Perm function d, beta: minimum 0 at x_j = j."""
    x = np.asarray(x, dtype=float)[..., None, :]  # (..., 1, d): rows i, columns j
    d = x.shape[-1]
    i = np.arange(1, d + 1)[:, None]
    j = np.arange(1, d + 1)
    inner = np.sum((j**i + beta) * ((x / j) ** i - 1), axis=-1)
    return np.sum(inner**2, axis=-1)


def styblinski_tang(x):
    x = np.asarray(x, dtype=float)
    return 0.5 * np.sum(x**4 - 16 * x**2 + 5 * x, axis=-1)


def zakharov(x):
    x = np.asarray(x, dtype=float)
    s = np.sum(0.5 * np.arange(1, x.shape[-1] + 1) * x, axis=-1)
    return np.sum(x**2, axis=-1) + s**2 + s**4


def trid(x):
    x = np.asarray(x, dtype=float)
    return np.sum((x - 1) ** 2, axis=-1) - np.sum(x[..., 1:] * x[..., :-1], axis=-1)


def _box(low: float, high: float, d: int) -> tuple[tuple[float, float], ...]:
    return ((low, high),) * d


_ST = -2.903534027771178  # Styblinski-Tang minimiser coordinate
_HOLDER = (8.055023472141116, 9.664590028909654)
_CROSS = 1.349406608602084
_MC = 0.5 - PI / 3  # McCormick minimiser: x1 - x2 = 1, x1 + x2 = -2 pi / 3
_MICH5 = (2.2029055161, 1.5707963268, 1.2849915709, 1.9230584716, 1.7204697726)

HELDOUT: dict[str, HeldoutFunction] = {
    f.name: f
    for f in [
        HeldoutFunction("beale", beale, _box(-4.5, 4.5, 2), 0.0, ((3.0, 0.5),)),
        HeldoutFunction("booth", booth, _box(-10, 10, 2), 0.0, ((1.0, 3.0),)),
        HeldoutFunction("matyas", matyas, _box(-7, 13, 2), 0.0, ((0.0, 0.0),)),
        HeldoutFunction("easom", easom, _box(-100, 100, 2), -1.0, ((PI, PI),)),
        HeldoutFunction(
            "holder_table",
            holder_table,
            _box(-10, 10, 2),
            -19.208502567886747,
            tuple((sx * _HOLDER[0], sy * _HOLDER[1]) for sx in (1, -1) for sy in (1, -1)),
        ),
        HeldoutFunction(
            "eggholder", eggholder, _box(-512, 512, 2), -959.6406627208506, ((512.0, 404.2318058),)
        ),
        HeldoutFunction("bukin6", bukin6, ((-15, -5), (-3, 3)), 0.0, ((-10.0, 1.0),)),
        HeldoutFunction(
            "cross_in_tray",
            cross_in_tray,
            _box(-10, 10, 2),
            -2.0626118708227397,
            tuple((sx * _CROSS, sy * _CROSS) for sx in (1, -1) for sy in (1, -1)),
        ),
        HeldoutFunction(
            "foxholes",
            foxholes,
            _box(-65.536, 65.536, 2),
            0.998003837794449,
            ((-31.97833, -31.97833),),
        ),
        HeldoutFunction("levy13", levy13, _box(-10, 10, 2), 0.0, ((1.0, 1.0),)),
        HeldoutFunction(
            "michalewicz2", michalewicz, _box(0, PI, 2), -1.8013034100985537, (_MICH5[:2],)
        ),
        HeldoutFunction(
            "mccormick",
            mccormick,
            ((-1.5, 4), (-3, 4)),
            -1.913222954981037,
            ((_MC, _MC - 1),),
        ),
        HeldoutFunction("three_hump_camel", three_hump_camel, _box(-4, 6, 2), 0.0, ((0.0, 0.0),)),
        HeldoutFunction("rastrigin3", rastrigin, _box(-4.12, 6.12, 3), 0.0, ((0.0,) * 3,)),
        HeldoutFunction("ackley3", ackley, _box(-22.768, 42.768, 3), 0.0, ((0.0,) * 3,)),
        HeldoutFunction("schwefel3", schwefel, _box(-500, 500, 3), 0.0, ((420.9687463598,) * 3,)),
        HeldoutFunction("levy4", levy, _box(-10, 10, 4), 0.0, ((1.0,) * 4,)),
        HeldoutFunction("colville", colville, _box(-10, 10, 4), 0.0, ((1.0,) * 4,)),
        HeldoutFunction("powell4", powell, _box(-4, 5, 4), 0.0, ((0.0,) * 4,)),
        HeldoutFunction("rosenbrock4", rosenbrock, _box(-5, 10, 4), 0.0, ((1.0,) * 4,)),
        HeldoutFunction(
            "dixon_price4",
            dixon_price,
            _box(-10, 10, 4),
            0.0,
            (tuple(2.0 ** (-(2**i - 2) / 2**i) for i in range(1, 5)),),
        ),
        HeldoutFunction("perm4", perm, _box(-4, 5, 4), 0.0, ((1.0, 2.0, 3.0, 4.0),)),
        HeldoutFunction(
            "styblinski_tang5",
            styblinski_tang,
            _box(-5, 5, 5),
            5 * styblinski_tang(np.array([_ST])).item(),
            ((_ST,) * 5,),
        ),
        HeldoutFunction("michalewicz5", michalewicz, _box(0, PI, 5), -4.687658179088148, (_MICH5,)),
        HeldoutFunction("zakharov5", zakharov, _box(-5, 10, 5), 0.0, ((0.0,) * 5,)),
        HeldoutFunction("griewank5", griewank, _box(-500, 700, 5), 0.0, ((0.0,) * 5,)),
        HeldoutFunction("trid6", trid, _box(-36, 36, 6), -50.0, ((6, 10, 12, 12, 10, 6),)),
        HeldoutFunction("ackley6", ackley, _box(-22.768, 42.768, 6), 0.0, ((0.0,) * 6,)),
    ]
}
