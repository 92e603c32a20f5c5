"""Compiled (numba) per-region arithmetic of the probabilistic searches.

:class:`~viewplan.optimize.probabilistic.DelaunaySearch` calls these on the new simplices
of an insertion at once, instead of ~40 numpy calls on arrays of 3-30 rows. They follow
the numpy reference functions step by step:

- :func:`simplex_geometry` is :func:`~viewplan.optimize.probabilistic.simplex_candidates`
  (candidate, interpolation weights, ``dx``), written into the search's per-row arrays.
  Its circumcentre solves use one LU factorisation with partial pivoting; the flatness
  test (condition number > ``flat_condition``) is decided by the bound
  ``||E||_F ||E^-1||_F`` from those factors when it is 10 times below the limit, else by
  the singular values (one-sided Jacobi). Results agree with numpy's
  LAPACK calls to rounding (~1e-15), not bit for bit; an exactly singular edge matrix
  counts as flat (numpy raises there).
- :func:`gain` is :func:`~viewplan.optimize.models.expected_gain` for one region, for
  the ``"linexp"`` and ``"exponential"`` densities (the ``"gaussian"`` one stays in numpy),
  the same closed forms in the same order of operations.
- :func:`ranks` is :class:`~viewplan.optimize.models.RankTable`'s lookup.
- :func:`simplex_gains` combines the two: the interpolant of the vertices' model values
  at each candidate, its variation scale and its expected gain.
- :func:`queue_new_simplices` is what a sample's tell does with the simplices it made:
  geometry, gains, queue pushes and the peek at the new head in one call;
  :func:`best_simplex` the queue's head with its stale entries re-scored in the same
  call.

Density codes: :data:`DENSITY_CODES`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, TypeVar, cast

import numpy as np
from numba import njit

from viewplan.optimize.delaunay import INSERTION_COUNTERS, INSERTION_ID_OF
from viewplan.optimize.delaunay_kernels import DONE, insert_point
from viewplan.optimize.lu_kernels import lu_factor, lu_solve
from viewplan.optimize.region_queue import STALE, compact, head, push

Array = np.ndarray[Any, Any]
_F = TypeVar("_F", bound=Callable[..., Any])

DENSITY_CODES = {"linexp": 0, "exponential": 1}  # densities compiled here
_SERIES_BELOW = 0.5  # as in viewplan.optimize.models
_SERIES_TERMS = 18
_JACOBI_SWEEPS = 60
# Horner coefficients of the ramp integrals' series (models._ramp_integral), rows n = 0, 1
_RAMP_SERIES = np.array(
    [
        [(-1) ** j / (math.factorial(j) * (j + n + 1) * (j + n + 2)) for j in range(_SERIES_TERMS)]
        for n in (0, 1)
    ]
)
# int_0^D v exp(-v) dv = sum_j (-1)^j D^(j+2) / (j! (j+2)), for small D
_GAMMA2_SERIES = np.array([(-1) ** j / (math.factorial(j) * (j + 2)) for j in range(_SERIES_TERMS)])


def _compiled(function: _F) -> _F:
    """``numba.njit(cache=True)``, typed for mypy (numba ships no type hints)."""
    return cast(_F, njit(cache=True)(function))


# -- geometry ---------------------------------------------------------------------
@_compiled
def _singular_ratio_ok(a: Array, flat_condition: float) -> bool:
    """Whether the smallest singular value of square ``a`` (overwritten) exceeds the
    largest / ``flat_condition`` (False for non-finite entries), by one-sided Jacobi."""
    d = a.shape[0]
    for _ in range(_JACOBI_SWEEPS):
        rotated = False
        for p in range(d - 1):
            for q in range(p + 1, d):
                alpha = 0.0
                beta = 0.0
                gamma = 0.0
                for t in range(d):
                    alpha += a[p, t] * a[p, t]
                    beta += a[q, t] * a[q, t]
                    gamma += a[p, t] * a[q, t]
                if gamma == 0.0 or abs(gamma) <= 1e-15 * math.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                tan = math.copysign(1.0, zeta) / (abs(zeta) + math.sqrt(1.0 + zeta * zeta))
                cos = 1.0 / math.sqrt(1.0 + tan * tan)
                sin = cos * tan
                for t in range(d):
                    ap, aq = a[p, t], a[q, t]
                    a[p, t] = cos * ap - sin * aq
                    a[q, t] = sin * ap + cos * aq
        if not rotated:
            break
    largest = 0.0
    smallest = math.inf
    for p in range(d):
        norm2 = 0.0
        for t in range(d):
            norm2 += a[p, t] * a[p, t]
        norm = math.sqrt(norm2)
        if math.isnan(norm):
            return False
        largest = max(largest, norm)
        smallest = min(smallest, norm)
    return smallest > largest / flat_condition


@_compiled
def _circumcentre(edges: Array, norms2: Array, lu: Array, perm: Array, offset: Array,
                  lam: Array, half: Array, z: Array) -> bool:  # fmt: skip
    """``offset`` with ``edges @ offset = norms2 / 2`` (the circumcentre minus v0) and
    ``lam`` with ``edges.T @ lam = offset`` (its barycentric coordinates 1..d).
    ``half``, ``z`` (d,): scratch."""
    d = edges.shape[0]
    lu[:, :] = edges
    if not lu_factor(lu, perm):
        return False
    for r in range(d):
        half[r] = 0.5 * norms2[r]
    lu_solve(lu, perm, half, offset)
    # A^T = U^T L^T P: U^T z = offset, L^T w = z, lam = P^T w
    for r in range(d):
        acc = offset[r]
        for t in range(r):
            acc -= lu[t, r] * z[t]
        z[r] = acc / lu[r, r]
    for r in range(d - 1, -1, -1):
        acc = z[r]
        for t in range(r + 1, d):
            acc -= lu[t, r] * z[t]
        z[r] = acc
    for r in range(d):
        lam[perm[r]] = z[r]
    return bool(np.all(np.isfinite(offset)) and np.all(np.isfinite(lam)))


@_compiled
def _triangular_inverse_norms2(lu: Array, column: Array) -> float:
    """``||L^-1||_F^2 ||U^-1||_F^2`` for the factors ``lu`` of :func:`lu_factor`
    (unit ``L`` below the diagonal, ``U`` on and above it), column by column of each
    inverse, dividing by ``U``'s diagonal through its reciprocals (``column`` (2 d,):
    scratch)."""
    d = lu.shape[0]
    lower2 = 0.0
    upper2 = 0.0
    reciprocal = column[d:]  # of U's diagonal
    for r in range(d):
        reciprocal[r] = 1.0 / lu[r, r]
    for j in range(d):
        # L x = e_j: x[:j] = 0, x[j] = 1, rows below by forward substitution
        lower2 += 1.0
        for r in range(j + 1, d):
            acc = -lu[r, j]
            for t in range(j + 1, r):
                acc -= lu[r, t] * column[t]
            column[r] = acc
            lower2 += acc * acc
        # U x = e_j: x[j + 1:] = 0, rows j, j - 1, ... by back substitution
        column[j] = reciprocal[j]
        upper2 += column[j] * column[j]
        for r in range(j - 1, -1, -1):
            acc = 0.0
            for t in range(r + 1, j + 1):
                acc -= lu[r, t] * column[t]
            column[r] = acc * reciprocal[r]
            upper2 += column[r] * column[r]
    return lower2 * upper2


@_compiled
def _well_conditioned(a: Array, lu: Array, perm: Array, flat_condition: float,
                      column: Array, unit: Array, scratch: Array) -> bool:  # fmt: skip
    """Whether ``||a||_F ||a^-1||_F`` (>= the 2-norm condition number) is below
    ``flat_condition / 10``, with ``lu``, ``perm`` the factors of ``a``: then the
    singular values need not be computed (the test is decided with a margin).

    First by the cheaper, larger ``||a||_F ||L^-1||_F ||U^-1||_F`` (``a^-1 = U^-1
    L^-1 P``): when that passes, so does ``||a||_F ||a^-1||_F`` (up to rounding, where
    the singular values pass too, the condition number being ~10 times below the
    limit), which is only worked out (by d solves) when it does not. ``column``,
    ``unit`` (d,), ``scratch`` (2 d,): scratch, ``unit`` all zeros (and left so)."""
    d = a.shape[0]
    norm2 = 0.0
    for r in range(d):
        for t in range(d):
            norm2 += a[r, t] * a[r, t]
    if math.sqrt(norm2 * _triangular_inverse_norms2(lu, scratch)) * (1.0 + 1e-6) < (
        0.1 * flat_condition
    ):
        return True
    inverse2 = 0.0
    for j in range(d):  # column j of a^-1
        unit[j] = 1.0
        lu_solve(lu, perm, unit, column)
        unit[j] = 0.0
        for r in range(d - 1, -1, -1):
            inverse2 += column[r] * column[r]
    bound = math.sqrt(norm2 * inverse2)
    return bound * (1.0 + 1e-6) < 0.1 * flat_condition


@_compiled
def simplex_geometry(
    points: Array, tri_vertices: Array, rows: Array, flat_condition: float,
    sx_verts: Array, sx_weights: Array, sx_dx: Array, sx_cand: Array,
) -> None:  # fmt: skip
    """Candidate, weights and ``dx`` of the simplices in storage ``rows`` (m,).

    ``points`` (n, d) vertex coordinates, ``tri_vertices`` (rows, d+1) the simplices'
    vertex ids; writes ``sx_verts[row]`` (d+1,) int, ``sx_weights[row]`` (d+1,),
    ``sx_dx[row]`` and ``sx_cand[row]`` (d,) for each row, as
    :func:`~viewplan.optimize.probabilistic.simplex_candidates` computes them.
    """
    d = points.shape[1]
    k = d + 1
    corners = np.empty((k, d))
    edges = np.empty((d, d))
    work = np.empty((d, d))
    norms2 = np.empty(d)
    perm = np.empty(d, dtype=np.int64)
    offset = np.empty(d)
    lam = np.empty(d)
    bary = np.empty(k)
    column = np.empty(d)
    unit = np.zeros(d)
    half = np.empty(d)
    z = np.empty(d)
    scratch = np.empty(2 * d)
    for row in rows:
        for c in range(k):
            sx_verts[row, c] = tri_vertices[row, c]
            for t in range(d):
                corners[c, t] = points[tri_vertices[row, c], t]
        for r in range(d):
            for t in range(d):
                edges[r, t] = corners[r + 1, t] - corners[0, t]
        for r in range(d):
            acc = 0.0
            for t in range(d):
                acc += edges[r, t] * edges[r, t]
            norms2[r] = acc
        # longest edge: first maximum of the (k, k) table of squared lengths, row-major
        # (numpy's argmax in simplex_candidates). The table is symmetric bit for bit
        # with a zero diagonal (its column 0 below the diagonal is zero), so its first
        # maximum lies above the diagonal: only that half is scanned
        best_i, best_j, longest = 0, 0, 0.0
        for i in range(k):
            for j in range(i + 1, k):
                if i == 0:
                    length2 = norms2[j - 1]
                else:
                    gram = 0.0
                    for t in range(d):
                        gram += edges[i - 1, t] * edges[j - 1, t]
                    length2 = norms2[i - 1] + norms2[j - 1] - 2.0 * gram
                if length2 > longest:
                    best_i, best_j, longest = i, j, length2
        inside = _circumcentre(edges, norms2, work, perm, offset, lam, half, z)
        if inside and not _well_conditioned(
            edges, work, perm, flat_condition, column, unit, scratch
        ):
            work[:, :] = edges
            inside = _singular_ratio_ok(work, flat_condition)
        if inside:
            total = 0.0
            for r in range(d):
                total += lam[r]
            bary[0] = 1.0 - total
            for r in range(d):
                bary[r + 1] = lam[r]
            for c in range(k):
                if not bary[c] >= -1e-12:
                    inside = False
        if inside:
            for t in range(d):
                sx_cand[row, t] = corners[0, t] + offset[t]
            total = 0.0
            for c in range(k):
                bary[c] = max(bary[c], 0.0)
                total += bary[c]
            for c in range(k):
                sx_weights[row, c] = bary[c] / total
        else:
            for t in range(d):
                sx_cand[row, t] = 0.5 * (corners[best_i, t] + corners[best_j, t])
            for c in range(k):
                sx_weights[row, c] = 0.0
            sx_weights[row, best_i] += 0.5
            sx_weights[row, best_j] += 0.5
        nearest = math.inf
        for c in range(k):
            acc = 0.0
            for t in range(d):
                gap = corners[c, t] - sx_cand[row, t]
                acc += gap * gap
            nearest = min(nearest, acc)
        sx_dx[row] = math.sqrt(nearest)


@_compiled
def jittered_candidates(
    sx_cand: Array, sx_dx: Array, rows: Array, jitter: float, uniform: Array, bounds: Array
) -> Array:  # fmt: skip
    """Box points (m, d) to sample for the simplices at storage ``rows`` (m,): each
    candidate moved by ``jitter * dx * shake``, ``shake = -1 + 2 uniform`` in [-1, 1]
    (``uniform`` (m, d) in [0, 1]; 0.5: no shake) along the coordinates strictly
    inside the unit cube (points on a box face stay on it), clipped to the unit cube,
    mapped to the box ``bounds`` (d, 2) and clipped to it: numpy's arithmetic in
    numpy's order."""
    m, d = uniform.shape
    out = np.empty((m, d))
    for i in range(m):
        step = jitter * sx_dx[rows[i]]
        for t in range(d):
            unit = sx_cand[rows[i], t]
            inside = 1.0 if 0.0 < unit < 1.0 else 0.0
            shake = -1.0 + 2.0 * uniform[i, t]
            unit = min(max(unit + step * (shake * inside), 0.0), 1.0)
            low, high = bounds[t, 0], bounds[t, 1]
            out[i, t] = min(max(low + unit * (high - low), low), high)
    return out


