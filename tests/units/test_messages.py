"""Message handling (``lower/messages.py``) on a few hand-made edges."""

import numpy as np
import pytest

from ehgrn.lower.messages import (
    NOBODY,
    Detections,
    Election,
    Inbox,
    NeighbourMemory,
    merge_sightings,
    subtree_counts,
)


def test_no_detections_is_empty_but_knows_how_many_items_exist():
    none = Detections.none()
    assert len(none) == 0 and none.count == 0
    assert none.positions.shape == (0, 2)
    assert Detections.none(3).count == 3


def _memory():
    """Robot 0 heard 1 and 2, robot 1 heard 0, robot 2 heard 1."""
    memory = NeighbourMemory(3, 1.0, ("claim",))
    inbox = Inbox(
        senders=np.array([1, 2, 0, 1]),
        receivers=np.array([0, 0, 1, 2]),
        fields={"claim": np.array([10, 20, 30, 40])},
    )
    memory.update(inbox, 0.0)
    return memory


def test_a_stopped_robot_is_forgotten_by_the_others_and_forgets_them():
    memory = _memory()
    memory.forget(np.array([False, True, False]))
    edges = sorted(zip(memory.receivers.tolist(), memory.senders.tolist(), strict=True))
    assert edges == [(0, 2)]
    assert memory.values["claim"].tolist() == [20]
    assert memory.heard.tolist() == [0.0]


def test_forgetting_nobody_keeps_every_edge_with_its_values():
    memory = _memory()
    memory.forget(np.zeros(3, dtype=bool))
    heard = dict(
        zip(
            zip(memory.receivers.tolist(), memory.senders.tolist(), strict=True),
            memory.values["claim"].tolist(),
            strict=True,
        )
    )
    assert heard == {(0, 1): 10, (0, 2): 20, (1, 0): 30, (2, 1): 40}


def test_sightings_merge_from_a_plain_inbox_keeping_the_freshest():
    """Two targets. Robot 0 knows target 0 from t = 1 s; robot 1 tells it target 0 from
    t = 2 s and target 1 from t = 0.5 s; robot 2 tells it target 1 from t = 0.2 s."""
    stamps = np.array([[1.0, -np.inf], [2.0, 0.5], [-np.inf, 0.2]])
    positions = np.zeros((3, 2, 2))
    positions[0, 0] = [9.0, 9.0]
    told = np.array([[[0.0, 0.0], [0.0, 0.0]], [[1.0, 1.0], [2.0, 2.0]], [[0.0, 0.0], [3.0, 3.0]]])
    inbox = Inbox(
        senders=np.array([1, 2]),
        receivers=np.array([0, 0]),
        fields={"stamp": stamps[[1, 2]], "where": told[[1, 2]]},
    )
    merge_sightings(stamps, positions, inbox, "stamp", "where")
    assert stamps[0].tolist() == [2.0, 0.5]
    assert positions[0].tolist() == [[1.0, 1.0], [2.0, 2.0]]


def test_an_empty_inbox_has_no_edge_and_no_field():
    inbox = Inbox.empty()
    assert len(inbox) == 0 and inbox.fields == {}
    assert inbox.receivers.shape == inbox.senders.shape == (0,)
    assert np.arange(3)[inbox.receivers].shape == (0,)  # usable as an index


def test_memory_keeps_an_entry_for_exactly_its_memory_and_no_longer():
    memory = NeighbourMemory(2, 1.0, ("claim",))
    memory.update(Inbox.empty(), 2.0)  # nothing heard yet, whatever the time
    assert len(memory) == 0
    heard = Inbox(np.array([1]), np.array([0]), {"claim": np.array([7])})
    memory.update(heard, 0.0)
    memory.update(Inbox.empty(), 1.0)
    assert len(memory) == 1  # heard 1 s ago: still remembered
    memory.update(Inbox.empty(), 1.05)
    assert len(memory) == 0
    memory.update(Inbox(np.array([0]), np.array([1]), {"claim": np.array([8])}), 1.1)
    assert memory.values["claim"].tolist() == [8]  # it goes on after forgetting


def test_a_newer_message_from_the_same_sender_replaces_the_older():
    memory = NeighbourMemory(3, 1.0, ("claim",))
    memory.update(Inbox(np.array([1, 2]), np.array([0, 0]), {"claim": np.array([1, 2])}), 0.0)
    memory.update(Inbox(np.array([1]), np.array([0]), {"claim": np.array([5])}), 0.05)
    heard = dict(zip(memory.senders.tolist(), memory.values["claim"].tolist(), strict=True))
    assert heard == {1: 5, 2: 2} and sorted(memory.heard.tolist()) == [0.0, 0.05]


