"""The region searches ("probabilistic" over Delaunay simplices, "tree" over boxes)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from viewplan.errors import ViewplanValueError
from viewplan.optimize import Status, get_method, minimize, models, probabilistic
from viewplan.optimize.models import plateau_level
from viewplan.optimize.probabilistic import simplex_candidates

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "benchmarks"))
from functions import FUNCTIONS  # noqa: E402
from heldout_functions import HELDOUT  # noqa: E402

REGION_SEARCHES = ["probabilistic", "tree"]
BRANIN_BOX = [(-5.0, 10.0), (0.0, 15.0)]
BRANIN_MIN = 0.397887357729739
HARTMANN3_MIN = -3.862782147820756


def branin(x):
    b, c, t = 5.1 / (4 * np.pi**2), 5 / np.pi, 1 / (8 * np.pi)
    return (x[1] - b * x[0] ** 2 + c * x[0] - 6) ** 2 + 10 * (1 - t) * np.cos(x[0]) + 10


_H3_A = np.array([[3.0, 10, 30], [0.1, 10, 35], [3.0, 10, 30], [0.1, 10, 35]])
_H3_P = 1e-4 * np.array(
    [[3689, 1170, 2673], [4699, 4387, 7470], [1091, 8732, 5547], [381, 5743, 8828]]
)
_H3_C = np.array([1.0, 1.2, 3.0, 3.2])


def hartmann3(x):
    return -float(np.sum(_H3_C * np.exp(-np.sum(_H3_A * (x - _H3_P) ** 2, axis=1))))


@pytest.mark.parametrize("method", REGION_SEARCHES)
def test_finds_a_global_minimum_of_branin(method):
    result = minimize(
        branin, BRANIN_BOX, method, max_evals=300, rng=0, target=BRANIN_MIN * (1 + 1e-3)
    )
    assert result.fun <= BRANIN_MIN * (1 + 1e-3)
    assert result.nfev < 300 and "target" in result.message


@pytest.mark.parametrize("method", REGION_SEARCHES)
def test_finds_the_minimum_of_hartmann3(method):
    target = HARTMANN3_MIN + 1e-3 * abs(HARTMANN3_MIN)
    result = minimize(
        hartmann3, [(0, 1)] * 3, method, max_evals=500, rng=0, target=target, f_min=-np.inf
    )
    assert result.fun <= target
    np.testing.assert_allclose(result.x, [0.114614, 0.555649, 0.852547], atol=0.1)  # shallow in x0


@pytest.mark.parametrize("method", REGION_SEARCHES)
def test_default_lower_bound_copes_with_negative_values(method):
    # f_min defaults to 0 (nonnegative badness) and must drop once values go negative.
    result = minimize(lambda x: branin(x) - 10.0, BRANIN_BOX, method, max_evals=300, rng=0)
    assert result.fun <= BRANIN_MIN - 10.0 + 1e-3
    assert result.info["f_min"] == -np.inf


@pytest.mark.parametrize("method", REGION_SEARCHES)
def test_same_seed_same_history_and_budget_and_bounds(method):
    runs = [minimize(branin, BRANIN_BOX, method, max_evals=57, rng=3) for _ in range(2)]
    assert runs[0].nfev == runs[1].nfev == 57
    for (x0, f0), (x1, f1) in zip(runs[0].history, runs[1].history, strict=True):
        np.testing.assert_array_equal(x0, x1)
        assert f0 == f1
    xs = np.array([x for x, _ in runs[0].history])
    box = np.array(BRANIN_BOX)
    assert np.all(xs >= box[:, 0]) and np.all(xs <= box[:, 1])


@pytest.mark.parametrize("method", REGION_SEARCHES)
def test_polish_keeps_to_the_budget(method):
    for budget in (9, 23, 40):
        result = minimize(branin, BRANIN_BOX, method, max_evals=budget, rng=1, polish=True)
        assert result.nfev == budget


@pytest.mark.parametrize("method", REGION_SEARCHES)
def test_target_stops_early(method):
    result = minimize(branin, BRANIN_BOX, method, max_evals=300, rng=0, target=20.0)
    assert result.fun <= 20.0 and result.nfev < 20 and "target" in result.message


@pytest.mark.parametrize("method", REGION_SEARCHES)
def test_flat_function_stops_on_gain_tol(method):
    result = minimize(lambda x: 2.5, [(0, 1)] * 3, method, max_evals=500, rng=0)
    assert "gain" in result.message
    # a constant has zero spread, so nothing beyond the initial design is worth a sample
    assert result.nfev == {"probabilistic": 9, "tree": 8}[method]
    assert result.info["max_gain"] == 0.0


@pytest.mark.parametrize("method", REGION_SEARCHES)
def test_linear_function_converges_by_gain_tol(method):
    # the interpolant is exact, so expected gains shrink with the regions near the corner
    result = minimize(
        lambda x: x[0] + 2 * x[1], [(0, 1)] * 2, method, max_evals=3000, gain_tol=1e-3
    )
    assert "gain" in result.message and result.nfev < 3000
    assert result.fun == 0.0


@pytest.mark.parametrize("method", REGION_SEARCHES)
def test_batch_ask_returns_distinct_points_in_the_box(method):
    driver = get_method(method)([(-1, 1), (2, 3), (0, 5)], rng=0)
    values = lambda xs: [float(np.sum(np.sin(3 * x))) for x in xs]  # noqa: E731
    for _ in range(6):
        xs = driver.ask(8)
        assert 1 <= len(xs) <= 8
        assert len(np.unique(xs, axis=0)) == len(xs)
        assert np.all(xs >= driver.bounds[:, 0]) and np.all(xs <= driver.bounds[:, 1])
        driver.tell(xs, values(xs))
    seen = np.array([x for x, _ in driver.history])
    assert len(np.unique(seen, axis=0)) == len(seen)


def edge_of_plateau(x):
    """1 + |x - (0.7, 0.3)|^2 where x0 <= 0.6, else infeasible (1e4 + a soft term): the
    minimum 1.01 lies on the plateau's edge, at (0.6, 0.3)."""
    return 1.0 + (x[0] - 0.7) ** 2 + (x[1] - 0.3) ** 2 if x[0] <= 0.6 else 1e4 + x[0]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_minimum_on_the_edge_of_the_plateau_is_found(seed):
    # Simplices across the edge have censored vertices; folded into the interpolant (as
    # the worst ordinary value) they hid it: 300 evaluations ended 1.5e-3 above it on
    # seeds 0-4. (The plateau is found after 27-32 samples, once 7 ordinary and 6
    # censored values are in.)
    driver = get_method("probabilistic")([(0, 1), (0, 1)], rng=seed, polish=False)
    result = driver.run(edge_of_plateau, max_evals=300)
    assert result.fun - 1.01 < 1e-3
    # the plateau is found: it starts at 1e4 + x0 of a censored sample, x0 in (0.6, 1]
    assert 1e4 + 0.6 < driver.model.plateau <= 1e4 + 1.0