@_compiled
def unit_points(xs: Array, bounds: Array) -> Array:
    """Box points ``xs`` (k, d) in the unit cube of the box ``bounds`` (d, 2), clipped
    to it: ``np.minimum(np.maximum(to_unit(bounds, xs), 0.0), 1.0)`` with numpy's
    arithmetic and its rules (NaN kept, -0.0 to 0.0)."""
    k, d = xs.shape
    out = np.empty((k, d))
    for i in range(k):
        for t in range(d):
            low = bounds[t, 0]
            unit = (xs[i, t] - low) / (bounds[t, 1] - low)
            if not (unit > 0.0 or unit != unit):  # np.maximum(unit, 0.0)
                unit = 0.0
            if not (unit < 1.0 or unit != unit):  # np.minimum(unit, 1.0)
                unit = 1.0
            out[i, t] = unit
    return out


@_compiled
def box_points(units: Array, bounds: Array) -> Array:
    """Unit-cube points ``units`` (k, d) clipped to the cube, mapped to the box
    ``bounds`` (d, 2) and clipped to it: ``np.minimum(np.maximum(to_box(bounds,
    units.clip(0.0, 1.0)), low), high)`` with numpy's arithmetic and its rules (NaN
    kept; ``clip`` keeps -0.0, ``np.maximum`` / ``np.minimum`` return the bound on a
    tie)."""
    k, d = units.shape
    out = np.empty((k, d))
    for i in range(k):
        for t in range(d):
            unit = units[i, t]
            if unit < 0.0:  # ndarray.clip(0.0, 1.0)
                unit = 0.0
            elif unit > 1.0:
                unit = 1.0
            low, high = bounds[t, 0], bounds[t, 1]
            point = low + unit * (high - low)
            if not (point > low or point != point):  # np.maximum(point, low)
                point = low
            if not (point < high or point != point):  # np.minimum(point, high)
                point = high
            out[i, t] = point
    return out


