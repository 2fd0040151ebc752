"""The compiled passes of the message round (``lower/message_kernels.py``) against the array
code they replaced (kept here as the reference, as it stood before the kernels): the same
results bit for bit on random inputs with ties, NaN stamps, repeated edges and empty
inboxes, and the same rows winning the same ties."""

import numpy as np
import pytest

from ehgrn.lower.message_kernels import (
    leaders_of,
    memory_plan,
    newest_versions,
    organisers,
    record_sightings,
    same_words,
    settle_counts,
    subtree_sums,
)
from ehgrn.lower.messages import (
    NOBODY,
    Election,
    GatheredFields,
    Inbox,
    KnownSightings,
    NeighbourMemory,
    merge_sightings,
    rows_of,
    run_starts,
    subtree_counts,
)
from ehgrn.sim.radio import _stack

from .message_arrays import SORT_BELOW, first_per_group

# The array code the kernels replaced --------------------------------------------------------


def _election_by_arrays(election, inbox, organising, active, now, memory, latency):
    count = len(election.leader)
    me = np.arange(count)
    rows = [(me, election.leader, election.stamp, election.hop, election.parent)]
    if len(inbox):
        rows.append(
            (
                inbox.receivers,
                inbox.fields["leader"],
                inbox.fields["leader_stamp"],
                inbox.fields["hop"] + 1,
                inbox.senders,
            )
        )
    robot, leader, stamp, hop, parent = (
        np.concatenate(column) for column in zip(*rows, strict=True)
    )
    valid = (leader >= 0) & (leader != robot) & (stamp >= now - memory - hop * latency - 1e-9)
    valid &= active[robot]
    leads = organising & active
    robot = np.concatenate([robot[valid], me[leads]])
    leader = np.concatenate([leader[valid], me[leads]])
    stamp = np.concatenate([stamp[valid], np.full(int(leads.sum()), now)])
    hop = np.concatenate([hop[valid], np.zeros(int(leads.sum()), dtype=np.int64)])
    parent = np.concatenate([parent[valid], np.full(int(leads.sum()), NOBODY)])
    election.leader[:] = NOBODY
    election.stamp[:] = -np.inf
    election.hop[:] = 0
    election.parent[:] = NOBODY
    switch = parent != election.parent[robot]
    ranked = (leader * (int(hop.max(initial=0)) + 1) + hop) * 2 + switch
    best = first_per_group(robot, ranked, -stamp, parent)
    chosen = robot[best]
    election.leader[chosen] = leader[best]
    election.stamp[chosen] = stamp[best]
    election.hop[chosen] = hop[best]
    election.parent[chosen] = parent[best]


class _MemoryByArrays:
    """``NeighbourMemory`` as it was (sort the inbox, merge by ``searchsorted``)."""

    def __init__(self, robot_count, memory, names):
        self.robot_count, self.memory, self.names = robot_count, memory, names
        self.receivers = np.zeros(0, dtype=np.int64)
        self.senders = np.zeros(0, dtype=np.int64)
        self.heard = np.zeros(0)
        self.values = {}

    def update(self, inbox, now):
        if len(inbox):
            self._merge(inbox, now)
        fresh = self.heard >= now - self.memory - 1e-9
        self.receivers, self.senders = self.receivers[fresh], self.senders[fresh]
        self.heard = self.heard[fresh]
        self.values = {name: value[fresh] for name, value in self.values.items()}

    def forget(self, robots):
        stopped = set(np.flatnonzero(robots).tolist())  # entry by entry, unlike the memory
        keep = np.array(
            [
                receiver not in stopped and sender not in stopped
                for receiver, sender in zip(
                    self.receivers.tolist(), self.senders.tolist(), strict=True
                )
            ],
            dtype=bool,
        ).reshape(-1)
        self.receivers, self.senders = self.receivers[keep], self.senders[keep]
        self.heard = self.heard[keep]
        self.values = {name: value[keep] for name, value in self.values.items()}

    def _merge(self, inbox, now):
        keys = inbox.receivers * self.robot_count + inbox.senders
        order = np.argsort(keys, kind="stable")
        ordered = keys[order]
        starts = run_starts(ordered)
        new_rows, new_keys = order[starts], ordered[starts]
        old_keys = self.receivers * self.robot_count + self.senders
        where = np.minimum(np.searchsorted(new_keys, old_keys), len(new_keys) - 1)
        kept = np.flatnonzero(new_keys[where] != old_keys)
        kept_keys = old_keys[kept]
        at_new = np.arange(len(new_rows)) + np.searchsorted(kept_keys, new_keys)
        at_old = np.arange(len(kept)) + np.searchsorted(new_keys, kept_keys)

        def column(new, old):
            if old is None or len(kept) == 0:
                return new
            merged = np.empty((len(new) + len(kept),) + new.shape[1:], np.result_type(new, old))
            merged[at_new] = new
            merged[at_old] = old[kept]
            return merged

        self.receivers = column(inbox.receivers[new_rows], self.receivers)
        self.senders = column(inbox.senders[new_rows], self.senders)
        self.heard = column(np.full(len(new_rows), now), self.heard)
        self.values = {
            name: column(inbox.fields[name][new_rows], self.values.get(name)) for name in self.names
        }


