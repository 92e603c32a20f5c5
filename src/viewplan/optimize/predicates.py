"""Filtered in-sphere predicate: a float test with a proven error bound, exact fallback.

The Delaunay triangulation caches, for every simplex, a float circumcentre ``c~``, its
float squared radius ``r2~ = fl(|v0 - c~|^2)`` and an upper bound ``err`` on the distance
``|c~ - c|`` to the exact circumcentre ``c`` (:func:`circumspheres`).  A point ``p`` is
strictly inside the exact circumsphere iff ``s(c) = |v0 - c|^2 - |p - c|^2 > 0``, and

    |s(c) - fl(r2~ - |p - c~|^2)| <= 4 (d+2) eps (r2~ + q~) + 2.01 (sqrt r2~ + sqrt q~) err,

with ``q~ = fl(|p - c~|^2)``, because ``s`` is affine in the centre with slope
``2 (p - v0)``.  :func:`insphere_filter` decides every test whose float value clears the
bound; the rest (co-spherical and near-co-spherical points) go to :func:`insphere_exact`,
which works in integer arithmetic on the exact dyadic values of the floats.

The bound on ``|c~ - c|`` is a posteriori: with ``X~`` the float inverse of the system
matrix ``M`` and the residual ``rho = M c~ - b``, ``|c~ - c| <= |X~| |rho| / (1 - |I - X~ M|)``
(Frobenius norms), each float quantity padded by its own rounding bound.  Simplices whose
system is too ill-conditioned for the bound (``|I - X~ M| >= 1/2``) get ``err = inf`` and
are always decided exactly.
"""

from __future__ import annotations

from fractions import Fraction
from functools import cache
from typing import cast

import numpy as np

EPS = float(np.finfo(float).eps)


def circumspheres(vertices: np.ndarray) -> tuple[np.ndarray, ...]:
    """Float circumspheres of simplices with a bound on the centre's error.

    Parameters
    ----------
    vertices : (k, d+1, d) float, the vertices of k non-degenerate simplices.

    Returns
    -------
    centres : (k, d) float.  radii2 : (k,) float, ``fl(|v0 - centre|^2)``.
    centre_err : (k,) float, upper bound on the distance from ``centres`` to the exact
        circumcentres (``inf`` where no bound could be proved).
    to_barycentric : (k, d, d) float, ``B`` with ``B @ (x - v0)`` the barycentric
        coordinates 1..d of ``x`` (coordinate 0 is one minus their sum).
    """
    d = vertices.shape[2]
    v0 = vertices[:, 0]
    edges = vertices[:, 1:] - v0[:, None, :]  # (k, d, d): rows v_i - v_0
    rhs = _row_norms2(edges)  # 2 edges @ (c - v0) = rhs
    inverse = _inverse(edges)
    centres = v0 + 0.5 * (inverse @ rhs[:, :, None])[:, :, 0]
    offset = centres - v0
    radii2 = _row_norms2(offset)

    # Residual of the exact system at the float centre, padded by its rounding error
    # (componentwise |e_i|.|w| <= |e_i| |w|, and |rhs|_2 <= sum(rhs) as rhs >= 0).
    residual = 2.0 * (edges @ offset[:, :, None])[:, :, 0] - rhs
    edges_norm2 = rhs.sum(axis=1)  # |edges|_F^2
    edges_norm = np.sqrt(edges_norm2)
    residual_norm = np.sqrt(_row_norms2(residual)) + (4 * (d + 3) * EPS) * (
        2.02 * np.sqrt(radii2) * edges_norm + edges_norm2
    )
    # |(2 edges)^-1| <= |X| / (1 - |I - X (2 edges)|) with X = inverse / 2, the float
    # product padded by its rounding error (|abs(X) abs(M)|_F <= |X|_F |M|_F).
    inverse_norm = np.sqrt(_row_norms2(inverse.reshape(len(inverse), -1)))
    defect = inverse @ edges
    defect.reshape(len(defect), -1)[:, :: d + 1] -= 1.0
    defect_norm = np.sqrt(_row_norms2(defect.reshape(len(defect), -1))) + (2.02 * (d + 2) * EPS) * (
        inverse_norm * edges_norm
    )
    with np.errstate(invalid="ignore", divide="ignore"):
        centre_err = np.where(
            defect_norm < 0.5,
            0.505 * inverse_norm * residual_norm / (1.0 - defect_norm),
            np.inf,
        )
    centre_err[~np.isfinite(centre_err)] = np.inf
    return centres, radii2, centre_err, np.swapaxes(inverse, 1, 2)


def _row_norms2(rows: np.ndarray) -> np.ndarray:
    """(..., n) -> (...,) squared Euclidean norms of the last axis."""
    norms2: np.ndarray = (rows * rows).sum(axis=-1)
    return norms2


def _inverse(matrices: np.ndarray) -> np.ndarray:
    """(k, d, d) float inverses; a float-singular sliver falls back to the pseudo-inverse
    (whose error the a-posteriori bound then measures like any other inverse's)."""
    try:
        return np.linalg.inv(matrices)
    except np.linalg.LinAlgError:
        return np.linalg.pinv(matrices)