@_compiled
def edge_lengths(points: Array, pairs: Array, out: Array) -> None:
    """``out[i]`` the length of edge ``pairs[i]`` (k, 2) between ``points`` (n, d):
    ``np.linalg.norm(points[a] - points[b])``'s arithmetic (squares summed in order)."""
    for i in range(pairs.shape[0]):
        a, b = pairs[i, 0], pairs[i, 1]
        total = 0.0
        for t in range(points.shape[1]):
            delta = points[a, t] - points[b, t]
            total += delta * delta
        out[i] = math.sqrt(total)


# -- model values -----------------------------------------------------------------
@_compiled
def ranks(values: Array, distinct: Array, padded: Array, out: Array) -> None:
    """:class:`~viewplan.optimize.models.RankTable` lookups: ``out[i]`` the rank of
    ``values[i]`` (m,) among the sorted ``distinct`` levels (>= 2) with mean ranks
    ``padded`` (0, ranks..., 1); NaN sorts above every level, as in numpy."""
    n = distinct.shape[0]
    for i in range(values.shape[0]):
        value = values[i]
        if math.isnan(value):
            upper = n
        else:  # first level >= value
            low, high = 0, n
            while low < high:
                middle = (low + high) // 2
                if distinct[middle] < value:
                    low = middle + 1
                else:
                    high = middle
            upper = low
        if distinct[min(upper, n - 1)] == value:
            out[i] = padded[upper + 1]
        elif upper == 0:
            out[i] = 0.0
        else:
            out[i] = 0.5 * (padded[upper] + padded[upper + 1])