@pytest.mark.parametrize("name", sorted({**FUNCTIONS, **HELDOUT}))
def test_no_plateau_is_found_on_continuous_test_functions(name):
    # The Jones and held-out functions are continuous: no value level is set apart from
    # the others. Some have heavy upper tails (box corners of Beale or six-hump camel
    # 70-500 times the spread of the lowest values above them after the first samples)
    # or flat stretches (Easom, Michalewicz, Shekel's foxholes); no prefix of the
    # values the model sees (the whole design, 2^d corners and the centre, then each
    # of the first 50 samples) shows a plateau.
    function = {**FUNCTIONS, **HELDOUT}[name]
    design = 2 ** len(function.bounds) + 1
    for seed in range(3):
        result = minimize(lambda x: float(function.fun(x)), function.bounds, "probabilistic",
                          max_evals=design + 50, rng=seed, polish=False)  # fmt: skip
        values = np.array([f for _, f in result.history])
        for n in range(design, len(values) + 1):
            assert plateau_level(np.sort(values[:n])) == np.inf, (seed, n)


def test_a_censored_vertex_stands_in_between_the_near_value_and_the_simplexs_mean(monkeypatch):
    # (The plateau test asks for more values below and on a plateau: relaxed here to
    # this five-point design.)
    monkeypatch.setattr(models, "PLATEAU_BELOW", 4)
    monkeypatch.setattr(models, "PLATEAU_ON", 1)
    # The design of [0, 1]^2: corners and centre, corner (1, 0) on the plateau. The
    # triangle (0, 0), (1, 0), centre proposes the midpoint (0.5, 0) of its corner edge
    # (weights 1/2, 1/2, 0; dx = 1/2). Ranks of the ordinary values 1, 2, 3, 4: 0, 1/3,
    # 2/3, 1; the censored vertex ranks 1. The candidate is ordinary with probability
    # p = 1/2, around 0.5 * 0 + 0.5 * s: the censored vertex stands in at
    # s = 0 + r * (mean(0, 1/3) - 0), from the ordinary interpolant 0 (the best vertex
    # alone) towards the simplex's ordinary mean by r = (dx / L)^nu = (0.5 / sqrt 2)^0.5
    # (nu = 0.5); else around f_lin = 1/2.
    values = {(0.0, 0.0): 1.0, (0.5, 0.5): 2.0, (0.0, 1.0): 3.0, (1.0, 1.0): 4.0, (1.0, 0.0): 1e4}
    driver = get_method("probabilistic")([(0, 1), (0, 1)], rng=0, polish=False)
    design = driver.ask(5)
    driver.tell(design, [values[tuple(x)] for x in design.x.tolist()])
    assert driver.model.plateau == 1e4
    alive = driver._alive_regions()
    corners = driver.tri.points[driver._sx_verts[driver.tri.rows_of(alive)]]
    wanted = {(0.0, 0.0), (1.0, 0.0), (0.5, 0.5)}
    sid = [s for s, c in zip(alive, corners, strict=True) if set(map(tuple, c)) == wanted]
    stand_in = (0.5 / np.sqrt(2.0)) ** 0.5 / 6.0
    centres = np.array([0.5 * stand_in, 0.5])
    expected = 0.5 * driver.model.gain(centres, np.array([0.5, 0.5]), 1.0).sum()
    assert driver._gains(np.array(sid))[0] == pytest.approx(expected, rel=1e-12)


