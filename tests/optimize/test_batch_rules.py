"""ask(n) with the fantasy batch rules of "probabilistic" ("believer", "liar")."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from viewplan.errors import ViewplanValueError
from viewplan.optimize import get_method

BRANIN_BOX = [(-5.0, 10.0), (0.0, 15.0)]
FANTASY_RULES = ["believer", "liar"]


def branin(x):
    b, c, t = 5.1 / (4 * np.pi**2), 5 / np.pi, 1 / (8 * np.pi)
    return (x[1] - b * x[0] ** 2 + c * x[0] - 6) ** 2 + 10 * (1 - t) * np.cos(x[0]) + 10


def sines(x):
    return float(np.sum(np.sin(3 * x)) + 0.1 * np.sum(x**2))


def sequential(rule, samples, **options):
    """A region search (no polish) on Branin after ``samples`` one-at-a-time steps."""
    driver = get_method("probabilistic")(
        BRANIN_BOX, rng=0, polish=False, batch_rule=rule, **options
    )
    while len(driver.history) < samples:
        asked = driver.ask(1)
        driver.tell(asked, [branin(x) for x in asked.x])
    return driver


def tag(driver, asked, i=0):
    """The driver's tag of point ``i`` of ``asked`` (before it is told)."""
    return driver._pending[int(asked.ids[i])][1]


def barycentric(corners, point):
    """Barycentric coordinates (d+1,) of ``point`` (d,) in the simplex ``corners`` (d+1, d)."""
    system = np.vstack([corners.T, np.ones(len(corners))])
    return np.linalg.solve(system, np.append(point, 1.0))


@pytest.mark.parametrize("rule", FANTASY_RULES)
def test_a_fantasy_batch_is_what_a_sequential_search_asks_when_told_the_fantasies(rule):
    # the batch of 4 against a copy of the driver asking one point at a time and told,
    # for each, the fantasy worked out here: the linear interpolant of its simplex's
    # vertex values at the point (barycentric coordinates by a linear solve), or their
    # worst. jitter=0 so the handed-out point is the simplex's candidate itself.
    driver = sequential(rule, 40, jitter=0.0)
    twin = copy.deepcopy(driver)
    rescorings = twin.rescorings
    batch = driver.ask(4)
    for k in range(4):
        asked = twin.ask(1)
        kind, sid = tag(twin, asked)[:2]
        assert kind == "simplex"
        np.testing.assert_allclose(asked.x[0], batch.x[k], rtol=0, atol=1e-9)
        vertices = twin.tri.vertices_of([sid])[0]
        values = twin._vertex_f[vertices]
        weights = barycentric(twin.tri.points[vertices], twin.to_unit(asked.x[0]))
        assert np.all(weights > -1e-9)  # the point lies in its simplex
        fantasy = values.max() if rule == "liar" else np.clip(weights @ values, values.min(),
                                                              values.max())  # fmt: skip
        twin.tell(asked, [fantasy])
    assert twin.rescorings == rescorings  # the model did not move meanwhile


@pytest.mark.parametrize("rule", FANTASY_RULES)
def test_true_values_replace_the_fantasies(rule):
    # after the batch is told its true values the driver is where a sequential search
    # told the same points and values would be: same vertex values, same next point,
    # and its lazy queue's head is the largest gain over every simplex (brute force)
    driver = sequential(rule, 40, jitter=0.0)
    twin = copy.deepcopy(driver)
    batch = driver.ask(4)
    values = [branin(x) for x in batch.x]
    driver.tell(batch, values)
    twin.tell(batch.x, values)  # plain points: inserted on tell
    assert not driver._fantasised
    n = driver.tri.n_points
    assert n == twin.tri.n_points
    np.testing.assert_allclose(driver.tri.points, twin.tri.points, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(driver._vertex_f[:n], twin._vertex_f[:n])
    regions = driver._alive_regions()
    brute = driver._gains(regions)
    gain, _, _ = driver._pop_top(take=False)
    assert gain == pytest.approx(brute.max(), rel=1e-12)
    np.testing.assert_allclose(driver.ask(1).x, twin.ask(1).x, rtol=0, atol=1e-9)


@pytest.mark.parametrize("rule", FANTASY_RULES)
@pytest.mark.parametrize("n", [4, 8])
def test_a_batch_is_n_distinct_new_points_and_the_seed_fixes_it(rule, n):
    def run(seed):
        driver = get_method("probabilistic")([(-1, 1), (2, 3), (0, 5)], rng=seed,
                                             polish=False, batch_rule=rule)  # fmt: skip
        batches = []
        while len(driver.history) < 120:
            asked = driver.ask(n)
            if driver._ready and len(driver.history) >= 9:  # after the initial design
                seen = np.array([x for x, _ in driver.history])
                assert len(asked) == n
                apart = np.linalg.norm(asked.x[:, None] - asked.x[None], axis=2)
                assert np.all(apart[~np.eye(n, dtype=bool)] > 1e-9)
                assert np.min(np.linalg.norm(asked.x[:, None] - seen[None], axis=2)) > 1e-9
                assert all(tag(driver, asked, i)[0] == "fantasy" for i in range(n))
            batches.append(asked.x.copy())
            driver.tell(asked, [sines(x) for x in asked.x])
        return np.vstack(batches)

    first = run(3)
    np.testing.assert_array_equal(first, run(3))
    assert not np.array_equal(first, run(4))


def test_pending_fantasies_stay_out_of_the_model():
    # asked but not yet told: the model's data are the told values only
    driver = sequential("believer", 30)
    pending = driver.ask(4)
    values, (pairs, lengths) = driver._model_data()
    told = np.sort([f for _, f in driver.history])
    np.testing.assert_array_equal(np.sort(values), told)
    assert pairs.max() < len(values) and len(pairs) == len(lengths)
    driver.tell(pending, [branin(x) for x in pending.x])
    assert len(driver._model_data()[0]) == driver.tri.n_points


def test_one_point_at_a_time_every_rule_is_the_same_search():
    runs = [sequential(rule, 60).history for rule in ["best", "spread", *FANTASY_RULES]]
    for history in runs[1:]:
        np.testing.assert_array_equal([x for x, _ in history], [x for x, _ in runs[0]])


def test_an_unknown_batch_rule_is_refused():
    with pytest.raises(ViewplanValueError, match="batch_rule"):
        get_method("probabilistic")(BRANIN_BOX, batch_rule="kriging")
