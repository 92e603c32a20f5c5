"""Subjective models of function variation and their expected gains (paper section 5.2).

The value ``f`` at a candidate point is modelled as a random variable around the linear
interpolant ``f_lin`` of the measured values, with *variation scale*

    mu(dx) = F * (|dx| / L) ** nu

(``F`` a function scale, ``L`` a length scale, ``nu`` the volatility index), truncated below
at a strict lower bound ``f_min`` (``-inf``: none). Three shapes for the density:

``"linexp"``
    the paper's linear-exponential ``p(f) ~ (f - f_min) exp(-|f - f_lin| / mu)``; with
    ``f_min = -inf`` it reduces to ``"exponential"`` (its limit).
``"exponential"``
    Laplace ``p(f) ~ exp(-|f - f_lin| / mu)``, truncated to ``f >= f_min``.
``"gaussian"``
    ``p(f) ~ exp(-(f - f_lin)**2 / (2 mu**2))``, truncated to ``f >= f_min``.

:func:`expected_gain` returns ``E[max(f_best - f, 0)]`` in closed form, vectorised over
arrays of regions. Everything is computed in the standardised variables
``alpha = (f_min - f_lin) / mu`` and ``beta = (f_best - f_lin) / mu`` and written so that
no large terms cancel (series for small ``beta - alpha``, scaled Mills ratios).
"""

from __future__ import annotations

import math
from typing import Any, cast

import numpy as np
from scipy.special import erfcx, gammainc, ndtr

from viewplan.errors import ViewplanValueError
from viewplan.optimize import region_kernels

DENSITIES = ("linexp", "exponential", "gaussian")
TRANSFORMS = ("rank", "cap")
RANK_F = 0.3  # function scale on the rank scale [0, 1] (chosen by measurement)
PLATEAU_GAP = 30.0  # a jump this many times the spread below it starts a plateau ...
PLATEAU_BELOW = 7  # ... with at least this many ordinary values below it ...
PLATEAU_ON = 6  # ... and this many values on it

_SQRT_HALF_PI = math.sqrt(math.pi / 2.0)
_INV_SQRT_2PI = 1.0 / math.sqrt(2.0 * math.pi)
_SERIES_BELOW = 0.5  # use the power series of the ramp integrals for D < this
_SERIES_TERMS = 18


def variation_scale(dx: Any, F: float, L: float, nu: float) -> np.ndarray:
    """``mu = F * (dx / L) ** nu`` for distances ``dx`` (any shape, same units as ``L``)."""
    return F * (np.asarray(dx, dtype=float) / L) ** nu


def _ramp_integral(D: np.ndarray, n: int) -> np.ndarray:
    """``int_0^D (D - v) v**n exp(-v) dv`` for n in {0, 1}, D >= 0, without cancellation."""
    D = np.atleast_1d(np.asarray(D, dtype=float))
    out = D - (n + 1) + (n * D + n + 1) * np.exp(-D)
    small = D < _SERIES_BELOW
    if np.any(small):
        # sum_j (-1)^j D^(j+n+2) / (j! (j+n+1) (j+n+2)), by Horner's rule
        Ds = D[small]
        series = np.zeros_like(Ds)
        for j in reversed(range(_SERIES_TERMS)):
            series = (-1) ** j / (math.factorial(j) * (j + n + 1) * (j + n + 2)) + Ds * series
        out[small] = series * Ds ** (n + 2)
    return cast(np.ndarray, out)


