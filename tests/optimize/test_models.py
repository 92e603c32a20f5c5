"""Closed-form expected gains against quadrature, limits and monotonicity; scale estimates."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import quad

from viewplan.errors import ViewplanValueError
from viewplan.optimize import models
from viewplan.optimize.models import (
    DENSITIES,
    PLATEAU_BELOW,
    PLATEAU_GAP,
    PLATEAU_ON,
    RankTable,
    VariationModel,
    empirical_rank,
    expected_gain,
    plateau_level,
    robust_scale,
    variation_scale,
)
from viewplan.optimize.region_kernels import edge_rank_scale


def unnormalised_density(density, f_lin, mu, f_min):
    if density == "linexp" and np.isfinite(f_min):
        return lambda f: (f - f_min) * math.exp(-abs(f - f_lin) / mu)
    if density in ("linexp", "exponential"):
        return lambda f: math.exp(-abs(f - f_lin) / mu)
    return lambda f: math.exp(-0.5 * ((f - f_lin) / mu) ** 2)


def sorted_finite(values) -> np.ndarray:
    """What a model refresh hands :func:`robust_scale`: the finite values, sorted."""
    values = np.asarray(values, dtype=float)
    return np.sort(values[np.isfinite(values)])


def edge_scale(ends: np.ndarray, lengths: np.ndarray, nu: float) -> float:
    """The numpy definition of the edge scale (the reference for the compiled
    ``edge_rank_scale``): the median of ``|f_i - f_j| / length**nu`` over edges with
    values ``ends`` (k, 2) and lengths over L ``lengths`` (k,) > 0; 0 for no edge."""
    if lengths.size == 0:
        return 0.0
    return float(np.median(np.abs(ends[:, 0] - ends[:, 1]) / lengths**nu))


def gain_by_quadrature(density, f_lin, mu, f_best, f_min):
    """E[max(f_best - f, 0)] by numerical integration of the normalised density."""
    p = unnormalised_density(density, f_lin, mu, f_min)
    low = f_min if np.isfinite(f_min) else -np.inf
    if f_best <= low:
        return 0.0
    kinks = [f_lin] if low < f_lin < f_best else None
    opts = dict(epsabs=0.0, epsrel=1e-12, limit=200)
    mass = quad(p, low, max(f_lin, low), **opts)[0] + quad(p, max(f_lin, low), np.inf, **opts)[0]
    if np.isfinite(low):
        gain = quad(lambda f: (f_best - f) * p(f), low, f_best, points=kinks, **opts)[0]
    else:
        split = min(f_lin, f_best)
        gain = quad(lambda f: (f_best - f) * p(f), -np.inf, split, **opts)[0]
        gain += quad(lambda f: (f_best - f) * p(f), split, f_best, **opts)[0]
    return gain / mass


GRID = [
    (f_lin, mu, f_best)
    for f_lin in (-3.0, 0.0, 0.01, 0.7, 2.0, 6.0)  # includes f_lin < f_min = 0
    for mu in (0.1, 1.0, 4.0)
    for f_best in (-1.0, 1e-3, 0.3, 1.0, 2.5, 12.0)  # includes f_best > f_lin
]


@pytest.mark.parametrize("density", DENSITIES)
@pytest.mark.parametrize("f_min", [-np.inf, 0.0])
def test_closed_forms_match_quadrature(density, f_min):
    f_lin, mu, f_best = map(np.array, zip(*GRID, strict=True))
    closed = expected_gain(f_lin, mu, f_best, f_min, density)
    reference = np.array([gain_by_quadrature(density, *row, f_min) for row in GRID])
    np.testing.assert_allclose(closed, reference, rtol=1e-7, atol=1e-300)
    assert np.all(closed >= 0.0)


def test_gain_below_the_bound_is_zero_and_mu_zero_is_certain():
    assert expected_gain(1.0, 1.0, -0.5, 0.0, "linexp") == 0.0
    np.testing.assert_array_equal(expected_gain([1.0, 2.0], 0.0, 1.5, 0.0), [0.5, 0.0])


@pytest.mark.parametrize("density", DENSITIES)
def test_gain_is_stable_far_from_the_interpolant(density):
    # f_best far below f_lin: a tiny (possibly underflowing) but never negative or NaN gain.
    far_above = expected_gain([50.0, 1e3, 1e6], 1.0, 0.0, -np.inf, density)
    assert np.all(np.isfinite(far_above)) and np.all(far_above >= 0.0)
    # f_best far above f_lin: the gain tends to f_best - E[f] = f_best - f_lin (symmetric).
    far_below = expected_gain(0.0, 1.0, 1e6, -np.inf, density)
    np.testing.assert_allclose(far_below, 1e6, rtol=1e-12)


def test_laplace_tail_is_exact_far_out():
    # untruncated Laplace, f_best < f_lin: gain = mu exp(-(f_lin - f_best) / mu) / 2
    gain = expected_gain(500.0, 1.0, 0.0, -np.inf, "exponential")
    np.testing.assert_allclose(gain, 0.5 * math.exp(-500.0), rtol=1e-12)
    # the paper's linear-exponential with no bound is its Laplace limit
    unbounded = expected_gain(30.0, 1.0, 0.0, -np.inf, "linexp")
    np.testing.assert_allclose(unbounded, 0.5 * math.exp(-30.0), rtol=1e-12)


@pytest.mark.parametrize("density", DENSITIES)
def test_interpolant_far_below_the_bound_matches_quadrature(density):
    # f_lin << f_min: the density piles up just above f_min (alpha = 20)
    closed = float(expected_gain(-20.0, 1.0, 0.5, 0.0, density))
    np.testing.assert_allclose(closed, gain_by_quadrature(density, -20.0, 1.0, 0.5, 0.0), rtol=1e-6)


@settings(max_examples=200, deadline=None)
@given(
    density=st.sampled_from(DENSITIES),
    f_lin=st.floats(-20, 20),
    mu=st.floats(1e-3, 10),
    f_min=st.sampled_from([-np.inf, -25.0, 0.0]),
    f_best=st.floats(-20, 20),
    drop=st.floats(0, 10),
)
def test_gain_never_grows_as_f_best_falls(density, f_lin, mu, f_min, f_best, drop):
    high, low = expected_gain(f_lin, mu, [f_best, f_best - drop], f_min, density)
    assert low >= 0.0 and high >= 0.0
    # the closed forms cancel O(mu) terms: allow their round-off, 1e-14 mu, not more
    assert low <= high * (1 + 1e-9) + 1e-14 * mu


def test_gain_round_off_never_goes_negative():
    # found by hypothesis: the closed form gave -2.2e-16 here
    gain = expected_gain(3.68e-258, 1.0, 1.19e-7, 0.0, "linexp")
    assert gain >= 0.0


def test_unknown_density_is_a_user_error():
    with pytest.raises(ViewplanValueError):
        expected_gain(0.0, 1.0, 0.0, density="cauchy")


def test_variation_scale_is_the_power_law():
    np.testing.assert_allclose(variation_scale([0.0, 0.5, 1.0], F=2.0, L=0.5, nu=2.0), [0, 2, 8])


def test_robust_scale_by_hand():
    F, cap = robust_scale(sorted_finite([0.0, 1.0, 2.0, 3.0, 4.0, np.inf]))
    # finite values 0..4: q25 = 1, q75 = 3 -> cap = 3 + 3 * 2, F = max(2 / 1.349, 4 / 4)
    assert cap == 9.0
    assert pytest.approx(2 / 1.349) == F
    assert robust_scale(np.full(5, 7.0)) == (0.0, 7.0)
    assert robust_scale(sorted_finite([np.inf])) == (0.0, math.inf)
    # tied penalties make the IQR 0; the range floor keeps F positive
    F, cap = robust_scale(sorted_finite([1e4, 1.0, 1e4, 1e4, 1e4]))
    assert cap == 1e4 and pytest.approx((1e4 - 1.0) / 4) == F


def test_model_lower_bound_follows_the_data():
    model = VariationModel(2)
    model.refresh(np.array([0.5, 1.0, 3.0]))
    assert model.f_min == 0.0  # the paper's nonnegative badness
    assert model.refresh(np.array([0.5, 1.0, 3.0, -2.0]))  # a negative value drops it
    assert model.f_min == -np.inf
    explicit = VariationModel(2, f_min=1.0)
    explicit.refresh(np.array([2.0, 3.0]))
    assert explicit.f_min == 1.0
    explicit.refresh(np.array([2.0, 3.0, 0.5]))
    assert explicit.f_min == -np.inf


def test_model_refreshes_only_when_scale_moves():
    model = VariationModel(2, transform="cap")
    values = np.arange(20.0)
    assert model.refresh(values)
    assert not model.refresh(np.append(values, 10.0))  # F barely moves, count not doubled
    assert model.refresh(np.append(values, np.arange(20.0) * 3))  # spread triples


def test_empirical_rank_by_hand():
    # levels 1, 2, 2, 5: ranks 0, 1/3, 2/3, 1; the tied 2s share the mean rank 1/2;
    # in between: the mean of the neighbours' ranks (1/4, 3/4), whatever the spacing
    levels = np.array([1.0, 2.0, 2.0, 5.0])
    values = np.array([-np.inf, 0.0, 1.0, 1.9, 2.0, 2.1, 4.9, 5.0, 7.0, np.inf])
    np.testing.assert_allclose(
        empirical_rank(values, levels), [0, 0, 0, 0.25, 0.5, 0.75, 0.75, 1, 1, 1], atol=1e-15
    )
    np.testing.assert_array_equal(empirical_rank([3.0, 4.0], np.array([2.0, 2.0])), [0, 0])


@settings(max_examples=50, deadline=None)
@given(
    levels=st.lists(st.floats(-1e6, 1e6), min_size=2, max_size=30),
    values=st.lists(st.floats(-2e6, 2e6), min_size=2, max_size=30),
)
def test_empirical_rank_is_monotone_and_in_the_unit_interval(levels, values):
    ranks = empirical_rank(np.sort(values), np.sort(levels))
    assert np.all(np.diff(ranks) >= 0.0)
    assert np.all((ranks >= 0.0) & (ranks <= 1.0))


def test_rank_model_ignores_monotone_rescaling_of_values():
    values = np.array([0.3, 2.0, 7.5, 40.0, 41.0, 1e4])
    plain, stretched = VariationModel(2), VariationModel(2)
    plain.refresh(values)
    stretched.refresh(np.exp(values / 100.0) - 5.0)  # strictly increasing, crosses zero
    assert plain.F == stretched.F == 0.3
    np.testing.assert_allclose(
        plain.model_values(values), stretched.model_values(np.exp(values / 100.0) - 5.0)
    )


def test_margin_discounts_improvements_smaller_than_margin_times_F():
    # Laplace model on ranks; an interpolant at the best rank (0) with mu small against
    # the margin: E[max(-m F - t mu, 0)] = (mu / 2) exp(-m F / mu) by hand.
    values = np.linspace(0.0, 1.0, 11)
    model = VariationModel(1, density="exponential", L=1.0, margin=0.1)
    model.refresh(values)
    mu = 0.3 * 0.05  # F (dx / L) with dx = 0.05
    gain = model.gain(np.array([0.0]), np.array([0.05]), f_best=0.0)
    np.testing.assert_allclose(gain, 0.5 * mu * np.exp(-0.03 / mu), rtol=1e-12)
    no_margin = VariationModel(1, density="exponential", L=1.0, margin=0.0)
    no_margin.refresh(values)
    np.testing.assert_allclose(no_margin.gain(np.array([0.0]), np.array([0.05]), 0.0), mu / 2)


def test_cap_model_keeps_raw_values_below_the_cap():
    model = VariationModel(2, transform="cap")
    model.refresh(np.array([0.0, 1.0, 2.0, 3.0, 4.0, np.inf]))
    np.testing.assert_array_equal(model.model_values(np.array([2.5, np.inf])), [2.5, 9.0])


@pytest.mark.parametrize(
    "bad",
    [
        dict(nu=0),
        dict(F=-1.0),
        dict(density="x"),
        dict(f_min=np.inf),
        dict(transform="log"),
        dict(margin=-0.1),
    ],
)
def test_bad_model_options(bad):
    with pytest.raises(ViewplanValueError):
        VariationModel(2, **bad)


@settings(max_examples=300, deadline=None)
@given(
    st.lists(
        st.one_of(st.floats(-1e6, 1e6), st.sampled_from([0.0, 1.0, 1e4, np.inf])),
        min_size=1,
        max_size=40,
    )
)
def test_robust_scale_is_numpy_quantiles_bit_for_bit(values):
    finite = sorted_finite(values)
    if finite.size == 0:
        return
    q25, q75 = np.quantile(finite, [0.25, 0.75])  # the numpy reference
    cap = float(q75 + 3.0 * (q75 - q25))
    capped = np.minimum(finite, cap)
    F = float(max((q75 - q25) / 1.349, 0.25 * float(capped.max() - capped.min())))
    assert robust_scale(finite) == (F, cap)


@pytest.mark.parametrize("nu", [0.5, 1.0, 0.37])
def test_edge_rank_scale_is_the_numpy_edge_scale_bit_for_bit(nu):
    rng = np.random.default_rng(4)
    values = np.where(rng.random(300) < 0.1, 1e4, rng.random(300))
    values[:3] = np.inf
    pairs = rng.integers(0, 300, (2000, 2))
    lengths = np.where(rng.random(2000) < 0.05, 0.0, rng.random(2000))
    plateau, L = 1e4, math.sqrt(2)
    table = RankTable(np.sort(values[values < plateau]))
    usable = np.all(values[pairs] < plateau, axis=1) & (lengths > 0.0)
    one_less = usable.copy()
    one_less[np.flatnonzero(usable)[0]] = False
    for kept in (usable, one_less):  # an even and an odd count
        ends, scaled = table(values)[pairs[kept]], lengths[kept] / L
        got = edge_rank_scale(
            values, pairs[kept], lengths[kept], plateau, table.distinct, table.padded, L, nu
        )
        assert got == edge_scale(ends, scaled, nu)
    empty = np.zeros((0, 2), dtype=np.int64)
    assert (
        edge_rank_scale(values, empty, np.zeros(0), plateau, table.distinct, table.padded, L, nu)
        == 0.0
    )


def test_edge_scale_by_hand():
    # ratios |f_i - f_j| / length**nu with nu = 1/2: 1 / 1, 0.5 / 0.5, 3 / 0.5 -> median 1
    ends = np.array([[0.0, 1.0], [0.0, 0.5], [0.0, 3.0]])
    assert edge_scale(ends, np.array([1.0, 0.25, 0.25]), 0.5) == pytest.approx(1.0)
    assert edge_scale(np.zeros((0, 2)), np.zeros(0), 0.5) == 0.0


def test_rank_model_takes_its_scale_from_neighbouring_ordinary_values(monkeypatch):
    # five samples on a line, values increasing: ranks 0, 1/4, ..., 1; each edge joins
    # rank neighbours 1/4 apart over a length 1/4 (L = 1, nu = 1): F = 1. The edge to
    # the censored sample (1e4) is left out; F is unchanged by squaring the values.
    # (The plateau test asks for more values below and on a plateau: relaxed here.)
    monkeypatch.setattr(models, "PLATEAU_BELOW", 4)
    monkeypatch.setattr(models, "PLATEAU_ON", 1)
    x = np.array([0.0, 0.25, 0.5, 0.75, 1.0, 0.1])
    pairs = np.array([[0, 1], [1, 2], [2, 3], [3, 4], [0, 5]])
    lengths = np.abs(x[pairs[:, 0]] - x[pairs[:, 1]])
    values = np.array([1.0, 2.0, 4.0, 8.0, 9.0, 1e4])
    for mapped in (values, values**2):
        model = VariationModel(1, nu=1.0, L=1.0)
        model.refresh(mapped, (pairs, lengths))
        assert model.plateau == mapped[5]
        assert pytest.approx(1.0, rel=1e-12) == model.F
    fixed = VariationModel(1, nu=1.0, L=1.0, F=0.3)
    fixed.refresh(values, (pairs, lengths))
    assert fixed.F == 0.3


@settings(max_examples=100, deadline=None)
@given(
    ordinary=st.lists(st.floats(0.5, 20.0), min_size=PLATEAU_BELOW, max_size=40).filter(
        lambda v: max(v) > min(v)
    ),
    soft=st.lists(st.floats(0.0, 1e4), min_size=PLATEAU_ON, max_size=40),
)
def test_a_penalty_plateau_beside_ordinary_values_is_found(ordinary, soft):
    # Camera badness: ordinary values in [0.5, 20], infeasible poses 1e4 + a soft term in
    # [0, 1e4]. The jump to the plateau, >= 1e4 - 20, is over 30 times the spread below
    # it (< 20) and over 1/30 of the spread on it (<= 1e4); no jump among the ordinary
    # values is (each is < 20 against a spread above of >= 1e4 - 20).
    values = np.sort(np.concatenate([ordinary, 1e4 + np.array(soft)]))
    assert plateau_level(values) == 1e4 + min(soft)


def numpy_plateau_level(v: np.ndarray) -> float:
    """plateau_level's test in numpy, gap by gap (the reference for the compiled one)."""
    if v.size < PLATEAU_BELOW + PLATEAU_ON:
        return math.inf
    below, jump, above = v[:-1] - v[0], np.diff(v), v[-1] - v[1:]
    gap = (below > 0.0) & (jump > PLATEAU_GAP * below) & (PLATEAU_GAP * jump > above)
    gap[: PLATEAU_BELOW - 1] = False  # gap[i]: the plateau would start at v[i + 1]
    gap[v.size - PLATEAU_ON :] = False
    first = np.flatnonzero(gap)
    return float(v[first[0] + 1]) if first.size else math.inf