def _known_by_arrays(stamps, positions):
    rows, items = np.nonzero(stamps > -np.inf)
    starts = np.zeros(len(stamps) + 1, dtype=np.int64)
    np.cumsum(np.bincount(rows, minlength=len(stamps)), out=starts[1:])
    return starts, items, stamps[rows, items], positions[rows, items]


def _merge_sightings_by_arrays(stamps, positions, inbox, stamp_key, position_key=None):
    if len(inbox) == 0 or stamps.shape[1] == 0:
        return
    table, rows = rows_of(inbox.fields, stamp_key)
    sparse = isinstance(table, KnownSightings)
    if sparse:
        first_known = table.starts[:-1]
        per_row, known_item = np.diff(table.starts), table.items
    else:
        known_row, known_item = np.nonzero(table > -np.inf)
        per_row = np.bincount(known_row, minlength=len(table))
        first_known = np.cumsum(per_row) - per_row
    per_edge = per_row[rows]
    edge = np.repeat(np.arange(len(rows)), per_edge)
    start = np.cumsum(per_edge) - per_edge
    known = first_known[rows][edge] + np.arange(len(edge)) - start[edge]
    item = known_item[known]
    heard = table.stamps[known] if sparse else table[rows[edge], item]
    news = heard > stamps[inbox.receivers[edge], item]
    edge, item, heard, known = edge[news], item[news], heard[news], known[news]
    if len(edge) == 0:
        return
    receiver = inbox.receivers[edge]
    best = first_per_group(receiver * stamps.shape[1] + item, -heard)
    edge, item, receiver, known = edge[best], item[best], receiver[best], known[best]
    stamps[receiver, item] = heard[best]
    if sparse:
        positions[receiver, item] = table.positions[known]
        return
    where, position_rows = rows_of(inbox.fields, position_key)
    positions[receiver, item] = where[position_rows[edge], item]


def _subtree_by_arrays(memory, leader, active, now, recent):
    subtree = active.astype(float)
    if len(memory) == 0:
        return subtree
    receivers = memory.receivers
    child = (memory.values["parent"] == receivers) & (memory.values["leader"] == leader[receivers])
    child &= (leader[receivers] >= 0) & (memory.heard >= now - recent - 1e-9)
    np.add.at(subtree, receivers[child], memory.values["subtree"][child])
    return np.where(active, subtree, 0.0)


def _newest_by_arrays(receivers, offered, stamps, ids, leaders_of, active, held_stamps):
    """``SwarmController._adopt_patterns`` up to its ``_hold``: (robots, versions, stamps)."""
    where = np.minimum(np.searchsorted(ids, offered), max(len(ids) - 1, 0))
    known = (ids[where] == offered) if len(ids) else np.zeros(len(offered), dtype=bool)
    heard = known & active[receivers]
    none = np.zeros(0, dtype=np.int64)
    if not heard.any():
        return none, none, np.zeros(0)
    receivers, offered, stamps = receivers[heard], offered[heard], stamps[heard]
    leaders = leaders_of[where[heard]]
    best = first_per_group(receivers, -stamps, leaders)
    receivers, offered, stamps = receivers[best], offered[best], stamps[best]
    newer = stamps > held_stamps[receivers]
    return receivers[newer], offered[newer], stamps[newer]


# Random inputs ---------------------------------------------------------------------------------