def insphere_filter(
    point: np.ndarray, centres: np.ndarray, radii2: np.ndarray, centre_err: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Float in-sphere test of one point against many cached circumspheres.

    Parameters
    ----------
    point : (d,) float.  centres : (k, d).  radii2, centre_err : (k,), from
        :func:`circumspheres`.

    Returns
    -------
    inside : (k,) bool, ``point`` is certainly strictly inside the exact circumsphere.
    unsure : (k,) bool, the float value is within its error bound (or not finite);
        decide exactly.
    """
    diff = centres - point
    dist2 = np.einsum("ki,ki->k", diff, diff)
    power = radii2 - dist2
    bound = (4 * (point.shape[0] + 2) * EPS) * (radii2 + dist2) + 2.01 * (
        np.sqrt(radii2) + np.sqrt(dist2)
    ) * centre_err
    return power > bound, ~(np.abs(power) > bound)  # NaN (overflowed sliver) is unsure


def insphere_exact(vertices: np.ndarray, point: np.ndarray, positive: bool = False) -> int:
    """Exact sign of ``r^2 - |point - c|^2`` for the circumsphere of a simplex.

    Integer arithmetic on the floats scaled by a common power of two: the sign of the
    lifted determinant ``det[v_i - p, |v_i - p|^2]`` times the simplex's orientation,
    times a dimension-dependent constant fixed on a reference configuration.

    Parameters
    ----------
    vertices : (d+1, d) float, a non-degenerate simplex.  point : (d,) float.
    positive : the caller guarantees ``det[v_i - v_0] > 0`` (exactly), which skips the
        orientation determinant, about 40% of the work.

    Returns
    -------
    +1 if ``point`` is strictly inside the circumsphere, 0 on it, -1 outside.
    """
    *corners, origin = _common_integers([*vertices.tolist(), point.tolist()])
    return _lifted_sign(corners, origin, positive) * _lift_convention(len(origin))


def _common_integers(rows: list[list[float]]) -> list[list[int]]:
    """The exact dyadic values of float rows, all scaled by one power of two to ints."""
    ratios = [[x.as_integer_ratio() for x in row] for row in rows]
    scale = max(den for row in ratios for _, den in row)
    return [[num * (scale // den) for num, den in row] for row in ratios]


def _lifted_sign(corners: list[list[int]], origin: list[int], positive: bool = False) -> int:
    lifted = []
    for corner in corners:
        rel = [a - b for a, b in zip(corner, origin, strict=True)]
        lifted.append([*rel, sum(x * x for x in rel)])
    if positive:
        return _det_sign(lifted)
    base = corners[0]
    edges = [[a - b for a, b in zip(c, base, strict=True)] for c in corners[1:]]
    return _det_sign(lifted) * _det_sign(edges)


@cache
def _lift_convention(d: int) -> int:
    # reference: the simplex 0, 4 e_1, ..., 4 e_d and the point (1, ..., 1) inside its sphere
    corners = [[0] * d] + [[4 * (i == j) for j in range(d)] for i in range(d)]
    return _lifted_sign(corners, [1] * d)


def _det_sign(matrix: list[list[int]]) -> int:
    """Sign of an integer determinant (Bareiss fraction-free elimination)."""
    rows = [list(row) for row in matrix]
    n, sign, previous = len(rows), 1, 1
    for k in range(n - 1):
        if rows[k][k] == 0:
            swap = next((i for i in range(k + 1, n) if rows[i][k] != 0), None)
            if swap is None:
                return 0
            rows[k], rows[swap] = rows[swap], rows[k]
            sign = -sign
        pivot = rows[k][k]
        for i in range(k + 1, n):
            row, lead = rows[i], rows[i][k]
            for j in range(k + 1, n):
                row[j] = (row[j] * pivot - lead * rows[k][j]) // previous
        previous = pivot
    last = rows[n - 1][n - 1]
    return sign * ((last > 0) - (last < 0))


def barycentric_exact(vertices: np.ndarray, point: np.ndarray) -> list[Fraction]:
    """Exact barycentric coordinates (d+1 Fractions summing to 1) of ``point``.

    Parameters
    ----------
    vertices : (d+1, d) float, a non-degenerate simplex.  point : (d,) float.
    """
    rows = [[Fraction(x) for x in row] for row in vertices.tolist()]
    v0 = rows[0]
    d = len(v0)
    # Columns are the edge vectors: sum_i lam_i (v_i - v0) = point - v0.
    system = [[rows[i + 1][j] - v0[j] for i in range(d)] for j in range(d)]
    rhs = [Fraction(x) - a for x, a in zip(point.tolist(), v0, strict=True)]
    lam = solve_exact(system, rhs)
    return [cast(Fraction, 1 - sum(lam)), *lam]


def solve_exact(matrix: list[list[Fraction]], rhs: list[Fraction]) -> list[Fraction]:
    """Solve a square rational system by Gaussian elimination; ValueError if singular."""
    n = len(rhs)
    aug = [list(row) + [b] for row, b in zip(matrix, rhs, strict=True)]
    for col in range(n):
        pivot = next((r for r in range(col, n) if aug[r][col] != 0), None)
        if pivot is None:
            raise ValueError("singular system: the simplex is degenerate")
        aug[col], aug[pivot] = aug[pivot], aug[col]
        head = aug[col]
        for r in range(col + 1, n):
            factor = aug[r][col] / head[col]
            if factor:
                row = aug[r]
                for c in range(col, n + 1):
                    row[c] -= factor * head[c]
    solution = [Fraction(0)] * n
    for r in range(n - 1, -1, -1):
        acc = aug[r][n] - sum(aug[r][c] * solution[c] for c in range(r + 1, n))
        solution[r] = acc / aug[r][r]
    return solution