def test_sightings_merge_per_receiver_and_item_and_a_tie_keeps_ones_own():
    """Robots 0 and 1 both hear robots 2 and 3 about two targets."""
    stamps = np.array([[1.0, 0.0], [0.0, 3.0], [2.0, 1.0], [0.5, 2.0]])
    positions = np.zeros((4, 2, 2))
    positions[0, 0] = positions[1, 1] = [9.0, 9.0]
    told = np.arange(16, dtype=float).reshape(4, 2, 2)
    senders, receivers = np.array([2, 3, 2, 3]), np.array([0, 0, 1, 1])
    inbox = Inbox(senders, receivers, {"stamp": stamps[senders], "where": told[senders]})
    merge_sightings(stamps, positions, inbox, "stamp", "where")
    # robot 0: target 0 from robot 2 (2.0 > 1.0), target 1 from robot 3 (2.0)
    assert stamps[0].tolist() == [2.0, 2.0]
    assert positions[0].tolist() == [told[2, 0].tolist(), told[3, 1].tolist()]
    # robot 1: target 0 from robot 2; target 1 its own (3.0 beats everything it heard)
    assert stamps[1].tolist() == [2.0, 3.0]
    assert positions[1].tolist() == [told[2, 0].tolist(), [9.0, 9.0]]
    # a sighting as old as one's own is no news: one's own estimate stays
    own = np.array([[2.0], [2.0]])
    where = np.array([[[1.0, 1.0]], [[5.0, 5.0]]])
    tie = Inbox(np.array([1]), np.array([0]), {"stamp": own[[1]], "where": where[[1]]})
    merge_sightings(own, where, tie, "stamp", "where")
    assert where[0, 0].tolist() == [1.0, 1.0]


def _heartbeat(receiver, sender, leader, stamp, hop):
    return Inbox(
        np.array([sender]),
        np.array([receiver]),
        {"leader": np.array([leader]), "leader_stamp": np.array([stamp]), "hop": np.array([hop])},
    )


def test_a_heard_leader_is_followed_one_hop_further_for_exactly_the_memory():
    """Robot 1 hears robot 0 name leader 5, heartbeat at t = 0, 2 hops from it."""
    for now, follows in ((1.0, True), (1.05, False)):
        election = Election.start(3)
        organising = np.zeros(3, dtype=bool)
        election.step(_heartbeat(1, 0, 5, 0.0, 2), organising, np.ones(3, bool), now, 1.0)
        if follows:
            assert election.leader[1] == 5 and election.hop[1] == 3
            assert election.parent[1] == 0 and election.stamp[1] == 0.0
        else:
            assert election.leader[1] == NOBODY and election.stamp[1] == -np.inf
        assert election.leader[[0, 2]].tolist() == [NOBODY, NOBODY]


def test_only_organisers_lead_and_an_echo_of_ones_own_leadership_is_ignored():
    election = Election.start(3)
    organising = np.array([False, False, True])
    # robot 0 hears itself named leader (an echo from before it stopped organising)
    election.step(_heartbeat(0, 1, 0, 0.9, 1), organising, np.ones(3, bool), 1.0, 1.0)
    assert election.leader.tolist() == [NOBODY, NOBODY, 2]
    assert election.stamp[2] == 1.0 and election.hop[2] == 0


def _reports(edges, now):
    """Edges (receiver, sender, parent, leader, subtree) heard at ``now``."""
    receivers, senders, parents, leaders, subtrees = (np.array(c) for c in zip(*edges, strict=True))
    fields = {"parent": parents, "leader": leaders, "subtree": subtrees.astype(float)}
    return Inbox(senders, receivers, fields)


def test_a_subtree_counts_the_recent_reports_of_children_under_the_same_leader():
    memory = NeighbourMemory(5, 1.0, ("parent", "leader", "subtree"))
    memory.update(_reports([(0, 3, 0, 0, 1)], 0.5), 0.5)  # robot 3: heard 0.5 s before
    memory.update(
        _reports([(0, 1, 0, 0, 2), (1, 2, 1, 0, 1), (1, 4, 1, 7, 1)], 1.0), 1.0
    )  # robot 4 names robot 1 its parent, but under another leader
    leader = np.zeros(5, dtype=np.int64)
    active = np.ones(5, dtype=bool)
    counts = subtree_counts(memory, leader, active, 1.0, 0.25)
    assert counts.tolist() == [3.0, 2.0, 1.0, 1.0, 1.0]
    # a robot without a leader counts only itself; a stopped robot counts nothing
    leader[1] = -1
    active[2] = False
    assert subtree_counts(memory, leader, active, 1.0, 0.25).tolist() == [3.0, 1.0, 0.0, 1.0, 1.0]