@_compiled
def rank_levels(levels: Array) -> tuple[Array, Array]:
    """The distinct levels (m,) of the sorted ``levels`` (n,) and their mean ranks
    padded with 0 below and 1 above (m + 2,), as :class:`~viewplan.optimize.models.
    RankTable` takes them: ``np.unique(levels, return_counts=True)`` and
    ``(np.cumsum(counts) - 0.5 * (counts + 1)) / max(n - 1, 1)`` with numpy's
    arithmetic."""
    n = levels.shape[0]
    m = 0
    for i in range(n):
        if i == 0 or levels[i] != levels[i - 1]:
            m += 1
    distinct = np.empty(m)
    padded = np.empty(m + 2)
    padded[0] = 0.0
    padded[m + 1] = 1.0
    scale = float(max(n - 1, 1))
    j = start = 0
    for i in range(n):
        if i == 0 or levels[i] != levels[i - 1]:
            distinct[j] = levels[i]
            start = i
            j += 1
        if i == n - 1 or levels[i + 1] != levels[i]:  # the last of level j - 1
            padded[j] = (float(i + 1) - 0.5 * float(i + 1 - start + 1)) / scale
    return distinct, padded


@_compiled
def plateau_start(v: Array, below: int, on: int, gap: float) -> int:
    """Index of the first value of the plateau of the sorted values ``v`` (n,), -1 for
    none: the first ``k`` in ``[below, n - on]`` where ``v[k - 1] - v[0] > 0``,
    ``v[k] - v[k - 1] > gap * (v[k - 1] - v[0])`` and ``gap * (v[k] - v[k - 1]) >
    v[-1] - v[k]`` (:func:`~viewplan.optimize.models.plateau_level`'s test)."""
    n = v.shape[0]
    for k in range(max(below, 1), n - on + 1):
        spread_below = v[k - 1] - v[0]
        jump = v[k] - v[k - 1]
        if spread_below > 0.0 and jump > gap * spread_below and gap * jump > v[n - 1] - v[k]:
            return k
    return -1


