"""The 2^d-tree region search: exact shared corners, bisection, 6D scaling."""

from __future__ import annotations

from itertools import product

import numpy as np
import pytest

from viewplan.optimize import get_method, minimize, region_kernels, tree_kernels
from viewplan.optimize.api import Asked
from viewplan.optimize.region_queue import RegionQueue
from viewplan.optimize.tree import GRID_BITS

from .driving import driven


def sphere(x):
    return float(np.sum((x - 0.3) ** 2))


def test_corners_are_evaluated_once_and_lie_on_the_dyadic_grid():
    result = minimize(sphere, [(0, 1)] * 3, "tree", max_evals=200, rng=0, polish=False)
    xs = np.array([x for x, _ in result.history])
    assert len(np.unique(xs, axis=0)) == len(xs)
    scaled = xs * 2.0**GRID_BITS
    np.testing.assert_array_equal(scaled, np.rint(scaled))


def test_first_bisection_halves_the_longest_side():
    driver = get_method("tree")([(0, 4), (0, 1)], rng=0, polish=False)
    corners = driver.ask(10)
    assert {tuple(c) for c in corners} == {(0, 0), (0, 1), (4, 0), (4, 1)}
    driver.tell(corners, [1.0, 2.0, 3.0, 4.0])
    new = driver.ask(10)
    # 2^(d-1) = 2 new corners on the mid-plane across the long (first) side
    assert {tuple(c) for c in new} == {(2, 0), (2, 1)}


def test_box_keys_are_mean_of_corners_and_half_diagonal():
    raw = get_method("tree")([(0, 1), (0, 1)], rng=0, polish=False, transform="cap")
    corners = raw.ask(4)
    raw.tell(corners, [0.0, 1.0, 2.0, 5.0])
    f_lin, dx = raw._region_inputs(raw._alive_regions())
    np.testing.assert_allclose(f_lin, [2.0])
    np.testing.assert_allclose(dx, [np.sqrt(2) / 2])
    # on ranks the corners are 0, 1/3, 2/3, 1 whatever their spacing: the mean is 1/2
    ranked = get_method("tree")([(0, 1), (0, 1)], rng=0, polish=False)
    ranked.tell(ranked.ask(4), [0.0, 1.0, 2.0, 1e9])
    np.testing.assert_allclose(ranked._region_inputs(ranked._alive_regions())[0], [0.5])


def test_six_dimensions_spend_32_samples_per_refinement():
    driver = get_method("tree")([(0, 1)] * 6, rng=0, polish=False)
    first = driver.ask(1000)
    assert len(first) == 64
    driver.tell(first, [sphere(x) for x in first])
    second = driver.ask(1000)
    # the batch is filled by further bisections; every one adds at most 32 corners
    assert 32 <= len(second) <= 1000
    result = minimize(sphere, [(0, 1)] * 6, "tree", max_evals=600, rng=0)
    assert result.fun < sphere(np.full(6, 0.5))


def test_the_region_count_is_kept_not_recounted():
    """diagnostics()['regions'] (read by callbacks, so O(1)) equals a scan of the boxes
    for alive complete ones after every batch, in 2-D and 3-D."""
    for dim in (2, 3):
        driver = get_method("tree")([(0.0, 1.0)] * dim, rng=0)
        scans = []

        def check(result, driver=driver, scans=scans):
            n = driver._n_boxes
            alive = np.flatnonzero((driver._box_owner[:n] >= 0) & driver._box_complete[:n])
            scans.append((result.info["regions"], alive.size))

        driver.run(lambda x: float(np.sum((x - 0.3) ** 2)), max_evals=400, callback=check)
        assert len(scans) > 50 and scans[-1][1] > 1
        assert all(kept == scanned for kept, scanned in scans)