def test_a_spread_batch_covers_distinct_neighbourhoods():
    # spread: ask(n) takes the best simplices whose candidates lie farther apart than either's
    # distance to its nearest vertex (not n points round one vertex), each among the
    # 8 n of largest gain (brute force over every simplex), the first the best of all
    driver = get_method("probabilistic")(BRANIN_BOX, rng=0, polish=False, batch_rule="spread")
    while len(driver.history) < 60:
        xs = driver.ask(1)
        driver.tell(xs, [branin(x) for x in xs])
    regions = driver._alive_regions()
    brute = driver._gains(regions)
    driver.ask(4)
    sids = np.array([sid for sid, _ in driver._set_aside])
    rows = driver.tri.rows_of(sids)
    cand, dx = driver._sx_cand[rows], driver._sx_dx[rows]
    apart = np.linalg.norm(cand[:, None] - cand[None], axis=2)
    reach = np.maximum(dx[:, None], dx[None])
    assert len(sids) == 4 and np.all((apart >= reach)[~np.eye(4, dtype=bool)])
    eighth = np.sort(brute)[-32]
    assert np.all(brute[np.isin(regions, sids)] >= eighth)
    assert brute[regions == sids[0]][0] == pytest.approx(brute.max(), rel=1e-12)


@pytest.mark.parametrize("method", REGION_SEARCHES)
def test_lazy_queue_picks_what_brute_force_picks(method):
    driver = get_method(method)(BRANIN_BOX, rng=0, polish=False)
    checked = 0
    while len(driver.history) < 80:
        regions = driver._alive_regions()
        if regions.size:
            brute = driver._gains(regions)  # every key recomputed at the current f_best
            gain, region, _ = driver._pop_top(take=False)
            assert gain == pytest.approx(brute.max(), rel=1e-12)
            assert brute[regions == region][0] == pytest.approx(brute.max(), rel=1e-12)
            checked += 1
        xs = driver.ask(1)
        driver.tell(xs, [branin(x) for x in xs])
    assert checked > 40


@pytest.mark.parametrize("method", REGION_SEARCHES)
def test_infeasible_values_do_not_poison_the_search(method):
    def half_infeasible(x):
        return np.inf if x[0] > 2.5 else branin(x)

    result = minimize(half_infeasible, BRANIN_BOX, method, max_evals=300, rng=0)
    assert result.fun <= BRANIN_MIN * (1 + 1e-3)  # (-pi, 12.275) lies in the feasible part
    assert np.isfinite(result.info["F"]) and np.isfinite(result.info["cap"])