@_compiled
def edge_rank_scale(
    values: Array, pairs: Array, lengths: Array, plateau: float, distinct: Array,
    padded: Array, L: float, nu: float,
) -> float:  # fmt: skip
    """Hoelder scale ``F`` of ``|r_a - r_b| <= F (length / L)^nu`` typical of
    neighbouring samples, ``r`` the ranks of the model (as :func:`ranks`, all 0 with
    fewer than two ``distinct`` levels): the median of ``|r_a - r_b| / (length / L)^nu``
    over the edges ``pairs`` (k, 2) between ``values`` (n,) below ``plateau`` whose
    ``lengths`` (k,) are > 0, with numpy's arithmetic; 0 without such an edge."""
    ranked = np.zeros(values.shape[0])
    if distinct.shape[0] >= 2:
        ranks(values, distinct, padded, ranked)
    ratios = np.empty(pairs.shape[0])
    count = 0
    for i in range(pairs.shape[0]):
        a, b = pairs[i, 0], pairs[i, 1]
        if values[a] < plateau and values[b] < plateau and lengths[i] > 0.0:
            ratios[count] = abs(ranked[a] - ranked[b]) / variation_scale(lengths[i], 1.0, L, nu)
            count += 1
    return float(np.median(ratios[:count])) if count else 0.0


# -- expected gains ---------------------------------------------------------------
@_compiled
def _ramp_integral(D: float, n: int) -> float:
    """``int_0^D (D - v) v**n exp(-v) dv`` for n in {0, 1} (models._ramp_integral)."""
    if D < _SERIES_BELOW:
        series = 0.0
        for j in range(_SERIES_TERMS - 1, -1, -1):
            series = _RAMP_SERIES[n, j] + D * series
        return series * D ** (n + 2)
    return D - (n + 1) + (n * D + n + 1) * math.exp(-D)


@_compiled
def _gamma2(D: float) -> float:
    """Regularised lower incomplete gamma ``P(2, D) = int_0^D v exp(-v) dv``, D >= 0."""
    if D < _SERIES_BELOW:
        series = 0.0
        for j in range(_SERIES_TERMS - 1, -1, -1):
            series = _GAMMA2_SERIES[j] + D * series
        return series * D * D
    return 1.0 - (1.0 + D) * math.exp(-D)


@_compiled
def _laplace_gain(alpha: float, beta: float) -> float:
    """models._laplace_gain for one region."""
    if alpha == -math.inf:
        if beta <= 0.0:
            return 0.5 * math.exp(min(beta, 0.0))
        return beta + 0.5 * math.exp(-abs(beta))
    D = max(beta - alpha, 0.0)
    if not D > 0.0:
        return 0.0
    A = max(-alpha, 0.0)
    Z = 2.0 - math.exp(-A)
    if alpha >= 0.0:
        return _ramp_integral(D, 0)
    if beta <= 0.0:
        return math.exp(min(beta, 0.0)) * _gamma2(D) / Z
    mean = (1.0 + A) * math.exp(-min(A, 700.0)) / Z if A < 700.0 else 0.0
    return beta - mean + math.exp(-max(beta, 0.0)) / Z


@_compiled
def _linexp_gain(alpha: float, beta: float) -> float:
    """models._linexp_gain for one region (finite alpha)."""
    D = max(beta - alpha, 0.0)
    if not D > 0.0:
        return 0.0
    A = max(-alpha, 0.0)
    eA = math.exp(-A)
    Z = 2.0 * A + eA
    k = _ramp_integral(D, 1)
    if alpha >= 0.0:
        return k
    if beta <= 0.0:
        return math.exp(min(beta, 0.0)) * k / Z
    mean = (4.0 - (A + 2.0) * eA) / Z
    return beta - mean + math.exp(-max(beta, 0.0)) * (2.0 + D) / Z