def test_plateau_level_is_the_numpy_gap_test():
    rng = np.random.default_rng(3)
    found = 0
    for _ in range(3000):
        below, on = rng.integers(0, 15), rng.integers(0, 12)
        ordinary = np.round(rng.random(below), int(rng.integers(1, 4)))  # ties too
        censored = 1e4 + rng.choice([0.0, 1.0, 300.0]) * rng.random(on)
        v = np.sort(np.concatenate([ordinary, censored]))
        want = numpy_plateau_level(v)
        assert plateau_level(v) == want
        found += math.isfinite(want)
    assert 300 < found < 2700  # both outcomes, often


def test_a_plateau_needs_enough_values_below_and_on_it():
    ordinary = np.linspace(1.0, 2.0, PLATEAU_BELOW)
    censored = 1e4 + np.arange(PLATEAU_ON, dtype=float)
    assert plateau_level(np.concatenate([ordinary, censored])) == 1e4
    assert plateau_level(np.concatenate([ordinary[1:], censored])) == np.inf
    assert plateau_level(np.concatenate([ordinary, censored[1:]])) == np.inf
    # a tight cluster of values at a minimum below a continuum is no plateau
    cluster = 1.0 + 1e-6 * np.arange(PLATEAU_BELOW)
    assert plateau_level(np.concatenate([cluster, np.linspace(2.0, 100.0, 20)])) == np.inf
