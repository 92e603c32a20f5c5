"""The compiled per-region kernels against the numpy reference functions they replace."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from hypothesis import given, settings

from viewplan.optimize import region_kernels
from viewplan.optimize.models import RankTable, expected_gain
from viewplan.optimize.probabilistic import (
    FLAT_CONDITION,
    DelaunaySearch,
    RegionSearch,
    simplex_candidates,
)
from viewplan.optimize.tree import TreeSearch

from .driving import driven
from .test_candidates import degenerate_simplices


def kernel_candidates(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """simplex_geometry on (m, d+1, d) simplices, returned like simplex_candidates."""
    m, k, d = vertices.shape
    points = vertices.reshape(m * k, d)
    tri_vertices = np.arange(m * k, dtype=np.int32).reshape(m, k)
    verts, weights = np.zeros((m, k), dtype=np.int64), np.zeros((m, k))
    dx, cand = np.zeros(m), np.zeros((m, d))
    region_kernels.simplex_geometry(
        points, tri_vertices, np.arange(m), FLAT_CONDITION, verts, weights, dx, cand
    )
    np.testing.assert_array_equal(verts, tri_vertices)
    return cand, weights, dx


def well_shaped(rng: np.random.Generator, m: int, d: int) -> np.ndarray:
    """(m, d+1, d) simplices: the unit simplex's corners jittered, rotated, shifted."""
    corners = np.vstack([np.zeros(d), np.eye(d)])
    out = corners + 0.3 * rng.standard_normal((m, d + 1, d))
    rotations = np.linalg.qr(rng.standard_normal((m, d, d)))[0]
    return np.einsum("mkd,med->mke", out, rotations) + rng.random((m, 1, d))


@pytest.mark.parametrize("d", [1, 2, 3, 4, 5, 6])
def test_simplex_geometry_equals_the_numpy_candidates(d):
    rng = np.random.default_rng(d)
    vertices = well_shaped(rng, 500, d)
    for got, want in zip(kernel_candidates(vertices), simplex_candidates(vertices), strict=True):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)


def test_simplex_geometry_takes_the_longest_edge_midpoint_of_obtuse_and_flat_simplices():
    obtuse = [[0.0, 0.0], [4.0, 0.0], [2.0, 0.5]]  # circumcentre far below: midpoint of 0-1
    collinear = [[0.0, 0.0], [1.0, 1.0], [3.0, 3.0]]  # exactly singular: numpy would raise
    cand, weights, dx = kernel_candidates(np.array([obtuse, collinear]))
    np.testing.assert_allclose(cand, [[2.0, 0.0], [1.5, 1.5]])
    np.testing.assert_allclose(weights, [[0.5, 0.5, 0.0], [0.5, 0.0, 0.5]])
    np.testing.assert_allclose(dx, [0.5, np.sqrt(0.5)])  # to vertex 2 / to vertex 1


@settings(max_examples=100, deadline=None)
@given(degenerate_simplices())
def test_simplex_geometry_on_degenerate_simplices_gives_convex_combinations(vertices):
    cand, weights, dx = kernel_candidates(vertices)
    assert np.all(np.isfinite(cand)) and np.all(weights >= 0)
    np.testing.assert_allclose(weights.sum(axis=1), 1.0)
    np.testing.assert_allclose(np.einsum("mi,mik->mk", weights, vertices), cand, atol=1e-9)
    nearest = np.min(np.linalg.norm(vertices - cand[:, None], axis=2), axis=1)
    np.testing.assert_allclose(dx, nearest, atol=1e-12)


@pytest.mark.parametrize("density", sorted(region_kernels.DENSITY_CODES))
@pytest.mark.parametrize("f_min", [-np.inf, 0.0, -0.3])
def test_gains_equal_the_numpy_expected_gain(density, f_min):
    rng = np.random.default_rng(7)
    m = 20_000
    f_lin = rng.standard_normal(m) * rng.choice([1e-8, 1e-3, 1.0, 10.0, 1e3], m)
    f_lin = np.maximum(f_lin, f_min)
    mu = np.abs(rng.standard_normal(m)) * rng.choice([0.0, 1e-6, 1.0, 100.0], m)
    for f_best in (-0.2, 0.1, 5.0):
        want = expected_gain(f_lin, mu, f_best, f_min, density)
        got = np.empty(m)
        region_kernels.gains(f_lin, mu, f_best, f_min, region_kernels.DENSITY_CODES[density], got)
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-300)


