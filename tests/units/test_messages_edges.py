"""Edge cases of message handling (``lower/messages.py``) worked out by hand: what a merge
keeps when a neighbour falls silent, sightings of equal age, per-(receiver, item) news on
several receivers at once, a sender row that knows nothing, a report exactly ``recent`` s
old, and negative group values on the sort-free path of ``first_per_group``."""

import numpy as np

from ehgrn.lower.messages import (
    NOBODY,
    Election,
    GatheredFields,
    Inbox,
    NeighbourMemory,
    merge_sightings,
    subtree_counts,
)

from .message_arrays import SORT_BELOW, first_per_group


def test_gathered_fields_name_the_outbox_fields_and_read_them_per_edge():
    outbox = {"claim": np.array([10, 20, 30]), "hop": np.array([0, 1, 2])}
    fields = GatheredFields(outbox, np.array([2, 0, 2]))
    assert list(fields) == ["claim", "hop"] and len(fields) == 2
    assert fields["claim"].tolist() == [30, 10, 30]
    assert dict(fields.items())["hop"].tolist() == [2, 0, 2]


def _edges(memory):
    return dict(
        zip(
            zip(memory.receivers.tolist(), memory.senders.tolist(), strict=True),
            zip(memory.values["claim"].tolist(), memory.heard.tolist(), strict=True),
            strict=True,
        )
    )


def test_a_neighbour_not_heard_this_round_stays_remembered_beside_the_new_ones():
    """At t = 0 robot 1 hears robot 2 (key 1 * 3 + 2 = 5); at t = 0.1 robot 0 hears robot
    1 (key 1), a key below every remembered one: both entries are kept, in key order."""
    memory = NeighbourMemory(3, 1.0, ("claim",))
    memory.update(Inbox(np.array([2]), np.array([1]), {"claim": np.array([7])}), 0.0)
    memory.update(Inbox(np.array([1]), np.array([0]), {"claim": np.array([8])}), 0.1)
    assert _edges(memory) == {(0, 1): (8, 0.1), (1, 2): (7, 0.0)}
    assert memory.receivers.tolist() == [0, 1]
    # and the other way round: a new key above the remembered one
    memory = NeighbourMemory(3, 1.0, ("claim",))
    memory.update(Inbox(np.array([1]), np.array([0]), {"claim": np.array([8])}), 0.0)
    memory.update(Inbox(np.array([2]), np.array([1]), {"claim": np.array([7])}), 0.1)
    assert _edges(memory) == {(0, 1): (8, 0.0), (1, 2): (7, 0.1)}


def test_a_sighting_as_old_as_ones_own_leaves_its_position_while_other_news_comes_in():
    """Robot 0 knows target 0 from t = 2 s at (9, 9). Robot 1 tells it target 0 from
    t = 2 s at (1, 1) (no news) and target 1 from t = 3 s (news, so the quick check that
    nothing is news does not end the merge first)."""
    stamps = np.array([[2.0, 0.0], [2.0, 3.0]])
    positions = np.zeros((2, 2, 2))
    positions[0, 0] = [9.0, 9.0]
    told = np.array([[[1.0, 1.0], [4.0, 4.0]]])
    inbox = Inbox(np.array([1]), np.array([0]), {"stamp": stamps[[1]], "where": told})
    merge_sightings(stamps, positions, inbox, "stamp", "where")
    assert stamps[0].tolist() == [2.0, 3.0]
    assert positions[0].tolist() == [[9.0, 9.0], [4.0, 4.0]]


