"""The loop's faster paths (issue 11) give what the plain ones gave, row for row."""

import numpy as np
import pytest

from ehgrn.lower.messages import (
    GatheredFields,
    Inbox,
    NeighbourMemory,
    merge_sightings,
    run_starts,
)
from ehgrn.upper.motifs import sigmoid

from .units import message_arrays
from .units.message_arrays import first_per_group


def _lexsort_first(groups, *keys):
    order = np.lexsort((*reversed(keys), groups))
    return order[run_starts(groups[order])]


def _random_keys(rng, count):
    keys = []
    for _ in range(int(rng.integers(0, 5))):
        kind = rng.integers(0, 3)
        if kind == 0:
            keys.append(rng.integers(-2, 3, count))
        elif kind == 1:
            keys.append(rng.integers(0, 2, count).astype(bool))
        else:
            keys.append(rng.choice([-np.inf, np.inf, np.nan, 0.0, -0.0, 1.5, 2.0], count))
    return keys


@pytest.mark.parametrize("sort_below", [0, 10**9])
def test_first_per_group_picks_the_rows_a_lexsort_puts_first(monkeypatch, sort_below):
    monkeypatch.setattr(message_arrays, "SORT_BELOW", sort_below)
    rng = np.random.default_rng(11)
    for _ in range(400):
        count = int(rng.integers(1, 50))
        # dense small ids, sparse huge ids and negative ids all take their own path
        scale = 10 ** int(rng.integers(0, 7))
        groups = rng.integers(0, 8, count) * scale - int(rng.integers(0, 2)) * 3
        keys = _random_keys(rng, count)
        assert np.array_equal(first_per_group(groups, *keys), _lexsort_first(groups, *keys))


def test_first_per_group_prefers_the_smallest_key_then_the_earliest_row(monkeypatch):
    monkeypatch.setattr(message_arrays, "SORT_BELOW", 0)
    groups = np.array([3, 1, 3, 1, 3])
    stamps = np.array([2.0, np.nan, 1.0, 5.0, 1.0])
    assert first_per_group(groups, stamps).tolist() == [3, 2]


def _plain_update(memory, inbox, now):
    """NeighbourMemory.update as it was: concatenate, sort all, keep each key's first row."""
    receivers = np.concatenate([inbox.receivers, memory.receivers])
    senders = np.concatenate([inbox.senders, memory.senders])
    heard = np.concatenate([np.full(len(inbox), now), memory.heard])
    values = {
        name: np.concatenate([inbox.fields[name], memory.values[name]])
        if name in memory.values
        else inbox.fields[name]
        for name in memory.names
    }
    keys = receivers * memory.robot_count + senders
    order = np.argsort(keys, kind="stable")
    newest = order[run_starts(keys[order])]
    fresh = heard[newest] >= now - memory.memory - 1e-9
    keep = newest[fresh]
    return receivers[keep], senders[keep], heard[keep], {n: v[keep] for n, v in values.items()}


def test_neighbour_memory_merge_matches_a_full_sort():
    rng = np.random.default_rng(5)
    count = 12
    memory = NeighbourMemory(count, 0.12, ("value", "position"))
    for round_index in range(60):
        now = 0.05 * round_index
        edges = int(rng.integers(1, 40))
        senders = rng.integers(0, count, edges)
        receivers = rng.integers(0, count, edges)
        outbox = {"value": rng.integers(0, 9, count), "position": rng.random((count, 2))}
        inbox = Inbox(senders, receivers, GatheredFields(outbox, senders))
        expected = _plain_update(memory, inbox, now)
        memory.update(inbox, now)
        assert np.array_equal(memory.receivers, expected[0])
        assert np.array_equal(memory.senders, expected[1])
        assert np.array_equal(memory.heard, expected[2])
        for name in memory.names:
            assert np.array_equal(memory.values[name], expected[3][name])


def _sightings_inbox(stamps, positions):
    senders, receivers = np.array([0, 1]), np.array([1, 0])
    outbox = {"stamp": stamps.copy(), "where": positions.copy()}
    return Inbox(senders, receivers, GatheredFields(outbox, senders))


def test_merge_sightings_keeps_what_no_message_is_fresher_than():
    stamps = np.array([[1.0], [1.0]])
    positions = np.array([[[0.0, 0.0]], [[5.0, 5.0]]])
    inbox = _sightings_inbox(np.array([[0.5], [1.0]]), np.array([[[9.0, 9.0]], [[9.0, 9.0]]]))
    merge_sightings(stamps, positions, inbox, "stamp", "where")
    assert stamps.tolist() == [[1.0], [1.0]]
    assert positions[:, 0].tolist() == [[0.0, 0.0], [5.0, 5.0]]