@pytest.mark.parametrize("method", REGION_SEARCHES)
def test_bad_options_are_user_errors(method):
    with pytest.raises(ViewplanValueError):
        get_method(method)(BRANIN_BOX, colour="red")
    with pytest.raises(ViewplanValueError):
        get_method(method)(BRANIN_BOX, density="cauchy")
    with pytest.raises(ViewplanValueError):
        get_method(method)(BRANIN_BOX, gain_tol=-1)
    with pytest.raises(ViewplanValueError):
        get_method(method)(BRANIN_BOX, polish_evals=0)
    with pytest.raises(ViewplanValueError):
        get_method(method)(BRANIN_BOX, polish_method="newton")
    with pytest.raises(ViewplanValueError):
        get_method(method)(BRANIN_BOX, polish_method="bfgs+newton")


@pytest.mark.parametrize("method", REGION_SEARCHES)
def test_diagnostics(method):
    info = minimize(branin, BRANIN_BOX, method, max_evals=30, rng=0).info
    assert {"max_gain", "regions", "F"} <= set(info)
    assert info["regions"] > 0 and info["F"] > 0


def test_diagnostics_read_by_every_callback_walk_no_region_list(monkeypatch):
    """A progress display reads ``info`` after every batch: the region count comes from
    the triangulation's counter, so such a callback lists the alive simplices no more
    often than the search itself does (its re-scorings)."""
    from viewplan.optimize.delaunay import DelaunayTriangulation

    listed = []
    alive_simplices = DelaunayTriangulation.alive_simplices

    def spy(tri):
        listed.append(1)
        return alive_simplices(tri)

    monkeypatch.setattr(DelaunayTriangulation, "alive_simplices", spy)

    def listings(callback):
        listed.clear()
        driver = get_method("probabilistic")(BRANIN_BOX, rng=0)
        driver.run(branin, max_evals=60, callback=callback)
        return len(listed), driver

    alone, _ = listings(None)
    counts = []
    with_info, driver = listings(lambda result: counts.append(result.info["regions"]))
    assert with_info == alone and len(counts) == 60
    assert counts[-1] == len(alive_simplices(driver.tri)) > 0


def test_candidates_of_simple_triangles():
    right = np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 2.0]])  # circumcentre on the hypotenuse
    equilateral = np.array([[0.0, 0.0], [1.0, 0.0], [0.5, np.sqrt(3) / 2]])
    obtuse = np.array([[0.0, 0.0], [4.0, 0.0], [2.0, 0.5]])  # circumcentre outside
    cand, weights, dx = simplex_candidates(np.array([right, equilateral, obtuse]))
    np.testing.assert_allclose(cand, [[1, 1], [0.5, np.sqrt(3) / 6], [2, 0]], atol=1e-12)
    np.testing.assert_allclose(dx, [np.sqrt(2), 1 / np.sqrt(3), 0.5], rtol=1e-12)
    np.testing.assert_allclose(weights[1], [1 / 3] * 3, rtol=1e-12)
    np.testing.assert_allclose(weights[2], [0.5, 0.5, 0.0], atol=1e-12)
    np.testing.assert_allclose(
        np.einsum("ij,ijk->ik", weights, np.array([right, equilateral, obtuse])), cand, atol=1e-12
    )


def test_probabilistic_starts_with_corners_and_centre():
    driver = get_method("probabilistic")([(0, 2), (0, 4), (1, 3)], rng=0)
    first = driver.ask(100)
    assert len(first) == 9
    np.testing.assert_array_equal(first[-1], [1, 2, 2])
    assert {tuple(x) for x in first[:8]} == {
        (a, b, c) for a in (0, 2) for b in (0, 4) for c in (1, 3)
    }


@pytest.mark.parametrize("method", REGION_SEARCHES)
def test_polish_refines_a_smooth_basin(method):
    def bowl(x):
        return float(np.sum((x - 0.3) ** 2))

    polished = minimize(bowl, [(0, 1)] * 3, method, max_evals=200, rng=0)
    assert polished.info["polishes"] >= 1
    assert polished.fun < 1e-8  # BFGS to min_step 1e-8 around (0.3, 0.3, 0.3)
    coarse = minimize(bowl, [(0, 1)] * 3, method, max_evals=200, rng=0, polish=False)
    assert coarse.info["polishes"] == 0


@pytest.mark.parametrize("method", REGION_SEARCHES)
def test_region_search_ignores_monotone_rescaling_of_values(method):
    # On ranks only the order of the values matters, and the plateau test compares gaps
    # with spreads: f + sqrt(f) (increasing, gaps reshaped within a factor of 2) is
    # searched identically. (A map blowing one value far above the others, exp(f / 50),
    # censors it as a plateau, which the ranks of the others then see.)
    def stretched(x):
        f = branin(x)
        return float(f + np.sqrt(f))

    plain = minimize(branin, BRANIN_BOX, method, max_evals=80, rng=3, polish=False)
    other = minimize(stretched, BRANIN_BOX, method, max_evals=80, rng=3, polish=False)
    np.testing.assert_array_equal(
        np.array([x for x, _ in plain.history]), np.array([x for x, _ in other.history])
    )