def bumpy(x: np.ndarray) -> float:
    return float(np.sum((x - 0.3) ** 2 - 0.05 * np.cos(12.0 * x)))


def asked_points(monkeypatch, compiled: bool, dim: int, batch: int, **options) -> np.ndarray:
    monkeypatch.setattr(DelaunaySearch, "compiled", compiled)
    driver = driven("probabilistic", dim, bumpy, 300, batch=batch, rng=3, **options)
    return np.array([x for x, _ in driver.history])


@pytest.mark.parametrize(
    "dim, batch, options",
    [
        (2, 1, {}),
        (3, 1, {"polish": False}),
        (2, 4, {"transform": "cap", "polish": False}),
        (3, 1, {"density": "exponential", "transform": "cap", "polish": False}),
    ],
)
def test_a_run_asks_the_points_of_the_numpy_reference_path(monkeypatch, dim, batch, options):
    reference = asked_points(monkeypatch, False, dim, batch, **options)
    compiled = asked_points(monkeypatch, True, dim, batch, **options)
    np.testing.assert_allclose(compiled, reference, rtol=0, atol=1e-12)


def tree_points(monkeypatch, compiled: bool, dim: int, **options) -> np.ndarray:
    monkeypatch.setattr(TreeSearch, "compiled", compiled)
    driver = driven("tree", dim, bumpy, 400, batch=3, **options)
    return np.array([x for x, _ in driver.history])


@pytest.mark.parametrize(
    "dim, options", [(2, {}), (3, {"polish": False}), (6, {"transform": "cap", "polish": False})]
)
def test_the_tree_asks_the_points_of_the_numpy_reference_path_bit_for_bit(
    monkeypatch, dim, options
):
    reference = tree_points(monkeypatch, False, dim, **options)
    np.testing.assert_array_equal(tree_points(monkeypatch, True, dim, **options), reference)


def test_box_gains_equal_the_numpy_gains_of_the_boxes():
    driver = driven("tree", 3, bumpy, 200, polish=False)
    boxes = driver._alive_regions()
    f_lin, dx = driver._region_inputs(boxes)
    want = driver.model.gain(f_lin, dx, driver._region_best)
    np.testing.assert_array_equal(driver._gains(boxes), want)


def test_ranks_equal_numpy_searchsorted_lookups():
    rng = np.random.default_rng(5)
    levels = np.sort(np.round(rng.standard_normal(300), 1))  # many ties
    table = RankTable(levels)
    values = np.concatenate([rng.standard_normal(5000), levels, [np.nan, np.inf, -np.inf]])
    distinct, padded = table.distinct, table.padded
    upper = np.searchsorted(distinct, values, side="left")
    hit = distinct[np.minimum(upper, distinct.size - 1)] == values
    between = 0.5 * (padded[upper] + padded[upper + 1])
    want = np.where(hit, padded[upper + 1], np.where(upper == 0, 0.0, between))
    np.testing.assert_array_equal(table(values), want)
    np.testing.assert_array_equal(table(values[:6].reshape(2, 3)), want[:6].reshape(2, 3))
    assert table(0.05).shape == ()


@pytest.mark.parametrize("dim", [1, 2, 3, 6])
def test_edge_lengths_are_numpy_norms_bit_for_bit(dim):
    rng = np.random.default_rng(dim)
    points = rng.random((200, dim)) * np.array([1e-9, 1.0, 1e3, 7.0, 0.5, 3.0])[:dim]
    pairs = rng.integers(0, 200, (1000, 2))
    lengths = np.empty(len(pairs))
    region_kernels.edge_lengths(points, pairs, lengths)
    expected = np.linalg.norm(points[pairs[:, 0]] - points[pairs[:, 1]], axis=1)
    np.testing.assert_array_equal(lengths, expected)


