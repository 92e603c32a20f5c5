"""Simplex candidates never fail: slivers, near-duplicate vertices, flat simplices."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from viewplan.optimize import minimize
from viewplan.optimize.probabilistic import simplex_candidates

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from functions import goldstein_price  # noqa: E402


@st.composite
def degenerate_simplices(draw):
    """(m, d+1, d) simplices in the unit cube, many of them nearly degenerate."""
    d = draw(st.integers(1, 4))
    m = draw(st.integers(1, 6))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    vertices = rng.random((m, d + 1, d))
    kind = draw(st.sampled_from(["random", "duplicate", "sliver", "flat", "tiny"]))
    scale = 10.0 ** -draw(st.integers(3, 16))
    if kind == "duplicate":  # two vertices a hair apart
        vertices[:, 1] = vertices[:, 0] + scale * rng.standard_normal((m, d))
    elif kind == "sliver":  # a vertex a hair off the facet of the others
        weights = rng.dirichlet(np.ones(d), size=m)
        facet = np.einsum("mi,mik->mk", weights, vertices[:, :d])
        vertices[:, d] = facet + scale * rng.standard_normal((m, d))
    elif kind == "flat":  # every vertex on one line
        t = rng.random((m, d + 1, 1))
        vertices = vertices[:, :1] + t * (vertices[:, 1:2] - vertices[:, :1])
    elif kind == "tiny":  # a whole simplex of size ``scale``
        vertices = vertices[:, :1] + scale * rng.random((m, d + 1, d))
    return np.clip(vertices, 0.0, 1.0)


@settings(max_examples=100, deadline=None)
@given(degenerate_simplices())
def test_candidates_are_convex_combinations_of_the_vertices(vertices):
    candidates, weights, dx = simplex_candidates(vertices)
    m, k, d = vertices.shape
    assert candidates.shape == (m, d) and weights.shape == (m, k) and dx.shape == (m,)
    assert np.all(np.isfinite(candidates)) and np.all(np.isfinite(dx)) and np.all(dx >= 0)
    assert np.all(weights >= 0) and np.allclose(weights.sum(axis=1), 1.0)
    np.testing.assert_allclose(np.einsum("mi,mik->mk", weights, vertices), candidates, atol=1e-9)
    # dx is the distance to the nearest vertex, never more than the longest edge
    nearest = np.min(np.linalg.norm(vertices - candidates[:, None], axis=2), axis=1)
    np.testing.assert_allclose(dx, nearest, atol=1e-12)


def test_the_sliver_of_two_points_5e_10_apart_no_longer_crashes():
    # issue 9: LinAlgError 'Singular matrix' after 215 evaluations
    result = minimize(goldstein_price, [(-2, 2)] * 2, "probabilistic", max_evals=800, rng=0,
                      transform="cap", margin=0.0, polish=False, nu=1.0)  # fmt: skip
    assert result.nfev == 800 and result.fun <= 3.0 * 1.01  # Goldstein-Price minimum: 3


@settings(max_examples=8, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(2, 3), st.floats(1e-14, 1e-6))
def test_told_near_duplicates_and_points_on_faces_keep_the_search_running(seed, d, gap):
    rng = np.random.default_rng(seed)
    cluster = rng.random(d)

    def fun(x):
        return float(np.sum((x - cluster) ** 2))

    from viewplan.optimize import get_method

    driver = get_method("probabilistic")([(0.0, 1.0)] * d, rng=seed, polish=False)
    told = 0
    for _ in range(20):
        asked = driver.ask(2)
        told += len(asked) + 1
        driver.tell(asked, [fun(x) for x in asked.x])
        extra = np.clip(asked.x[:1] + gap * rng.standard_normal((1, d)), 0.0, 1.0)
        extra[0, rng.integers(d)] = rng.integers(2)  # on a face of the box
        driver.tell(extra, [fun(extra[0])])
    assert len(driver.history) == told and np.isfinite(driver.best_f)