@pytest.mark.parametrize("polish_method", ["bfgs", "gradient", "neldermead", "bfgs+neldermead"])
def test_every_polish_method_refines_the_basin(polish_method):
    def bowl(x):
        return float(np.sum((x - 0.3) ** 2))

    result = minimize(
        bowl, [(0, 1)] * 2, "probabilistic", max_evals=150, rng=0, polish_method=polish_method
    )
    assert result.info["polishes"] >= 1 and result.fun < 1e-8


def test_probabilistic_scales_to_six_dimensions():
    def bowl(x):
        return float(np.sum((x - 0.3) ** 2))

    driver = get_method("probabilistic")([(0, 1)] * 6, rng=0)
    design = driver.ask(1000)
    assert len(design) == 2**6 + 1  # corners and centre
    result = minimize(bowl, [(0, 1)] * 6, "probabilistic", max_evals=200, rng=0)
    assert result.nfev == 200 and result.fun < 1e-3  # the centre alone scores 0.24


def test_queue_compaction_drops_dead_regions_without_changing_the_search(monkeypatch):
    # Simplices die in other regions' cavities while still queued (a box of the tree
    # dies only when popped), so the Delaunay search is where dead entries pile up.
    # F is fixed: a moving estimate re-scores (rebuilds) the whole queue now and then.
    def run(compact_min):
        monkeypatch.setattr(probabilistic, "HEAP_COMPACT_MIN", compact_min)
        driver = get_method("probabilistic")([(0.0, 1.0)] * 3, rng=5, polish=False, F=0.3)
        result = driver.run(hartmann3, max_evals=250)
        _, regions, _ = driver._queue.entries()
        dead = int(np.count_nonzero(~np.isin(regions, driver._alive_regions())))
        return np.array([x for x, _ in result.history]), len(driver._queue), dead

    history, length, dead = run(8)
    reference, length_never, dead_never = run(10**9)
    np.testing.assert_array_equal(history, reference)
    assert dead_never > 0 and length < length_never
    assert dead <= length // 2 + 8  # compacted whenever the queue doubled


@pytest.mark.parametrize("method", REGION_SEARCHES)
def test_a_narrow_box_far_from_the_origin_is_searched_like_the_unit_cube(method):
    # Box -> unit -> box round trips drift by ~1e-7 here; a search that matched its own
    # points by coordinates would ask the same point forever.
    centre = np.array([1e3 + 3e-7, 1e3 + 6e-7])
    box = [(1e3, 1e3 + 1e-6)] * 2
    result = minimize(
        lambda x: float(np.sum(((x - centre) / 1e-6) ** 2)), box, method, max_evals=150, rng=0
    )
    assert len({tuple(x) for x, _ in result.history}) == result.nfev == 150
    assert result.fun < 1e-8


@pytest.mark.parametrize("name, budget", [("branin", 150), ("hartmann3", 300)])
def test_the_papers_form_reaches_one_percent(name, budget):
    # cap transform, linexp density with f_min (0: the values are >= 0 on Branin; none
    # on Hartmann 3), no margin, no polish; nu = 2 is the paper's index for a smooth
    # function (deviations from the linear interpolant are second order)
    function = FUNCTIONS[name]
    target = function.f_min + 0.01 * abs(function.f_min)
    for seed in range(3):
        result = minimize(function.fun, function.bounds, "probabilistic", max_evals=budget,
                          rng=seed, transform="cap", margin=0.0, polish=False, nu=2.0,
                          target=target)  # fmt: skip
        assert result.status is Status.TARGET, (seed, result.fun, result.message)


def test_zero_gains_do_not_stop_the_papers_form():
    # the margin used to put the reference below f_min = 0: every gain 0, 'converged'
    # after the 9 design points
    result = minimize(FUNCTIONS["goldstein-price"].fun, FUNCTIONS["goldstein-price"].bounds,
                      "probabilistic", max_evals=60, rng=0, transform="cap",
                      polish=False)  # fmt: skip
    assert result.nfev == 60 and result.status is Status.MAX_EVALS