def test_rank_table_levels_equal_numpy_unique():
    rng = np.random.default_rng(6)
    for size in (0, 1, 2, 7, 300):
        levels = np.sort(np.round(rng.standard_normal(size), 1))  # many ties
        table = RankTable(levels)
        distinct, counts = np.unique(levels, return_counts=True)
        mean_rank = (np.cumsum(counts) - 0.5 * (counts + 1)) / max(size - 1, 1)
        np.testing.assert_array_equal(table.distinct, distinct)
        np.testing.assert_array_equal(table.padded, np.concatenate([[0.0], mean_rank, [1.0]]))


def test_best_simplex_pops_what_the_python_loop_pops():
    driver = driven("probabilistic", 2, bumpy, 200, rng=1, polish=False)
    assert driver.compiled and driver._unmixed_code() is not None  # the compiled path
    driver._stamp += 1  # every key stale: each head is re-scored on the way
    driver._peeked = None  # (and the last tell's peek at the head forgotten)
    twin = copy.deepcopy(driver)
    for take in [False] + [True] * 60:
        got = driver._pop_top(take)  # region_kernels.best_simplex
        assert got == RegionSearch._pop_top(twin, take)  # queue.head + numpy re-scoring
    for got, want in zip(driver._queue.entries(), twin._queue.entries(), strict=True):
        np.testing.assert_array_equal(np.sort(got), np.sort(want))


def test_unit_points_are_numpy_to_unit_and_clip_bit_for_bit():
    rng = np.random.default_rng(5)
    bounds = np.array([[-2.0, 3.0], [0.0, 1e-3], [1e10, 1e10 + 1.0]])
    xs = bounds[:, 0] + (bounds[:, 1] - bounds[:, 0]) * rng.uniform(-0.2, 1.2, (500, 3))
    xs[:20] = bounds[:, 0]  # on the lower face
    xs[20:40] = bounds[:, 1]
    xs[40, 1], xs[41, 0] = -0.0, np.nan
    low, high = bounds[:, 0], bounds[:, 1]
    want = np.minimum(np.maximum((xs - low) / (high - low), 0.0), 1.0)
    got = region_kernels.unit_points(xs, bounds)
    np.testing.assert_array_equal(got.view(np.int64), want.view(np.int64))  # signed zeros too


@pytest.mark.parametrize("transform", ["rank", "cap"])
def test_model_values_are_the_models(transform):
    """region_kernels.model_values against VariationModel.model_values (ranks or cap,
    np.minimum's rules), on values with ties, inf, NaN, signed zeros and the cap itself,
    and ranks below two levels."""
    driver = driven("probabilistic", 2, bumpy, 200, polish=False, transform=transform)
    model = driver.model
    rng = np.random.default_rng(0)
    values = np.concatenate([np.round(rng.random(50), 2), [np.inf, np.nan, -1.0, 5.0]])
    values = np.concatenate([values, [-0.0, 0.0, model.cap], driver._vertex_f[:50]])
    code = region_kernels.RANKS if transform == "rank" else region_kernels.CAPPED
    for table in (model.rank_table, RankTable(np.zeros(1))):
        model._ranks = table
        out = np.full(len(values) + 3, -7.0)
        region_kernels.model_values(
            values, out, 3, len(values), code, table.distinct, table.padded, model.cap
        )
        np.testing.assert_array_equal(out[:3], -7.0)
        want = model.model_values(values[3:])
        np.testing.assert_array_equal(out[3 : len(values)].view(np.int64), want.view(np.int64))


def test_box_points_are_numpy_clip_to_box_and_clip_bit_for_bit():
    rng = np.random.default_rng(6)
    bounds = np.array([[-2.0, 3.0], [0.0, 1e-3], [-0.0, 0.7], [1e10, 1e10 + 1.0]])
    units = rng.uniform(-0.2, 1.2, (500, 4))
    specials = [-0.0, 0.0, 1.0, np.nextafter(1.0, 2.0), -1e-300, np.nan, np.inf, -np.inf]
    units[:100] = rng.choice(specials, (100, 4))
    low, high = bounds[:, 0], bounds[:, 1]
    want = np.minimum(np.maximum(low + units.clip(0.0, 1.0) * (high - low), low), high)
    got = region_kernels.box_points(units, bounds)
    np.testing.assert_array_equal(got.view(np.int64), want.view(np.int64))  # signed zeros too