def test_merge_sightings_takes_a_fresher_message():
    stamps = np.array([[1.0], [-np.inf]])
    positions = np.zeros((2, 1, 2))
    inbox = _sightings_inbox(np.array([[1.0], [-np.inf]]), np.array([[[3.0, 4.0]], [[0, 0]]]))
    merge_sightings(stamps, positions, inbox, "stamp", "where")
    assert stamps.tolist() == [[1.0], [1.0]]
    assert positions[1, 0].tolist() == [3.0, 4.0]


def test_sigmoid_in_one_buffer_gives_the_plain_formula_bit_for_bit():
    rng = np.random.default_rng(2)
    field = rng.normal(0.0, 3.0, (40, 30))
    for x, theta, slope in [
        (field, np.array(0.37).reshape(1, 1), 10.0),
        (field[None], rng.random((3, 1, 1)), 4.0),
        (np.arange(5), 2, 1.5),
        (field.astype(np.float32), 0.3, 2.0),
        (0.2, 0.5, 3.0),
    ]:
        plain = 1.0 / (1.0 + np.exp(-(slope * (np.asarray(x) - np.asarray(theta)))))
        fast = sigmoid(x, theta, slope)
        assert np.asarray(fast).dtype == plain.dtype
        assert np.array_equal(fast, plain)
        tanh_form = 0.5 * (1.0 + np.tanh(0.5 * (slope * (np.asarray(x) - np.asarray(theta)))))
        np.testing.assert_allclose(
            fast, tanh_form, rtol=0, atol=1e-6 if plain.dtype == np.float32 else 1e-15
        )


@pytest.mark.filterwarnings("error")
def test_sigmoid_saturates_far_out_without_overflow_warnings():
    x = np.array([-1e308, -800.0, 0.0, 800.0, 1e308, np.inf, -np.inf])
    assert sigmoid(x, 0.0, 2.0).tolist() == [0.0, 0.0, 0.5, 1.0, 1.0, 1.0, 0.0]
    assert sigmoid(-800.0, 0.0, 2.0) == 0.0
    assert np.isnan(sigmoid(np.array([np.nan]), 0.0, 2.0)[0])


def test_the_shared_kd_tree_gives_the_radio_the_same_links_in_the_same_order():
    from scipy.spatial import cKDTree

    from ehgrn.sim.radio import Radio

    rng = np.random.default_rng(3)
    positions = rng.uniform(0.0, 20.0, (300, 2))
    radio = Radio(2.0, 0.0, 0, rng)
    everyone = np.ones(300, dtype=bool)
    own = radio.links(positions, everyone)
    shared = radio.links(positions, everyone, cKDTree(positions))
    assert len(own[0]) > 300
    assert all(np.array_equal(a, b) for a, b in zip(own, shared, strict=True))
    some = everyone.copy()
    some[::3] = False  # with robots stopped the tree over all of them is not used
    senders, receivers = radio.links(positions, some, cKDTree(positions))
    assert some[senders].all() and some[receivers].all()


def _random_sightings(rng, robots, items):
    stamps = np.where(
        rng.random((robots, items)) < 0.4, rng.integers(0, 5, (robots, items)), -np.inf
    )
    return stamps.astype(float), rng.random((robots, items, 2))


def test_known_sightings_merge_like_the_dense_tables_also_when_rounds_are_stacked():
    from ehgrn.lower.messages import KnownSightings
    from ehgrn.sim.radio import _stack

    rng = np.random.default_rng(8)
    robots, items = 9, 4
    for _ in range(50):
        rounds = [_random_sightings(rng, robots, items) for _ in range(int(rng.integers(1, 4)))]
        senders = rng.integers(0, robots * len(rounds), 30)  # rows of the stacked rounds
        receivers = rng.integers(0, robots, 30)
        dense = {
            "stamp": np.concatenate([s for s, _ in rounds]),
            "where": np.concatenate([p for _, p in rounds]),
        }
        sparse = {"known": _stack([KnownSightings.of(s, p) for s, p in rounds])}
        own_stamps, own_positions = _random_sightings(rng, robots, items)
        results = []
        for fields, keys in ((dense, ("stamp", "where")), (sparse, ("known",))):
            stamps, positions = own_stamps.copy(), own_positions.copy()
            inbox = Inbox(senders, receivers, GatheredFields(fields, senders))
            merge_sightings(stamps, positions, inbox, *keys)
            results.append((stamps, positions))
        assert np.array_equal(results[0][0], results[1][0])
        assert np.array_equal(results[0][1], results[1][1])
    assert not np.array_equal(results[0][0], own_stamps)  # messages did bring news