def test_news_for_several_receivers_and_items_lands_on_each_receiver_and_item():
    """Three robots, two targets. Robot 1 tells robot 0 about target 1, and robot 2 about
    target 0: two distinct (receiver, item) pairs, each updated (keys r * 2 + item: 1, 4)."""
    stamps = np.array([[0.0, 0.0], [5.0, 6.0], [0.0, 0.0]])
    positions = np.zeros((3, 2, 2))
    told = np.array([[[1.0, 1.0], [2.0, 2.0]], [[1.0, 1.0], [2.0, 2.0]]])
    inbox = Inbox(np.array([1, 1]), np.array([0, 2]), {"stamp": stamps[[1, 1]], "where": told})
    # robot 0 already knows target 0 freshly, robot 2 target 1: only one item each is news
    stamps[0, 0] = stamps[2, 1] = 9.0
    merge_sightings(stamps, positions, inbox, "stamp", "where")
    assert stamps.tolist() == [[9.0, 6.0], [5.0, 6.0], [5.0, 9.0]]
    assert positions[0, 1].tolist() == [2.0, 2.0] and positions[2, 0].tolist() == [1.0, 1.0]


def test_a_sender_row_that_knows_nothing_sends_no_news():
    """A dense inbox of two rows; the last row (robot 2) knows no target at all."""
    stamps = np.array([[0.0], [4.0], [-np.inf]])
    positions = np.zeros((3, 1, 2))
    told = np.array([[[3.0, 3.0]], [[7.0, 7.0]]])
    inbox = Inbox(np.array([1, 2]), np.array([0, 0]), {"stamp": stamps[[1, 2]], "where": told})
    merge_sightings(stamps, positions, inbox, "stamp", "where")
    assert stamps[:, 0].tolist() == [4.0, 4.0, -np.inf]
    assert positions[0, 0].tolist() == [3.0, 3.0]


def test_a_child_reported_exactly_recent_seconds_ago_still_counts():
    memory = NeighbourMemory(2, 1.0, ("parent", "leader", "subtree"))
    fields = {"parent": np.array([0]), "leader": np.array([0]), "subtree": np.array([3.0])}
    memory.update(Inbox(np.array([1]), np.array([0]), fields), 0.75)
    leader, active = np.zeros(2, dtype=np.int64), np.ones(2, dtype=bool)
    assert subtree_counts(memory, leader, active, 1.0, 0.25).tolist() == [4.0, 1.0]
    assert subtree_counts(memory, leader, active, 1.01, 0.25).tolist() == [1.0, 1.0]


def test_negative_groups_within_a_small_range_give_the_rows_a_sort_would_put_first():
    """From ``SORT_BELOW`` rows on, groups -3..3 (a negative value but a small range) must
    be numbered densely, not used as table indices."""
    rng = np.random.default_rng(11)
    count = SORT_BELOW + 40
    groups = rng.integers(-3, 4, count)
    keys = rng.random(count)
    order = np.lexsort((keys, groups))
    starts = np.flatnonzero(np.concatenate([[True], groups[order][1:] != groups[order][:-1]]))
    assert first_per_group(groups, keys).tolist() == order[starts].tolist()


def test_an_election_starts_with_nobody_leading_and_no_heartbeat_heard():
    election = Election.start(3)
    assert election.leader.tolist() == [NOBODY] * 3 and election.parent.tolist() == [NOBODY] * 3
    assert election.stamp.tolist() == [-np.inf] * 3 and election.hop.tolist() == [0, 0, 0]


def test_a_robot_new_to_the_tree_takes_the_smaller_of_two_equal_parents_whatever_their_order():
    """Robot 3 has no parent yet; robots 2 and 1 (heard in either order), each one hop from
    leader 0 with the same heartbeat, offer it the same tree: it takes parent 1, two hops."""
    for order in ((2, 1), (1, 2)):
        election = Election.start(4)
        inbox = Inbox(
            np.array(order),
            np.array([3, 3]),
            {"leader": np.array([0, 0]), "leader_stamp": np.zeros(2), "hop": np.array([1, 1])},
        )
        election.step(inbox, np.zeros(4, bool), np.ones(4, bool), 0.05, 1.0)
        assert election.parent[3] == 1 and election.hop[3] == 2