@pytest.mark.parametrize("dim, batch", [(2, 1), (3, 1), (3, 3)])
@pytest.mark.parametrize("disabled", [("_tell_simplex",), ("_tell_simplex", "_queue_new")])
def test_new_simplices_are_queued_as_the_python_path_queues_them(monkeypatch, dim, batch, disabled):
    """A tell's one compiled call (``_tell_simplex``: insertion, value, geometry, gains,
    pushes; it hands over to ``_queue_new`` where arrays must grow) leaves the driver as
    the tell's insertion then ``_queue_new`` does, and both as the Python path
    (``_add_geometry`` + ``_enqueue``) does: same asks, same queue entries, same
    per-simplex geometry, triangulation and vertex values."""
    fast = driven("probabilistic", dim, bumpy, 300, batch=batch, polish=False)
    assert fast._unmixed_code() is not None  # the compiled path was open to it
    for name in disabled:
        monkeypatch.setattr(DelaunaySearch, name, lambda self, *args: False)
    slow = driven("probabilistic", dim, bumpy, 300, batch=batch, polish=False)
    for (x, f), (x_slow, f_slow) in zip(fast.history, slow.history, strict=True):
        np.testing.assert_array_equal(x, x_slow)  # the same points and values, in order
        assert f == f_slow
    for got, want in zip(fast._queue.entries(), slow._queue.entries(), strict=True):
        np.testing.assert_array_equal(got, want)
    alive = fast.tri.alive_simplices()
    np.testing.assert_array_equal(alive, slow.tri.alive_simplices())
    np.testing.assert_array_equal(fast.tri.simplices(), slow.tri.simplices())
    n = fast.tri.n_points
    np.testing.assert_array_equal(fast._vertex_f[:n], slow._vertex_f[:n])
    np.testing.assert_array_equal(fast._vertex_values(n)[:n], slow._vertex_values(n)[:n])
    rows = fast.tri.rows_of(np.asarray(alive, dtype=np.int64))
    for name in ("_sx_verts", "_sx_weights", "_sx_dx", "_sx_cand"):
        np.testing.assert_array_equal(getattr(fast, name)[rows], getattr(slow, name)[rows])


def told_extras(dim: int, batch: int, polish: bool) -> DelaunaySearch:
    """A 2-D or 3-D search told, after every third batch, one point it did not ask for."""
    driver = DelaunaySearch([(0.0, 1.0)] * dim, rng=0, polish=polish)
    extras = np.random.default_rng(1)
    for count in range(300):
        asked = driver.ask(batch)
        driver.tell(asked, [bumpy(x) for x in asked.x])
        if count % 3 == 0:
            extra = extras.random((1, dim))
            driver.tell(extra, [bumpy(extra[0])])
    return driver


@pytest.mark.parametrize("dim, batch, polish", [(2, 1, True), (3, 1, False), (3, 3, True)])
def test_the_peek_at_the_head_is_what_reading_the_queue_again_finds(
    monkeypatch, dim, batch, polish
):
    """An ask pops the head that the last tell's peek (``_queue_new``'s compiled one,
    or ``_check_converged``'s) found, without reading the queue again: the same asks
    and queue entries as a driver that forgets every peek, also when points it did not
    ask for are told in between."""
    fast = told_extras(dim, batch, polish)
    assert fast._peeked is not None  # the last tell left one
    reading = DelaunaySearch._pop_top

    def forgetful(self, take=True):
        self._peeked = None
        return reading(self, take)

    monkeypatch.setattr(DelaunaySearch, "_pop_top", forgetful)
    slow = told_extras(dim, batch, polish)
    for (x, f), (x_slow, f_slow) in zip(fast.history, slow.history, strict=True):
        np.testing.assert_array_equal(x, x_slow)
        assert f == f_slow
    for got, want in zip(fast._queue.entries(), slow._queue.entries(), strict=True):
        np.testing.assert_array_equal(got, want)