def _laplace_gain(alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """Standardised gain for the Laplace density truncated at ``alpha`` (may be -inf)."""
    if np.all(alpha == -np.inf):  # untruncated: E[max(beta - t, 0)] for t ~ Laplace(0, 1)
        return cast(
            np.ndarray,
            np.where(
                beta <= 0.0,
                0.5 * np.exp(np.minimum(beta, 0.0)),
                beta + 0.5 * np.exp(-np.abs(beta)),
            ),
        )
    D = np.maximum(beta - alpha, 0.0)
    A = np.maximum(-alpha, 0.0)  # 0 when alpha >= 0
    Z = 2.0 - np.exp(-A)  # int exp(-|t|) dt over t >= alpha
    above = _ramp_integral(np.where(alpha >= 0.0, D, 0.0), 0)  # memoryless from alpha
    # alpha < 0, beta <= 0: exp(beta) * int_0^D v exp(-v) dv / Z
    low = np.exp(np.minimum(beta, 0.0)) * gammainc(2.0, D) / Z
    mean = np.where(A < 700.0, (1.0 + A) * np.exp(-np.minimum(A, 700.0)), 0.0) / Z
    high = beta - mean + np.exp(-np.maximum(beta, 0.0)) / Z
    out = np.where(alpha >= 0.0, above, np.where(beta <= 0.0, low, high))
    return np.where(D > 0.0, out, 0.0)


def _linexp_gain(alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """Standardised gain for ``p(t) ~ (t - alpha) exp(-|t|)``, t >= alpha (finite alpha)."""
    D = np.maximum(beta - alpha, 0.0)
    A = np.maximum(-alpha, 0.0)
    eA = np.exp(-A)
    Z = 2.0 * A + eA  # int (t - alpha) exp(-|t|) dt over t >= alpha, when alpha <= 0
    k = _ramp_integral(D, 1)
    above = k  # alpha >= 0: shifted Gamma(2, 1)
    low = np.exp(np.minimum(beta, 0.0)) * k / Z
    mean = (4.0 - (A + 2.0) * eA) / Z
    high = beta - mean + np.exp(-np.maximum(beta, 0.0)) * (2.0 + D) / Z
    out = np.where(alpha >= 0.0, above, np.where(beta <= 0.0, low, high))
    return np.where(D > 0.0, out, 0.0)


def _psi(x: np.ndarray) -> np.ndarray:
    """``E[max(x - t, 0)]`` for t ~ N(0, 1): ``x Phi(x) + phi(x)``, stable for x << 0."""
    y = np.abs(x)
    phi = np.exp(-0.5 * x * x) * _INV_SQRT_2PI
    negative = phi * (1.0 - y * _SQRT_HALF_PI * erfcx(y / math.sqrt(2.0)))
    return cast(np.ndarray, np.where(x < 0.0, np.maximum(negative, 0.0), x * ndtr(x) + phi))


def _gaussian_gain(alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """Standardised gain for the standard normal truncated at ``alpha`` (may be -inf)."""
    D = np.maximum(beta - alpha, 0.0)
    a = np.where(np.isfinite(alpha), alpha, 0.0)
    b = np.where(np.isfinite(alpha), beta, 0.0)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        # alpha < 0: mass above alpha >= 1/2, subtract in absolute terms.
        phi_a = np.exp(-0.5 * a * a) * _INV_SQRT_2PI
        direct = (_psi(b) - _psi(a) - D * ndtr(a)) / ndtr(-a)
        # alpha >= 0: divide everything by phi(alpha); R = Mills ratio Q / phi.
        shrink = np.exp(-0.5 * D * (a + b))  # phi(beta) / phi(alpha) <= 1
        mills_a = _SQRT_HALF_PI * erfcx(a / math.sqrt(2.0))
        mills_b = _SQRT_HALF_PI * erfcx(b / math.sqrt(2.0))
        scaled = (b * (mills_a - mills_b * shrink) - 1.0 + shrink) / mills_a
        # tiny D * (1 + |alpha|): Taylor series of int_0^D (D - u) phi(alpha + u) du
        taylor_scaled = D * D * (0.5 - a * D / 6.0 + (a * a - 1.0) * D * D / 24.0)
        taylor = np.where(a >= 0.0, taylor_scaled / mills_a, taylor_scaled * phi_a / ndtr(-a))
    bounded = np.where(a >= 0.0, np.maximum(scaled, 0.0), np.maximum(direct, 0.0))
    bounded = np.where(D * (1.0 + np.abs(a)) < 1e-3, taylor, bounded)
    out = np.where(np.isfinite(alpha), bounded, _psi(beta))
    return np.where(D > 0.0, out, 0.0)


_STANDARD_GAINS = {"exponential": _laplace_gain, "gaussian": _gaussian_gain}


def expected_gain(
    f_lin: Any, mu: Any, f_best: Any, f_min: Any = -np.inf, density: str = "linexp"
) -> np.ndarray:
    """Expected improvement ``E[max(f_best - f, 0)]`` under a subjective density.

    Parameters
    ----------
    f_lin : (m,) float, the linear interpolant at each candidate (the density's centre).
    mu : (m,) float >= 0, variation scales; ``mu = 0`` means ``f = max(f_lin, f_min)``.
    f_best : float or (m,), the best value known (the reference level).
    f_min : float or (m,), strict lower bound on f; ``-inf`` for none.
    density : one of :data:`DENSITIES`.

    Returns
    -------
    (m,) float >= 0, in the units of f; non-decreasing in ``f_best`` and in ``mu``
    for ``f_lin >= f_best``.
    """
    if density not in DENSITIES:
        raise ViewplanValueError(f"density must be one of {DENSITIES}, got {density!r}")
    f_lin, mu, f_best, f_min = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (f_lin, mu, f_best, f_min))
    )
    shape = f_lin.shape
    f_lin, mu, f_best, f_min = (v.ravel() for v in (f_lin, mu, f_best, f_min))
    positive = mu > 0.0
    safe_mu = np.where(positive, mu, 1.0)
    with np.errstate(invalid="ignore"):
        alpha = np.where(np.isfinite(f_min), (f_min - f_lin) / safe_mu, -np.inf)
    beta = (f_best - f_lin) / safe_mu
    if density == "linexp":
        finite = np.isfinite(alpha)
        if finite.all():
            gain = _linexp_gain(alpha, beta)
        elif not finite.any():
            gain = _laplace_gain(alpha, beta)
        else:
            gain = np.where(
                finite,
                _linexp_gain(np.where(finite, alpha, 0.0), beta),
                _laplace_gain(alpha, beta),
            )
    else:
        gain = _STANDARD_GAINS[density](alpha, beta)
    certain = np.maximum(f_best - np.maximum(f_lin, f_min), 0.0)
    # the closed forms cancel terms: round-off can leave a gain of -1e-16, never a true one
    gain = np.maximum(safe_mu * gain, 0.0)
    return cast(np.ndarray, np.where(positive, gain, certain).reshape(shape))


def plateau_level(v: np.ndarray) -> float:
    """Lowest value of a plateau of censored values (e.g. infeasible poses scoring
    1e4 + a soft term) among the sorted finite values ``v`` (n,), or ``inf`` when
    there is none (infinite values, left out of ``v``, are always censored).

    The plateau starts at the first ``v[k]`` with ``k >= PLATEAU_BELOW`` ordinary values
    below it and ``n - k >= PLATEAU_ON`` values on it whose jump from ``v[k-1]``
    exceeds ``PLATEAU_GAP`` times the whole spread below it, ``v[k-1] - v[0] > 0``, and
    ``1 / PLATEAU_GAP`` times the spread above it, ``v[-1] - v[k]``: values that far
    above every ordinary one, and close together in comparison, carry no information on
    how good the ordinary values are. A heavy upper tail (Goldstein-Price) has no such
    gap, nor has a tight cluster of samples at a minimum below a continuum of values.
    The counts keep a continuous function's heavy tail or flat stretch from passing for
    a plateau while few samples span it: after the search's design and first samples the
    box corners of Beale (~1.7e5 against < 500), six-hump camel or Michalewicz stand
    70-500 times the spread of the lowest four to six values above them, as the camera's
    1e4 plateau stands 100-545 times above its first four ordinary values; no Jones or
    held-out function shows a plateau by this test in its first 50 samples, while the
    camera plateaus keep a jump of 77-140 times the spread below over 1,000 samples
    (docs/algorithm.md).
    """
    if v.size < PLATEAU_BELOW + PLATEAU_ON:
        return math.inf
    first = region_kernels.plateau_start(v, PLATEAU_BELOW, PLATEAU_ON, PLATEAU_GAP)
    return float(v[first]) if first >= 0 else math.inf


def robust_scale(finite: np.ndarray) -> tuple[float, float]:
    """Function scale ``F`` and value cap from the sorted finite values ``finite`` (n,)
    (a model refresh; infinite values are left out).

    ``cap = q75 + 3 * IQR`` (Tukey's far-out fence; infinities and huge penalties are
    clipped to it so they do not poison the interpolant). ``F = max(IQR / 1.349,
    (max - min) / 4)`` of the capped values: a Gaussian-consistent spread, floored by
    the range so that it is positive whenever the values are not all equal (ties among
    penalties make the IQR 0) and does not collapse as samples crowd into one basin
    (benchmarks/results/tuning.md). All values equal: ``F = 0`` (no variation is
    expected). The quantiles are ``np.quantile``'s (linear interpolation between order
    statistics) bit for bit, without its sort.

    Returns
    -------
    (F, cap) floats; ``(0.0, inf)`` when there is no value.
    """
    if finite.size == 0:
        return 0.0, math.inf
    q25, q75 = _quantile_of_sorted(finite, 0.25), _quantile_of_sorted(finite, 0.75)
    cap = q75 + 3.0 * (q75 - q25)
    spread = min(float(finite[-1]), cap) - min(float(finite[0]), cap)  # of the capped values
    return max((q75 - q25) / 1.349, 0.25 * spread), cap


def _quantile_of_sorted(v: np.ndarray, q: float) -> float:
    """``np.quantile(v, q)`` (method "linear") of sorted values ``v`` (n >= 1), with
    numpy's arithmetic: ``a + (b - a) g``, or ``b - (b - a)(1 - g)`` for ``g >= 1/2``."""
    virtual = (v.size - 1) * q
    if virtual >= v.size - 1:
        return float(v[-1])
    below = math.floor(virtual)
    gamma = virtual - below
    a, b = float(v[below]), float(v[below + 1])
    if gamma >= 0.5:
        return b - (b - a) * (1 - gamma)
    return a + (b - a) * gamma


def empirical_rank(values: Any, levels: np.ndarray) -> np.ndarray:
    """Empirical distribution function of ``levels`` at ``values``, by order alone.

    The ``n`` sorted ``levels`` get ranks ``i / (n - 1)``, tied levels their mean rank.
    A value equal to a level gets its rank; one strictly between two neighbouring
    distinct levels the mean of their ranks; below the lowest level 0, above the
    highest (and ``inf``) 1. Non-decreasing in ``values`` (so it keeps every minimiser)
    and unchanged by any strictly increasing map of values and levels together.
    Fewer than two distinct levels: all 0.

    Parameters
    ----------
    values : any shape, float.
    levels : (n,) float, sorted ascending, finite.

    Returns
    -------
    float array of the shape of ``values``, in [0, 1].
    """
    return RankTable(levels)(values)


class RankTable:
    """:func:`empirical_rank` against fixed ``levels`` (n,), sorted and finite, with the
    distinct levels and their ranks worked out once (a search ranks against the same
    levels until its model is refreshed)."""

    def __init__(self, levels: np.ndarray) -> None:
        # the distinct levels and their mean ranks, padded with 0 below and 1 above
        self.distinct, self.padded = region_kernels.rank_levels(np.asarray(levels, dtype=float))

    def __call__(self, values: Any, out: np.ndarray | None = None) -> np.ndarray:
        """Ranks of ``values``, written into ``out`` (values' shape, 1-D) when given."""
        values = np.asarray(values, dtype=float)
        if self.distinct.size < 2:
            if out is None:
                return np.zeros_like(values)
            out[:] = 0.0
            return out
        if out is not None:  # a search ranks one new value per sample: no temporaries
            region_kernels.ranks(values, self.distinct, self.padded, out)
            return out
        ranks = np.empty(values.size)
        region_kernels.ranks(values.ravel(), self.distinct, self.padded, ranks)
        return cast(np.ndarray, ranks.reshape(values.shape))


class VariationModel:
    """The frozen model parameters a search ranks its regions with.

    The model sees *transformed* values (both monotone, so minimisers are unchanged):

    ``"rank"`` (default)
        the empirical distribution function of the values observed at the last refresh
        (:func:`empirical_rank`): 0 at the lowest, 1 at the highest, with ``F`` the
        Hoelder scale of neighbouring samples' ranks when the search gives their pairs
        (:meth:`refresh`, :func:`~viewplan.optimize.region_kernels.edge_rank_scale`;
        the Delaunay search does), else ``RANK_F``.
        Depth is replaced by order, so a deep narrow well is no more surprising than a
        shallow one and huge penalties weigh no more than the worst ordinary value
        (measured in benchmarks/results/tuning.md). Censored values
        (:func:`plateau_level`) rank as the worst ordinary one. Ranks have no
        natural floor, so ``f_min`` is not used in the density (it is still tracked
        and reported).
    ``"cap"``
        the raw values clipped to a robust cap, ``F`` and the cap from
        :func:`robust_scale`, ``f_min`` bounding the density (the paper's form).

    ``F``, the cap or rank levels, and the effective ``f_min`` are estimated from the
    observed values and *frozen*: :meth:`refresh` re-estimates them and reports whether
    they moved enough (``F`` by more than a factor 1.25, ``f_min`` switching, the
    sample count doubling, or a plateau appearing or vanishing) that every region must
    be re-scored. Between refreshes the model is fixed, so a region's expected gain can
    only fall as ``f_best`` falls and queue keys are exact upper bounds; re-scoring at a
    refresh (O(regions), vectorised) is amortised because the estimates settle as data
    come in.

    Parameters
    ----------
    dim : search dimension; lengths are in unit-cube coordinates.
    nu : volatility index (> 0).
    density : one of :data:`DENSITIES`.
    f_min : strict lower bound on f, ``-inf`` for none, or ``None`` (auto: 0 while every
        observed value is >= 0, the paper's nonnegative badness, else none). An explicit
        bound that an observed value undercuts is dropped (treated as ``-inf``).
    F : fixed function scale in model units (ranks, or f), or ``None`` to estimate it.
    L : length scale, unit-cube units (``None``: the cube diameter ``sqrt(dim)``).
    transform : one of :data:`TRANSFORMS`.
    margin : a sample counts as a gain only below ``f_best - margin * F`` (>= 0). The local
        polish refines the basin of the best sample far faster than region splitting,
        so the region search should value only clear improvements; without a margin it
        keeps splitting ever smaller simplices around its best sample
        (benchmarks/results/tuning.md). On the cap scale the margin never takes the
        reference below halfway from ``f_best`` to ``f_min``.

    Attributes
    ----------
    spread : robust spread of the raw values (``F`` of :func:`robust_scale`), in f units,
        whatever the transform (for tolerances on raw values).
    """

    def __init__(
        self,
        dim: int,
        *,
        nu: float = 1.0,
        density: str = "linexp",
        f_min: float | None = None,
        F: float | None = None,
        L: float | None = None,
        transform: str = "rank",
        margin: float = 0.1,
    ) -> None:
        if density not in DENSITIES:
            raise ViewplanValueError(f"option density must be one of {DENSITIES}, got {density!r}")
        if transform not in TRANSFORMS:
            raise ViewplanValueError(
                f"option transform must be one of {TRANSFORMS}, got {transform!r}"
            )
        for name, value in (("nu", nu), ("F", F), ("L", L)):
            if value is not None and not (math.isfinite(float(value)) and float(value) > 0):
                raise ViewplanValueError(f"option {name} must be a positive number, got {value!r}")
        if f_min is not None and (math.isnan(float(f_min)) or float(f_min) == math.inf):
            raise ViewplanValueError(f"option f_min must be a number or -inf, got {f_min!r}")
        if not (math.isfinite(float(margin)) and float(margin) >= 0):
            raise ViewplanValueError(f"option margin must be a number >= 0, got {margin!r}")
        self.nu = float(nu)
        self.margin = float(margin)
        self.density = density
        self.transform = transform
        self.f_min_option = None if f_min is None else float(f_min)
        self.F_option = None if F is None else float(F)
        self.L = math.sqrt(dim) if L is None else float(L)
        self.F = 0.0 if F is None else float(F)
        self.spread = 0.0
        self.cap = math.inf
        self.plateau = math.inf
        self.f_min = -math.inf
        self._ranks = RankTable(np.zeros(0))
        self._count = 0  # number of values at the last move

    def refresh(
        self, values: np.ndarray, neighbours: tuple[np.ndarray, np.ndarray] | None = None
    ) -> bool:
        """Re-estimate from all observed ``values`` (n,); True if regions need re-scoring.

        ``neighbours``, optional: ``(pairs, lengths)``, pairs (k, 2) of indices into
        ``values`` of neighbouring samples (a triangulation's edges) and their lengths
        (k,) in unit-cube units. On the rank scale ``F`` is then estimated from them
        (:func:`~viewplan.optimize.region_kernels.edge_rank_scale`) instead of the fixed
        :data:`RANK_F`.
        """
        finite = np.sort(values[np.isfinite(values)])  # one sort for plateau and ranks
        plateau = plateau_level(finite)
        ordinary = finite[: np.searchsorted(finite, plateau)]  # values < plateau, sorted
        spread, cap = robust_scale(ordinary)
        if self._count and plateau == self.plateau:  # samples crowd into basins: no fall
            spread, cap = max(spread, self.spread), max(cap, self.cap)
        cap = min(cap, plateau)
        ranks = RankTable(ordinary) if self.transform == "rank" else self._ranks
        if self.F_option is not None:
            F = self.F_option
        elif self.transform == "rank":
            F = RANK_F if spread > 0.0 else 0.0
            if neighbours is not None and spread > 0.0:
                # the rank scale of the edges between ordinary values, in one compiled pass
                pairs, lengths = neighbours
                F = region_kernels.edge_rank_scale(
                    values, pairs, lengths, plateau, ranks.distinct, ranks.padded, self.L,
                    self.nu,
                ) or F  # fmt: skip
        else:
            F = spread
        low = float(np.min(values))
        if self.f_min_option is None:
            f_min = 0.0 if low >= 0.0 else -math.inf
        else:
            f_min = self.f_min_option if low >= self.f_min_option else -math.inf
        moved = (
            not (0.8 * self.F <= F <= 1.25 * self.F)
            or f_min != self.f_min
            or values.size >= 2 * self._count
            or math.isfinite(plateau) != math.isfinite(self.plateau)
        )
        if moved:
            self.F, self.spread, self.cap, self.f_min = F, spread, cap, f_min
            self.plateau = plateau
            self._count = values.size
            self._ranks = ranks  # censored values rank as the worst ordinary one
        return moved

    @property
    def rank_table(self) -> RankTable:
        """The levels :meth:`model_values` ranks against (since the last move), for
        compiled callers that rank values themselves."""
        return self._ranks

    def model_values(self, values: Any, out: np.ndarray | None = None) -> np.ndarray:
        """Values as the model sees them: ranks, or clipped to ``cap`` (inf included);
        written into ``out`` (1-D, values' shape) when given."""
        if self.transform == "rank":
            return self._ranks(values, out)
        return cast(np.ndarray, np.minimum(values, self.cap, out=out))

    def gain(self, f_lin: np.ndarray, dx: np.ndarray, f_best: float) -> np.ndarray:
        """Expected gain (m,), model units, at candidates with (model-unit) interpolant
        ``f_lin`` and distance ``dx``; ``f_best`` is a raw value."""
        mu = variation_scale(dx, self.F, self.L, self.nu)
        reference, f_min = self.reference(f_best)
        return expected_gain(f_lin, mu, reference, f_min, self.density)

    def reference(self, f_best: float) -> tuple[float, float]:
        """The level gains are measured against and the density's lower bound, model
        units, for the raw best value ``f_best``: ``f_best`` less the margin, and
        ``f_min`` (``-inf`` on ranks)."""
        if self.transform == "rank":
            return float(self.model_values(f_best)) - self.margin * self.F, -math.inf
        # the margin never takes the reference below halfway to f_min (no gain at all)
        margin = min(self.margin * self.F, 0.5 * (f_best - self.f_min))
        return f_best - margin, self.f_min
