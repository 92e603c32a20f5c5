"""The compiled region queue pops what Python's heapq pops, and drops dead regions."""

import heapq

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from viewplan.optimize import region_queue
from viewplan.optimize.region_queue import EMPTY, FOUND, STALE, RegionQueue

# (gain, region, stamp): few distinct values, so ties in gain (and in gain and region) occur
entries = st.lists(
    st.tuples(st.sampled_from([0.5, 1.0, 2.0, 3.0]), st.integers(0, 5), st.integers(0, 2)),
    max_size=60,
)


@given(entries)
@settings(max_examples=60, deadline=None)
def test_pops_come_out_in_heapq_order(pushed):
    queue, reference = RegionQueue(), []
    owner = np.arange(6, dtype=np.int64)  # every region alive, kept at its own row
    for gain, region, stamp in pushed:
        queue.push(np.array([gain]), np.array([region]), np.array([region]), stamp, 0.0)
        heapq.heappush(reference, (-gain, region, stamp))
    while reference:
        key, region, stamp = heapq.heappop(reference)
        status, gain, got, _ = queue.head(owner, stamp, take=True)
        assert status == FOUND  # the stamp asked for is the head's: exact
        assert (gain, got) == (-key, region)
    assert queue.head(owner, 0, take=True)[0] == EMPTY


@given(entries)
@settings(max_examples=40, deadline=None)
def test_pop_after_a_peek_takes_what_a_taking_head_takes(pushed):
    """RegionQueue.pop after head(take=False) found the top: the queue pops the rest in
    heapq order, as after head(take=True)."""
    queue, reference = RegionQueue(), []
    owner = np.arange(6, dtype=np.int64)
    for gain, region, stamp in pushed:
        queue.push(np.array([gain]), np.array([region]), np.array([region]), stamp, 0.0)
        heapq.heappush(reference, (-gain, region, stamp))
    while reference:
        key, region, stamp = heapq.heappop(reference)
        assert queue.head(owner, stamp, take=False)[:3] == (FOUND, -key, region)
        queue.pop()
        assert len(queue) == len(reference)


def test_dead_and_pruned_regions_never_come_out_and_stale_ones_come_back():
    queue = RegionQueue()
    owner = np.array([0, -1, 2, 3], dtype=np.int64)  # region 1 is dead
    queue.push(np.array([4.0, 9.0, 1.0, 1e-9]), np.arange(4), np.arange(4), 7, 1e-6)
    assert len(queue) == 3  # region 3's gain is below the prune level
    assert queue.head(owner, 7, take=False)[:3] == (FOUND, 4.0, 0)  # 1 (9.0) is dead
    assert len(queue) == 2  # the dead entry was dropped on the way, the top kept
    status, _, count, _ = queue.head(owner, 8, take=True)  # a newer stamp: all stale
    assert status == STALE and sorted(queue.stale[:count, 0]) == [0, 2]
    assert len(queue) == 0


def test_compaction_keeps_exactly_the_alive_entries():
    queue = RegionQueue()
    rng = np.random.default_rng(0)
    gains = rng.random(1000)
    queue.push(gains, np.arange(1000), np.arange(1000), 0, 0.0)
    owner = np.where(np.arange(1000) % 3 == 0, np.arange(1000), -1)
    queue.compact(owner)
    kept = np.sort(gains[::3])[::-1]
    assert len(queue) == kept.size
    out = [queue.head(owner, 0, take=True)[1] for _ in range(kept.size)]
    np.testing.assert_array_equal(out, kept)


def test_a_push_beyond_the_reserved_room_is_an_error_not_a_stray_write():
    keys, ints = np.zeros(3), np.zeros((3, 3), dtype=np.int64)
    gains = np.array([0.5, 0.0, 2.0])  # the middle one is pruned: two entries fit in two
    assert region_queue.push(keys, ints, 1, gains, np.arange(3), np.arange(3), 0, 0.1) == 3
    assert sorted(keys) == [-2.0, -0.5, 0.0]
    before = keys.copy(), ints.copy()
    with pytest.raises(IndexError, match="room reserved"):
        region_queue.push(keys, ints, 3, np.array([1.0]), np.arange(1), np.arange(1), 0, 0.1)
    assert np.array_equal(keys, before[0]) and np.array_equal(ints, before[1])