@_compiled
def gain(f_lin: float, mu: float, f_best: float, f_min: float, density: int) -> float:
    """``E[max(f_best - f, 0)]`` for one region (models.expected_gain); ``density`` a
    :data:`DENSITY_CODES` value."""
    positive = mu > 0.0
    safe_mu = mu if positive else 1.0
    alpha = (f_min - f_lin) / safe_mu if math.isfinite(f_min) else -math.inf
    beta = (f_best - f_lin) / safe_mu
    if not positive:
        return max(f_best - max(f_lin, f_min), 0.0)
    if density == 0 and math.isfinite(alpha):
        standard = _linexp_gain(alpha, beta)
    else:
        standard = _laplace_gain(alpha, beta)
    return max(safe_mu * standard, 0.0)


@_compiled
def variation_scale(dx: float, F: float, L: float, nu: float) -> float:
    """``F (dx / L)^nu`` as numpy computes it (``x ** 0.5`` is ``sqrt(x)`` there,
    ``x ** 2`` is ``x * x``)."""
    x = dx / L
    if nu == 0.5:
        return F * math.sqrt(x)
    if nu == 2.0:
        return F * (x * x)
    if nu == 1.0:
        return F * x
    return F * float(x**nu)


@_compiled
def region_gain(
    f_lin: float, dx: float, F: float, L: float, nu: float, f_best: float, f_min: float,
    density: int,
) -> float:  # fmt: skip
    """:func:`gain` of a region whose candidate has interpolant ``f_lin`` and distance
    ``dx``, with the variation scale ``mu = F (dx / L)^nu``."""
    return gain(f_lin, variation_scale(dx, F, L, nu), f_best, f_min, density)


PAIRWISE_BLOCK = 128  # numpy sums up to this many elements in one unrolled block


@_compiled
def _pairwise_sum(a: Array) -> float:
    """``a.sum()`` in numpy's order (bit for bit) for ``len(a) <= PAIRWISE_BLOCK``."""
    n = a.shape[0]
    if n < 8:
        total = 0.0
        for i in range(n):
            total += a[i]
        return total
    r = np.empty(8)
    for j in range(8):
        r[j] = a[j]
    i = 8
    while i < n - n % 8:
        for j in range(8):
            r[j] += a[i + j]
        i += 8
    total = float(((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7])))
    while i < n:
        total += a[i]
        i += 1
    return total


@_compiled
def box_gains(
    boxes: Array, box_lo: Array, box_hi: Array, box_corners: Array, vertex_values: Array,
    steps: float, F: float, L: float, nu: float, f_best: float, f_min: float, density: int,
    out: Array,
) -> None:  # fmt: skip
    """Expected gains (m,) into ``out`` of the tree's ``boxes`` (m,): ``f_lin`` the mean
    of the corners' model values ``vertex_values[box_corners[box]]`` (at most
    ``PAIRWISE_BLOCK`` corners), ``dx`` half the
    diagonal of the integer box ``[box_lo, box_hi]`` in units of ``steps`` grid steps."""
    k = box_corners.shape[1]
    d = box_lo.shape[1]
    values = np.empty(k)
    for i in range(boxes.shape[0]):
        box = boxes[i]
        for c in range(k):
            values[c] = vertex_values[box_corners[box, c]]
        f_lin = _pairwise_sum(values) / k
        diagonal2 = 0.0
        for t in range(d):
            side = (box_hi[box, t] - box_lo[box, t]) / steps
            diagonal2 += side * side
        out[i] = region_gain(f_lin, 0.5 * math.sqrt(diagonal2), F, L, nu, f_best, f_min, density)


@_compiled
def gains(f_lin: Array, mu: Array, f_best: float, f_min: float, density: int,
          out: Array) -> None:  # fmt: skip
    """:func:`gain` of each region: ``out[i]`` for ``f_lin[i]``, ``mu[i]`` (m,)."""
    for i in range(f_lin.shape[0]):
        out[i] = gain(f_lin[i], mu[i], f_best, f_min, density)


@_compiled
def simplex_gains(
    rows: Array, sx_verts: Array, sx_weights: Array, sx_dx: Array, vertex_values: Array,
    F: float, L: float, nu: float, f_best: float, f_min: float, density: int, out: Array,
) -> None:  # fmt: skip
    """Expected gains (m,) into ``out`` of the simplices in storage ``rows`` (m,).

    ``vertex_values`` (n,) are the vertices' values as the model sees them; ``f_lin`` is
    the weights' interpolant clipped to the vertex values' range, ``mu = F (dx / L)^nu``.
    """
    k = sx_verts.shape[1]
    for i in range(rows.shape[0]):
        row = rows[i]
        f_lin = 0.0
        low = math.inf
        high = -math.inf
        for c in range(k):
            value = vertex_values[sx_verts[row, c]]
            f_lin += sx_weights[row, c] * value
            low = min(low, value)
            high = max(high, value)
        f_lin = min(max(f_lin, low), high)
        out[i] = region_gain(f_lin, sx_dx[row], F, L, nu, f_best, f_min, density)