def _stamps(rng, shape, unknown=0.3, nan=0.1):
    """Stamps on a coarse grid (many ties), some unknown (-inf), some NaN."""
    stamps = np.round(rng.uniform(0.0, 1.0, shape) * 4) / 4
    stamps[rng.random(shape) < unknown] = -np.inf
    stamps[rng.random(shape) < nan] = np.nan
    return stamps


def _edges(rng, robots, edges):
    """Random (senders, receivers), repeated pairs and self-free."""
    senders = rng.integers(0, robots, edges)
    receivers = (senders + rng.integers(1, robots, edges)) % robots
    if edges > 4:
        senders[: edges // 4] = senders[edges // 4 : 2 * (edges // 4)]
        receivers[: edges // 4] = receivers[edges // 4 : 2 * (edges // 4)]
    return senders.astype(np.int64), receivers.astype(np.int64)


def _same(first, second):
    assert first.dtype == second.dtype and first.shape == second.shape
    assert np.array_equal(first, second, equal_nan=first.dtype.kind == "f")


# Election ------------------------------------------------------------------------------------


def _random_election(rng, robots):
    return Election(
        rng.integers(-1, robots, robots),
        _stamps(rng, robots, unknown=0.2),
        rng.integers(0, 4, robots),
        rng.integers(-1, robots, robots),
    )


def _copy(election):
    return Election(
        *(np.copy(a) for a in (election.leader, election.stamp, election.hop, election.parent))
    )


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("robots,edges", [(6, 0), (6, 20), (12, 60), (40, 2 * SORT_BELOW)])
def test_an_election_round_picks_what_the_array_code_picked(seed, robots, edges):
    rng = np.random.default_rng(seed)
    for latency in (0.0, 0.1):
        election = _random_election(rng, robots)
        senders, receivers = _edges(rng, robots, edges)
        outbox = {
            "leader": rng.integers(-1, robots, robots),
            "leader_stamp": _stamps(rng, robots, unknown=0.2),
            "hop": rng.integers(0, 4, robots),
        }
        inbox = Inbox(senders, receivers, GatheredFields(outbox, senders))
        organising, active = rng.random(robots) < 0.3, rng.random(robots) < 0.9
        reference = _copy(election)
        _election_by_arrays(reference, inbox, organising, active, 1.0, 0.5, latency)
        election.step(inbox, organising, active, 1.0, 0.5, latency)
        for name in ("leader", "stamp", "hop", "parent"):
            _same(getattr(election, name), getattr(reference, name))


def test_an_election_round_breaks_full_ties_by_the_smaller_parent_then_the_first_edge():
    """Robot 3 hears leader 0 at hop 1 with the same heartbeat from robots 2, 1 and 1 again:
    parent 1 wins (the smaller id), as in the array code."""
    election = Election.start(4)
    outbox = {
        "leader": np.array([0, 0, 0, NOBODY]),
        "leader_stamp": np.array([0.5, 0.5, 0.5, -np.inf]),
        "hop": np.array([0, 0, 0, 0]),
    }
    senders, receivers = np.array([2, 1, 1]), np.array([3, 3, 3])
    inbox = Inbox(senders, receivers, GatheredFields(outbox, senders))
    reference = _copy(election)
    none = np.zeros(4, dtype=bool)
    _election_by_arrays(reference, inbox, none, ~none, 1.0, 1.0, 0.0)
    election.step(inbox, none, ~none, 1.0, 1.0)
    assert election.parent[3] == reference.parent[3] == 1 and election.hop[3] == 1


# Neighbour memory -------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(4))
@pytest.mark.parametrize("robots", [5, 30])
def test_the_neighbour_memory_keeps_what_the_array_code_kept_round_after_round(seed, robots):
    rng = np.random.default_rng(seed)
    names = ("parent", "subtree", "position", "organising")
    memory = NeighbourMemory(robots, 0.15, names)
    reference = _MemoryByArrays(robots, 0.15, names)
    links, outbox, repeats = None, None, 0
    for round_index in range(60):
        now = 0.05 * round_index
        again = links is not None and rng.random() < 0.6  # the last round's links again
        if again:
            senders, receivers = (side.copy() for side in links)
            edges = len(senders)
            if rng.random() < 0.25:  # but one receiver moved to another robot
                edge = rng.integers(edges)
                receivers[edge] = (senders[edge] + rng.integers(1, robots)) % robots
        else:
            edges = 0 if rng.random() < 0.2 else int(rng.integers(1, 4 * robots))
            senders, receivers = _edges(rng, robots, edges)
        links = (senders, receivers) if edges else None
        if not (again and rng.random() < 0.7):  # else the same broadcasts again (at rest)
            outbox = {
                "parent": rng.integers(-1, robots, robots),
                "subtree": rng.integers(1, 5, robots).astype(float),
                "position": rng.random((robots, 2)),
                "organising": rng.random(robots) < 0.5,
            }
        else:
            outbox = {name: value.copy() for name, value in outbox.items()}
            repeats += 1
            if rng.random() < 0.2:  # one bit of one broadcast changed
                outbox["subtree"][rng.integers(robots)] += 1.0
        if rng.random() < 0.1:
            stopped = rng.random(robots) < 0.1
            memory.forget(stopped)
            reference.forget(stopped)
        inbox = (
            Inbox(senders, receivers, GatheredFields(outbox, senders)) if edges else Inbox.empty()
        )
        memory.update(inbox, now)
        reference.update(inbox, now)
        for name in ("receivers", "senders", "heard"):
            _same(getattr(memory, name), getattr(reference, name))
        assert set(memory.values) == set(reference.values)
        for name, value in memory.values.items():
            _same(value, reference.values[name])
        keys = memory.receivers * robots + memory.senders
        assert np.all(np.diff(keys) > 0)  # one entry per key, in key order
    assert repeats > 5  # the memory met the same inbox again


def test_the_neighbour_memory_takes_the_first_of_repeated_messages_from_a_plain_inbox():
    memory = NeighbourMemory(3, 1.0, ("claim",))
    inbox = Inbox(np.array([1, 2, 1]), np.array([0, 0, 0]), {"claim": np.array([7, 8, 9])})
    memory.update(inbox, 0.0)
    assert memory.senders.tolist() == [1, 2] and memory.values["claim"].tolist() == [7, 8]


def test_an_entry_heard_exactly_at_the_horizon_is_kept_as_the_array_code_kept_it():
    """``heard >= oldest`` (memory) and ``heard >= recent_since`` (convergecast), on equality."""
    receivers, senders, source = (np.full(3, 9) for _ in range(3))
    heard = np.full(3, 9.0)
    kept = memory_plan(
        np.array([0]),
        np.array([1]),
        3,
        np.array([1]),
        np.array([2]),
        np.array([0.5]),
        1.0,
        0.5,
        receivers,
        senders,
        heard,
        source,
    )
    assert kept == 2 and receivers.tolist()[:2] == [0, 1] and senders.tolist()[:2] == [1, 2]
    assert heard.tolist()[:2] == [1.0, 0.5] and source.tolist()[:2] == [0, -1]
    subtree = np.full(2, 9.0)
    subtree_sums(
        np.array([0]),
        np.array([0.5]),
        np.array([0]),
        np.array([0]),
        np.array([2.0]),
        np.array([0, 0]),
        np.ones(2, dtype=bool),
        0.5,
        subtree,
    )
    assert subtree.tolist() == [3.0, 1.0]


# Sightings ------------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("robots,items,edges", [(5, 3, 0), (5, 0, 10), (8, 4, 30), (30, 6, 200)])
def test_a_sightings_merge_keeps_what_the_array_code_kept(seed, robots, items, edges):
    rng = np.random.default_rng(seed)
    rounds = [
        (_stamps(rng, (robots, items)), rng.random((robots, items, 2)))
        for _ in range(int(rng.integers(1, 3)))
    ]
    rows = rng.integers(0, robots * len(rounds), edges)  # rows of the stacked rounds
    receivers = rng.integers(0, robots, edges)
    dense = {
        "stamp": np.concatenate([s for s, _ in rounds]),
        "where": np.concatenate([p for _, p in rounds]),
    }
    sparse = {"known": _stack([KnownSightings.of(s, p) for s, p in rounds])}
    own_stamps, own_positions = _stamps(rng, (robots, items)), rng.random((robots, items, 2))
    for fields, keys in ((dense, ("stamp", "where")), (sparse, ("known",))):
        inbox = Inbox(rows, receivers, GatheredFields(fields, rows))
        stamps, positions = own_stamps.copy(), own_positions.copy()
        merge_sightings(stamps, positions, inbox, *keys)
        expected_stamps, expected_positions = own_stamps.copy(), own_positions.copy()
        _merge_sightings_by_arrays(expected_stamps, expected_positions, inbox, *keys)
        _same(stamps, expected_stamps)
        _same(positions, expected_positions)


def test_a_sighting_as_fresh_as_another_heard_comes_from_the_first_edge():
    """Robot 0 hears target 0 stamped 1.0 from rows 1 and 2: row 1's position is taken."""
    stamps = np.array([[0.0], [1.0], [1.0]])
    where = np.array([[[0.0, 0.0]], [[1.0, 1.0]], [[2.0, 2.0]]])
    inbox = Inbox(np.array([1, 2]), np.array([0, 0]), {"known": KnownSightings.of(stamps, where)})
    inbox = Inbox(inbox.senders, inbox.receivers, GatheredFields(inbox.fields, np.array([1, 2])))
    own, positions = stamps[:1].copy(), where[:1].copy()
    merge_sightings(own, positions, inbox, "known")
    assert own.tolist() == [[1.0]] and positions[0, 0].tolist() == [1.0, 1.0]


@pytest.mark.parametrize("shape", [(0, 3), (4, 0), (1, 1), (7, 5)])
def test_known_sightings_are_the_finite_and_infinite_stamps_in_row_and_item_order(shape):
    rng = np.random.default_rng(shape[0] * 10 + shape[1])
    stamps = _stamps(rng, shape)
    stamps[rng.random(shape) < 0.1] = np.inf
    positions = rng.random(shape + (2,))
    known = KnownSightings.of(stamps, positions)
    expected = _known_by_arrays(stamps, positions)
    for value, reference in zip(
        (known.starts, known.items, known.stamps, known.positions), expected, strict=True
    ):
        _same(value, reference)


# Convergecast ----------------------------------------------------------------------------------


@pytest.mark.parametrize("seed", range(6))
def test_the_subtree_counts_are_what_the_array_code_counted(seed):
    rng = np.random.default_rng(seed)
    robots = 15
    memory = NeighbourMemory(robots, 1.0, ("parent", "leader", "subtree"))
    for now in (0.0, 0.1, 0.2, 0.3):
        senders, receivers = _edges(rng, robots, 40)
        outbox = {
            "parent": np.where(rng.random(robots) < 0.6, receivers[:robots], -1),
            "leader": rng.integers(-1, 3, robots),
            "subtree": rng.integers(1, 6, robots).astype(float),
        }
        memory.update(Inbox(senders, receivers, GatheredFields(outbox, senders)), now)
    leader = rng.integers(-1, 3, robots)
    active = rng.random(robots) < 0.8
    for recent in (0.0, 0.1, 0.25):
        expected = _subtree_by_arrays(memory, leader, active, 0.3, recent)
        _same(subtree_counts(memory, leader, active, 0.3, recent), expected)
    empty = NeighbourMemory(robots, 1.0, ("parent", "leader", "subtree"))
    _same(subtree_counts(empty, leader, active, 0.3, 0.25), active.astype(float))


# Pattern versions -------------------------------------------------------------------------------


def _newest(receivers, rows, offered, offered_stamps, ids, leaders, active, held):
    """``newest_versions`` into fresh arrays, cut to what it wrote."""
    count = len(active)
    robots, versions = np.full(count, 99), np.full(count, 99)
    stamps = np.full(count, 99.0)
    taken = newest_versions(
        receivers,
        rows,
        offered,
        offered_stamps,
        ids,
        leaders,
        active,
        held,
        robots,
        versions,
        stamps,
    )
    return robots[:taken], versions[:taken], stamps[:taken]


@pytest.mark.parametrize("seed", range(8))
@pytest.mark.parametrize(
    "robots,edges,versions", [(6, 0, 3), (6, 20, 0), (10, 60, 4), (40, 700, 6)]
)
def test_the_newest_pattern_versions_are_the_ones_the_array_code_adopted(
    seed, robots, edges, versions
):
    rng = np.random.default_rng(seed)
    ids = np.sort(rng.choice(20, versions, replace=False)).astype(np.int64)
    leaders = rng.integers(0, 3, versions)  # repeated leaders: ties go on to the edge order
    senders, receivers = _edges(rng, robots, edges)
    offered = rng.choice(np.concatenate([ids, [-1, 21]]), robots).astype(np.int64)
    offered_stamps = _stamps(rng, robots, unknown=0.1, nan=0.15)
    active = rng.random(robots) < 0.85
    held = _stamps(rng, robots, unknown=0.4, nan=0.1)
    found = _newest(receivers, senders, offered, offered_stamps, ids, leaders, active, held)
    expected = _newest_by_arrays(
        receivers, offered[senders], offered_stamps[senders], ids, leaders, active, held
    )
    for value, reference in zip(found, expected, strict=True):
        _same(value, reference)


def test_a_nan_offer_heard_first_does_not_hide_a_newer_version_heard_after_it():
    ids, leaders = np.array([0, 1]), np.array([0, 1])
    receivers, rows = np.array([0, 0]), np.array([0, 1])
    offered, stamps = np.array([0, 1]), np.array([np.nan, 2.0])
    held = np.array([1.0])
    robots, versions, taken = _newest(
        receivers, rows, offered, stamps, ids, leaders, np.ones(1, bool), held
    )
    assert robots.tolist() == [0] and versions.tolist() == [1] and taken.tolist() == [2.0]


def test_the_same_inbox_after_a_robot_stopped_brings_its_links_back():
    """The memory answers a repeated inbox from what it holds only while it holds every link
    of that inbox: after ``forget``, the same inbox again is merged, not skipped."""
    robots, names = 6, ("subtree",)
    senders, receivers = _edges(np.random.default_rng(1), robots, 20)
    outbox = {"subtree": np.arange(robots, dtype=float)}
    memory, reference = NeighbourMemory(robots, 1.0, names), _MemoryByArrays(robots, 1.0, names)
    stopped = np.zeros(robots, dtype=bool)
    stopped[receivers[0]] = True
    for now, forget in ((0.0, False), (0.05, True), (0.1, False)):
        if forget:
            memory.forget(stopped)
            reference.forget(stopped)
        inbox = Inbox(senders.copy(), receivers.copy(), GatheredFields(outbox, senders))
        memory.update(inbox, now)
        reference.update(inbox, now)
    _same(memory.receivers, reference.receivers)
    _same(memory.heard, reference.heard)
    _same(memory.values["subtree"], reference.values["subtree"])


def test_the_same_links_and_broadcasts_read_through_other_rows_are_merged_again():
    """An inbox is a repeat only if each edge reads the same broadcast row: the same links
    and tables with other rows (say, an outbox of the working robots in another order) are
    merged again."""
    robots, names = 6, ("subtree",)
    senders, receivers = _edges(np.random.default_rng(2), robots, 20)
    outbox = {"subtree": np.arange(robots, dtype=float)}
    memory, reference = NeighbourMemory(robots, 1.0, names), _MemoryByArrays(robots, 1.0, names)
    for now, rows in ((0.0, senders), (0.05, (senders + 1) % robots)):
        inbox = Inbox(senders.copy(), receivers.copy(), GatheredFields(outbox, rows))
        memory.update(inbox, now)
        reference.update(inbox, now)
    _same(memory.values["subtree"], reference.values["subtree"])
    _same(memory.heard, reference.heard)


def test_the_same_inbox_after_a_silent_round_that_outlived_the_memory_is_heard_again():
    """A round with nothing heard can let every entry expire; the last inbox again must then
    be merged (every link back), not answered from the emptied memory."""
    robots, names = 6, ("subtree",)
    senders, receivers = _edges(np.random.default_rng(4), robots, 20)
    outbox = {"subtree": np.arange(robots, dtype=float)}
    memory, reference = NeighbourMemory(robots, 0.1, names), _MemoryByArrays(robots, 0.1, names)
    for now, heard in ((0.0, True), (0.2, False), (0.25, True)):
        inbox = Inbox(senders.copy(), receivers.copy(), GatheredFields(outbox, senders))
        memory.update(inbox if heard else Inbox.empty(), now)
        reference.update(inbox if heard else Inbox.empty(), now)
    assert len(memory) > 0
    _same(memory.receivers, reference.receivers)
    _same(memory.heard, reference.heard)
    _same(memory.values["subtree"], reference.values["subtree"])


@pytest.mark.parametrize("length", [1, 4095, 4096, 4097, 8192, 10_001])
def test_same_words_finds_a_difference_in_any_block_and_at_its_edges(length):
    words = np.arange(length, dtype=np.uint64)
    assert same_words(words, words.copy())
    for index in {0, min(4095, length - 1), min(4096, length - 1), length - 1}:
        changed = words.copy()
        changed[index] ^= np.uint64(1) << np.uint64(63)
        assert not same_words(words, changed), index
    assert same_words(words[:0], words[:0])


def _settle_by_arrays(subtree, previous, steady_rounds, settle_rounds, estimate):
    """The controller's array code that ``settle_counts`` replaced."""
    steady = subtree == previous
    steady_rounds = np.where(steady, steady_rounds + 1, 0)
    settled = steady_rounds >= settle_rounds
    estimate = estimate.copy()
    estimate[settled] = subtree[settled]
    return steady_rounds, estimate


@pytest.mark.parametrize("seed", range(6))
def test_settle_counts_is_the_array_code_it_replaced(seed):
    """Twenty rounds of counts that often hold still, change, or turn NaN (never equal to
    itself: the count restarts), through both codes from the same start."""
    rng = np.random.default_rng(seed)
    robots = int(rng.integers(1, 40))
    settle_rounds = int(rng.integers(1, 6))
    previous = rng.integers(1, 4, robots).astype(float)
    rounds = rng.integers(0, 3, robots)
    estimate = np.zeros(robots)
    array_rounds, array_estimate = rounds.copy(), estimate.copy()
    settled_any = False
    for _ in range(20):
        subtree = np.where(rng.random(robots) < 0.7, previous, rng.integers(1, 4, robots))
        subtree[rng.random(robots) < 0.05] = np.nan
        array_rounds, array_estimate = _settle_by_arrays(
            subtree, previous, array_rounds, settle_rounds, array_estimate
        )
        settle_counts(subtree, previous, rounds, settle_rounds, estimate)
        assert np.array_equal(rounds, array_rounds)
        assert np.array_equal(estimate, array_estimate, equal_nan=True)
        settled_any |= bool(np.any(estimate > 0))
        previous = subtree
    assert settled_any


@pytest.mark.parametrize("seed", range(6))
def test_record_sightings_is_a_fancy_indexed_assignment(seed):
    """Repeated (observer, item) pairs included: the last one wins in both."""
    rng = np.random.default_rng(seed)
    robots, items, seen = (
        int(rng.integers(1, 30)),
        int(rng.integers(1, 5)),
        int(rng.integers(0, 40)),
    )
    observers, which = rng.integers(0, robots, seen), rng.integers(0, items, seen)
    positions = rng.normal(size=(seen, 2))
    stamps = np.where(rng.random((robots, items)) < 0.5, -np.inf, rng.random((robots, items)))
    estimates = rng.normal(size=(robots, items, 2))
    expected_stamps, expected_estimates = stamps.copy(), estimates.copy()
    expected_stamps[observers, which] = 7.5
    expected_estimates[observers, which] = positions
    record_sightings(observers, which, positions, stamps, estimates, 7.5)
    assert np.array_equal(stamps, expected_stamps)
    assert np.array_equal(estimates, expected_estimates)


@pytest.mark.parametrize("seed", range(6))
def test_organisers_and_leaders_are_the_array_code_they_replaced(seed):
    rng = np.random.default_rng(seed)
    robots = int(rng.integers(1, 40))
    active = rng.random(robots) < 0.8
    observers = rng.integers(0, robots, int(rng.integers(0, 2 * robots)))
    sees_target = np.zeros(robots, dtype=bool)
    sees_target[observers] = True
    organising = organisers(active, observers)
    assert np.array_equal(organising, active & sees_target)
    leader = np.where(rng.random(robots) < 0.5, np.arange(robots), rng.integers(-1, robots, robots))
    estimate = np.where(rng.random(robots) < 0.7, rng.integers(1, 30, robots), 0).astype(float)
    expected = np.flatnonzero(organising & (leader == np.arange(robots)) & (estimate > 0))
    assert np.array_equal(leaders_of(organising, leader, estimate), expected)