@pytest.mark.parametrize("dim", [1, 2, 3, 6])
def test_split_box_halves_across_the_first_longest_side(dim):
    """tree_kernels.split_box and set_mid_corners against the bisection worked out with
    numpy: the halves' bounds, their corners (the parent's, the mid-plane ones in corner
    order), the mid-plane keys in corner order."""
    rng = np.random.default_rng(dim)
    offsets = np.array(list(product((0, 1), repeat=dim)))
    for _ in range(50):
        lo = rng.integers(0, 1000, (3, dim))
        hi = lo + rng.choice([1, 2, 8, 8, 13], (3, dim))  # ties for the longest side
        corners = rng.integers(0, 10**6, (3, 2**dim))
        owner = np.arange(3)
        mid_keys = np.full((2 ** (dim - 1), dim), -1)
        box_lo, box_hi, box_corners = (np.vstack([a, np.zeros_like(a)]) for a in (lo, hi, corners))
        box_owner = np.concatenate([owner, [-1, -1, -1]])
        axis = tree_kernels.split_box(1, 3, box_lo, box_hi, box_corners, box_owner, mid_keys)
        assert box_owner[1] == -1
        sides = hi[1] - lo[1]
        if sides.max() < 2:
            assert axis == -1
            continue
        assert axis == np.argmax(sides)
        middle = (lo[1, axis] + hi[1, axis]) // 2
        lower_hi, upper_lo = hi[1].copy(), lo[1].copy()
        lower_hi[axis] = upper_lo[axis] = middle
        np.testing.assert_array_equal(box_lo[3:5], [lo[1], upper_lo])
        np.testing.assert_array_equal(box_hi[3:5], [lower_hi, hi[1]])
        np.testing.assert_array_equal(box_corners[3:5], [corners[1], corners[1]])
        np.testing.assert_array_equal(box_owner, [0, -1, 2, 3, 4, -1])
        high = offsets[:, axis] == 1
        keys = np.where(offsets[high] == 1, hi[1], lo[1])
        keys[:, axis] = middle
        np.testing.assert_array_equal(mid_keys, keys)
        # the mid-plane vertices: the lower half's high corners, the upper half's low ones
        vertices = rng.integers(0, 10**6, len(keys))
        columns = np.flatnonzero(high)
        columns = np.concatenate([columns, columns ^ (1 << (dim - 1 - axis))])
        tree_kernels.set_mid_corners(box_corners, 3, columns, vertices)
        lower, upper = corners[1].copy(), corners[1].copy()
        lower[high], upper[~high] = vertices, vertices
        np.testing.assert_array_equal(box_corners[3:5], [lower, upper])


def test_push_box_gains_queues_what_box_gains_and_push_queue():
    driver = driven("tree", 3, sphere, 300, polish=False)
    boxes = driver._alive_regions()
    arguments = driver._gain_arguments()
    gains = np.empty(len(boxes))
    region_kernels.box_gains(boxes, *arguments, gains)
    prune = float(np.median(gains))  # some boxes pruned
    separate, fused = RegionQueue(), RegionQueue()
    separate.push(gains, boxes, boxes, 7, prune)
    keys, ints = fused.reserve(len(boxes))
    fused.size = tree_kernels.push_box_gains(boxes, *arguments, keys, ints, 0, 7, prune)
    assert 0 < fused.size < len(boxes)
    for a, b in zip(fused.entries(), separate.entries(), strict=True):
        np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(fused._ints[: fused.size, 2], separate._ints[: separate.size, 2])


@pytest.mark.parametrize(
    "bounds", [[(1e10, 1e10 + 1.0), (-3e12, -3e12 + 1.0)], [(1e16, 1e16 + 2.0)]]
)
def test_boxes_far_from_the_origin_complete_when_told_as_plain_points(bounds):
    """Far from the origin an asked corner's point loses grid steps to rounding (at
    1e10 a double is 2e-6 apart, at 1e16 the mid-point 1e16 + 1 does not exist), so
    its rounded grid key can name another corner. Told as plain points (no ids), every
    asked corner must still be found, or its boxes would wait for ever; with ids
    (run) the same."""
    centre = np.array([a + 0.3 * (b - a) for a, b in bounds])

    def bowl(x):
        return float(np.sum((x - centre) ** 2))

    driver = get_method("tree")(bounds, rng=0, polish=False, gain_tol=0.0)
    for _ in range(1500):
        asked = driver.ask(2)
        driver.tell(asked.x, [bowl(x) for x in asked.x])
        assert not (driver._vertex_state == tree_kernels.AWAITING).any()  # every corner found
    assert driver.diagnostics()["regions"] > 500  # bisections, not random points
    result = get_method("tree")(bounds, rng=0, polish=False).run(bowl, max_evals=3000)
    assert result.nfev == 3000 and result.info["regions"] > 1000


def test_the_corner_table_finds_every_key_and_no_other():
    """tree_kernels' open-addressing table against a dict: keys that share coordinates
    (so hashes collide in the low bits), looked up after each rebuild into a larger
    table; absent keys give -1."""
    rng = np.random.default_rng(3)
    keys = np.unique(rng.integers(0, 8, (300, 3)) * 2**37, axis=0)
    keys = keys[rng.permutation(len(keys))]
    vertex_keys = np.zeros((512, 3), dtype=np.int64)
    vertex_keys[: len(keys)] = keys
    for size in (1024, 2048):
        slots = np.empty(size, dtype=np.int64)
        tree_kernels.rehash(vertex_keys, len(keys), slots)
        assert (slots >= 0).sum() == len(keys)
        for vertex, key in enumerate(keys):
            assert tree_kernels.find_vertex(key, vertex_keys, slots) == vertex
        for key in rng.integers(0, 8, (100, 3)) * 2**37 + 1:  # off the keys' grid
            assert tree_kernels.find_vertex(key, vertex_keys, slots) == -1