# queue_new_simplices' float params and int codes, in this order
PARAM_F, PARAM_L, PARAM_NU, PARAM_REFERENCE, PARAM_F_MIN = range(5)
PARAM_PRUNE, PARAM_CAP, PARAM_FLAT = range(5, 8)
CODE_DENSITY, CODE_TRANSFORM, CODE_STAMP = range(3)
RANKS, CAPPED = 0, 1  # transforms: VariationModel.transform "rank", "cap"


@_compiled
def model_values(
    vertex_f: Array, vertex_m: Array, start: int, stop: int, transform: int,
    distinct: Array, padded: Array, cap: float,
) -> None:  # fmt: skip
    """Model values of vertices ``start..stop - 1`` (``vertex_f``) into ``vertex_m``, as
    :meth:`~viewplan.optimize.models.VariationModel.model_values` takes them: ranks
    among the sorted ``distinct`` levels (``padded``: their mean ranks; all 0 below two
    levels) for RANKS, else ``np.minimum(f, cap)`` (NaN kept)."""
    if transform == RANKS:
        if distinct.shape[0] < 2:
            vertex_m[start:stop] = 0.0
        else:
            ranks(vertex_f[start:stop], distinct, padded, vertex_m[start:stop])
        return
    for vertex in range(start, stop):
        f = vertex_f[vertex]
        vertex_m[vertex] = f if (f < cap or f != f) else cap


@_compiled
def queue_new_simplices(
    points: Array, tri_vertices: Array, owner: Array, ids: Array, rows: Array,
    n_created: int, sx_verts: Array, sx_weights: Array, sx_dx: Array, sx_cand: Array,
    vertex_f: Array, vertex_m: Array, m_count: int, n_points: int, distinct: Array,
    padded: Array, params: Array, codes: Array, keys: Array, ints: Array, size: int,
    compact_at: int, stale: Array,
) -> tuple[int, int, int, int, float, int, int]:  # fmt: skip
    """Score and queue the simplices ``ids`` (m,) kept at storage ``rows`` (m,) that
    are still alive (``owner[row] == id``), the first ``n_created`` of them new, then
    peek at the queue's head.

    The model values of the vertices from ``m_count`` to ``n_points`` are taken
    first (:func:`model_values`, into ``vertex_m``). The alive simplices are moved to
    the front of ``ids`` and ``rows`` (in order); the new ones among them get their
    geometry (:func:`simplex_geometry`), all of them their gains
    (:func:`simplex_gains`), pushed into the queue's ``keys``, ``ints`` (room reserved
    by the caller) as :func:`~viewplan.optimize.region_queue.push` does. If any was
    pushed and the queue holds more than ``compact_at`` entries, its dead entries are
    dropped (:func:`~viewplan.optimize.region_queue.compact`). Last, the head is found
    as :func:`best_simplex` finds it, not popped. ``params`` (float: F, L, nu, the
    reference level, f_min, the prune level, the cap, the flat condition) and
    ``codes`` (int: density, transform, stamp) in the order of the PARAM_ and CODE_
    constants.
    Returns (new queue size, queue size after the compaction or -1 without one, the
    count of valid model values, and the head's status, gain, region and row).
    """
    F, L, nu = params[PARAM_F], params[PARAM_L], params[PARAM_NU]
    reference, f_min, prune = params[PARAM_REFERENCE], params[PARAM_F_MIN], params[PARAM_PRUNE]
    density, stamp = codes[CODE_DENSITY], codes[CODE_STAMP]
    if m_count < n_points:
        model_values(vertex_f, vertex_m, m_count, n_points, codes[CODE_TRANSFORM], distinct,
                     padded, params[PARAM_CAP])  # fmt: skip
        m_count = n_points
    count = 0
    created = 0
    for i in range(ids.shape[0]):
        if owner[rows[i]] == ids[i]:
            ids[count] = ids[i]
            rows[count] = rows[i]
            count += 1
            if i < n_created:
                created += 1
    simplex_geometry(points, tri_vertices, rows[:created], params[PARAM_FLAT],
                     sx_verts, sx_weights, sx_dx, sx_cand)  # fmt: skip
    gains = np.empty(count)
    simplex_gains(rows[:count], sx_verts, sx_weights, sx_dx, vertex_m,
                  F, L, nu, reference, f_min, density, gains)  # fmt: skip
    size = push(keys, ints, size, gains, ids[:count], rows[:count], stamp, prune)
    compacted = -1
    if count and size > compact_at:
        size = compact(keys, ints, size, owner)
        compacted = size
    status, size, gain, region, row = best_simplex(
        keys, ints, size, owner, stamp, False, stale, prune, sx_verts, sx_weights, sx_dx,
        vertex_m, F, L, nu, reference, f_min, density,
    )  # fmt: skip
    return size, compacted, m_count, status, gain, region, row