def _election_round(state, heard, organising, now):
    """One ``Election.step`` from a hand-made state (leader, stamp, hop, parent per robot)
    and heard edges (receiver, sender, leader, leader_stamp, hop)."""
    election = Election(*(np.array(column) for column in state))
    receivers, senders, leaders, stamps, hops = (np.array(c) for c in zip(*heard, strict=True))
    inbox = Inbox(
        senders.astype(np.int64),
        receivers.astype(np.int64),
        {"leader": leaders, "leader_stamp": stamps.astype(float), "hop": hops},
    )
    count = len(election.leader)
    election.step(inbox, np.array(organising), np.ones(count, bool), now, 1.0)
    return election


def test_a_robot_takes_fewer_hops_when_offered_and_one_that_heard_nobody_has_hop_0():
    """Leader 0 (organising); robots 1 and 2 are one hop from it, robot 3 two hops, by robot
    1. Robot 4 has heard nobody. At t = 0.05 s robot 3 hears robots 2 and 1 at hop 1 of
    leader 0: it stays two hops out. In a second round it also hears robot 0 itself: one hop
    is fewer, so it switches to parent 0."""
    state = (
        [NOBODY, 0, 0, 0, NOBODY],
        [-np.inf, 0.0, 0.0, 0.0, -np.inf],
        [0, 1, 1, 2, 0],
        [NOBODY, 0, 0, 1, NOBODY],
    )
    organising = [True, False, False, False, False]
    election = _election_round(state, [(3, 2, 0, 0.0, 1), (3, 1, 0, 0.0, 1)], organising, 0.05)
    assert election.leader.tolist() == [0, 0, 0, 0, NOBODY]
    assert election.parent.tolist()[:3] == [NOBODY, 0, 0] and election.parent[4] == NOBODY
    assert election.hop.tolist() == [0, 1, 1, 2, 0]
    assert election.stamp.tolist() == [0.05, 0.0, 0.0, 0.0, -np.inf]
    heard = [(3, 2, 0, 0.0, 1), (3, 1, 0, 0.0, 1), (3, 0, 0, 0.05, 0)]
    election = _election_round(state, heard, organising, 0.1)
    assert election.parent[3] == 0 and election.hop[3] == 1 and election.stamp[3] == 0.05


@pytest.mark.xfail(
    strict=True,
    reason="bug in lower/messages.py Election.step: self.parent is reset to NOBODY before "
    "`switch = parent != self.parent[robot]` reads it, so the current parent is never "
    "preferred (docs/testing.md)",
)
def test_the_tree_keeps_its_parent_among_equal_hops():
    """Robot 3 is two hops from leader 0 by robot 2. It hears robots 1 and 2, both at hop 1
    with the same heartbeat: a tie, so it keeps parent 2 (the docstring's "then the current
    parent"), not the smaller id 1."""
    state = ([NOBODY, 0, 0, 0], [-np.inf, 0.0, 0.0, 0.0], [0, 1, 1, 2], [NOBODY, 0, 0, 2])
    heard = [(3, 1, 0, 0.0, 1), (3, 2, 0, 0.0, 1)]
    election = _election_round(state, heard, [True, False, False, False], 0.05)
    assert election.parent[3] == 2


def test_of_two_leaders_heard_the_smaller_id_wins_even_from_farther():
    """Robot 2 follows leader 4 at one hop and hears, by robot 1, of leader 0 three hops
    away (robot 0 is out of its range): it takes leader 0."""
    state = (
        [NOBODY, 0, 4, NOBODY, 4],
        [-np.inf, 0.0, 0.0, -np.inf, 0.05],
        [0, 2, 1, 0, 0],
        [NOBODY, 3, 4, NOBODY, NOBODY],
    )
    organising = [False, False, False, False, True]
    election = _election_round(state, [(2, 1, 0, 0.0, 2), (2, 4, 4, 0.05, 0)], organising, 0.05)
    assert election.leader[2] == 0 and election.parent[2] == 1 and election.hop[2] == 3