def _check_tree_state(driver):
    """The compiled bookkeeping against a recount from the boxes' corners: corner states
    and values, each box's unknown corners and completeness, the waiting lists, the
    counters, the grid keys of every alive box's corners."""
    counts, state, known = driver._counts, driver._vertex_state, tree_kernels.KNOWN
    made, asked, n = (counts[i] for i in (tree_kernels.VERTICES, tree_kernels.ASKED, 0))
    assert set(state[:asked]) <= {tree_kernels.AWAITING, known}
    assert (state[asked:made] == tree_kernels.TO_ASK).all()
    np.testing.assert_array_equal(np.isnan(driver._vertex_f[:made]), state[:made] != known)
    alive = np.flatnonzero(driver._box_owner[:n] >= 0)
    corners = driver._box_corners[alive]
    unknown = (state[corners] != known).sum(axis=1)
    np.testing.assert_array_equal(driver._box_complete[alive], unknown == 0)
    waiting = alive[unknown > 0]
    groups = np.where(waiting == 0, 0, waiting - 1 + waiting % 2)  # halves: first odd box
    np.testing.assert_array_equal(driver._box_missing[groups], unknown[unknown > 0])
    assert counts[tree_kernels.WAITING] == len(waiting)
    assert counts[tree_kernels.REGIONS] == len(alive) - len(waiting)
    lists: dict[int, set[int]] = {}
    for vertex in np.flatnonzero(state[:made] != known):
        entry, lists[vertex] = driver._wait_head[vertex], set()
        while entry >= 0:
            lists[vertex].add(int(driver._waits[entry, 0]))
            entry = driver._waits[entry, 1]
    expected: dict[int, set[int]] = {v: set() for v in lists}
    for box, group in zip(waiting, groups, strict=True):
        for vertex in driver._box_corners[box]:
            if state[vertex] != known:
                expected[int(vertex)].add(int(group))
    assert lists == expected
    free, entry = 0, counts[tree_kernels.FREE]
    while entry >= 0:
        free, entry = free + 1, driver._waits[entry, 1]
    assert free + sum(map(len, lists.values())) == counts[tree_kernels.ENTRIES]
    offsets = driver._offsets.astype(bool)
    lo, hi = driver._box_lo[alive][:, None, :], driver._box_hi[alive][:, None, :]
    np.testing.assert_array_equal(driver._vertex_keys[corners], np.where(offsets, hi, lo))


@pytest.mark.parametrize("dim, batch", [(1, 1), (2, 1), (2, 5), (3, 2), (4, 9)])
def test_the_compiled_bookkeeping_matches_a_recount_after_every_step(dim, batch):
    driver = get_method("tree")([(0.0, 1.0)] * dim, rng=1, polish=False)
    held = None  # values held back to the next step: boxes wait on older corners
    for step in range(120):
        asked = driver.ask(batch)
        _check_tree_state(driver)
        half = len(asked) if step % 3 else max(1, len(asked) // 2)
        tells = [Asked(asked.x[:half], asked.ids[:half]), held]
        held = Asked(asked.x[half:], asked.ids[half:]) if half < len(asked) else None
        for told in filter(None, tells):
            driver.tell(told, [sphere(x) for x in told.x])
            _check_tree_state(driver)
    assert driver.diagnostics()["regions"] > 20


@pytest.mark.parametrize("transform", ["rank", "cap"])
def test_model_values_are_the_models(transform):
    """tree_kernels.model_values against VariationModel.model_values (ranks or cap),
    on values with ties, inf and NaN (an unknown corner), and below two levels."""
    driver = driven("tree", 2, sphere, 200, polish=False, transform=transform)
    rng = np.random.default_rng(0)
    values = np.concatenate([np.round(rng.random(50), 2), [np.inf, np.nan, -1.0, 5.0]])
    values = np.concatenate([values, driver._vertex_f[:50]])
    model = driver.model
    transform = driver._model_constants()[3][tree_kernels.TRANSFORM]
    for table in (model._ranks, type(model._ranks)(np.zeros(1))):
        model._ranks = table
        out = np.full(len(values) + 3, -7.0)
        tree_kernels.model_values(
            values, out, 3, len(values), transform, table.distinct, table.padded, model.cap
        )
        np.testing.assert_array_equal(out[:3], -7.0)
        np.testing.assert_array_equal(out[3 : len(values)], model.model_values(values[3:]))