@_compiled
def insert_and_queue(
    insertion: tuple[Any, ...], value: float, aside_id: int, aside_row: int,
    sx_verts: Array, sx_weights: Array, sx_dx: Array, sx_cand: Array, vertex_f: Array,
    vertex_m: Array, m_count: int, distinct: Array, padded: Array, params: Array,
    codes: Array, keys: Array, ints: Array, size: int, compact_at: int, stale: Array,
) -> tuple[int, int, int, Array, Array, bool, int, int, int, int, float, int, int]:  # fmt: skip
    """A region sample's tell in one call: the insertion of ``p`` by
    :func:`~viewplan.optimize.delaunay_kernels.insert_point` with ``insertion``, its
    arguments as
    :meth:`~viewplan.optimize.delaunay.DelaunayTriangulation.insertion_arguments`
    gives them, and, once inserted, ``vertex_f[vertex] = value`` (room reserved by the
    caller) and :func:`queue_new_simplices` on the new simplices and the one handed
    out (``aside_id`` at ``aside_row``), where the search's arrays have room for them
    (the new rows within ``sx_dx``, the queue's entries within ``keys``).

    Returns insert_point's (status, count, vertex, removed, created), whether the
    simplices were queued, and queue_new_simplices' results (the queue size and
    ``m_count`` unchanged, the compaction -1, when not queued).
    """
    status, count, vertex, removed, created = insert_point(*insertion)
    points, n_points, vertices = insertion[0], insertion[1], insertion[2]
    id_of, counters = insertion[INSERTION_ID_OF], insertion[INSERTION_COUNTERS]
    if status != DONE:
        return status, count, vertex, removed, created, False, size, -1, m_count, 0, 0.0, -1, -1
    vertex_f[vertex] = value
    k = created.shape[0]
    room = size + k + 1 <= keys.shape[0]
    for i in range(k):
        room = room and created[i] < sx_dx.shape[0]
    if not room:
        return status, count, vertex, removed, created, False, size, -1, m_count, 0, 0.0, -1, -1
    ids = np.empty(k + 1, dtype=np.int64)
    rows = np.empty(k + 1, dtype=np.int64)
    first = counters[2] - k  # ids are issued in order of creation
    for i in range(k):
        ids[i] = first + i
        rows[i] = created[i]
    ids[k] = aside_id
    rows[k] = aside_row
    size, compacted, m_count, head_status, gain, region, head_row = queue_new_simplices(
        points, vertices, id_of, ids, rows, k, sx_verts, sx_weights, sx_dx, sx_cand,
        vertex_f, vertex_m, m_count, n_points + 1, distinct, padded, params, codes, keys,
        ints, size, compact_at, stale,
    )  # fmt: skip
    return (status, count, vertex, removed, created, True, size, compacted, m_count,
            head_status, gain, region, head_row)  # fmt: skip


@_compiled
def best_simplex(
    keys: Array, ints: Array, size: int, owner: Array, stamp: int, take: bool,
    stale: Array, prune: float, sx_verts: Array, sx_weights: Array, sx_dx: Array,
    vertex_values: Array, F: float, L: float, nu: float, f_best: float, f_min: float,
    density: int,
) -> tuple[int, int, float, int, int]:  # fmt: skip
    """The queue's exact alive head, as :func:`~viewplan.optimize.region_queue.head`
    (status FOUND or EMPTY, new size, gain, region, row), the stale entries it meets
    re-scored by :func:`simplex_gains` and pushed back (those above ``prune``) on the
    way, batch by batch as the caller of ``head`` would."""
    gains = np.empty(stale.shape[0])
    while True:
        status, size, gain, region, row = head(keys, ints, size, owner, stamp, take, stale)
        if status != STALE:
            return status, size, gain, region, row
        ids = stale[:region, 0].copy()
        rows = stale[:region, 1].copy()
        simplex_gains(rows, sx_verts, sx_weights, sx_dx, vertex_values,
                      F, L, nu, f_best, f_min, density, gains)  # fmt: skip
        size = push(keys, ints, size, gains[:region], ids, rows, stamp, prune)
