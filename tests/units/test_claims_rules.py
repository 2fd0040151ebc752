"""More rules of the decentralised slot claims (``lower/claims.py``), each on a case small
enough to work out by hand: the ``verify`` range at its bound, claims heard on no slot or
from a stale memory, herds counted by rivals and by searchers ahead, vouched vacancies
beyond the bounded search, and several patterns in one round."""

import numpy as np

from ehgrn.lower.claims import (
    UNCLAIMED,
    VACANCY_HOPS,
    NeighbourClaims,
    SlotBook,
    SlotIndex,
    claim_round,
    claim_slots,
    vouch_vacancies,
)

NAN2 = [np.nan, np.nan]


def _heard(positions, edges, distances=None, vacancies=None, hops=None):
    """Claims heard: each edge ``(receiver, sender, claimed point or NaN, proposal)``; the
    sender's distance to its point is measured from ``positions`` unless given."""
    positions = np.asarray(positions, dtype=float)
    receivers = np.array([e[0] for e in edges], dtype=np.int64)
    senders = np.array([e[1] for e in edges], dtype=np.int64)
    points = np.array([e[2] for e in edges], dtype=float).reshape(-1, 2)
    if distances is None:
        distances = np.linalg.norm(positions[senders] - points, axis=1)
    return NeighbourClaims(
        receivers,
        senders,
        points,
        np.asarray(distances, dtype=float),
        positions[senders],
        np.array([e[3] for e in edges], dtype=np.int64),
        None if vacancies is None else np.array(vacancies, dtype=float).reshape(-1, 2),
        None if hops is None else np.array(hops, dtype=np.int64),
    )


def _claims(positions, robots, current, slots, edges=(), **options):
    positions = np.asarray(positions, dtype=float)
    heard_options = {
        key: options.pop(key) for key in ("distances", "vacancies", "hops") if key in options
    }
    claims, proposals = claim_slots(
        positions,
        np.asarray(robots, dtype=np.int64),
        np.asarray(current, dtype=np.int64),
        np.asarray(slots, dtype=float),
        _heard(positions, list(edges), **heard_options),
        **options,
    )
    return claims.tolist(), proposals.tolist()


# verify: what a robot can check itself -----------------------------------------------------


def test_a_claim_exactly_verify_away_is_kept_and_one_farther_needs_a_voucher():
    """Robot 0 at (10, 0) holds s1 (2 m off) although s0 is under it: undisputed, kept.
    Held from 3 m (s2) with ``verify`` 2 m, the claim goes unless a neighbour vouches for
    s2; the robot then takes s0, the nearest slot it can check."""
    slots = [[10.0, 0.0], [12.0, 0.0], [13.0, 0.0]]
    robot = [[10.0, 0.0], [13.0, 5.0]]
    assert _claims(robot, [0], [1], slots, verify=2.0)[0] == [1]
    assert _claims(robot, [0], [2], slots, verify=2.0)[0] == [0]
    vouched = [(0, 1, NAN2, -1)]
    kept = _claims(robot, [0], [2], slots, vouched, vacancies=[slots[2]], hops=[0], verify=2.0)
    assert kept[0] == [2]


def test_a_free_slot_exactly_verify_away_can_be_taken_and_one_farther_cannot():
    slots = [[2.0, 0.0], [5.0, 0.0]]
    assert _claims([[0.0, 0.0]], [0], [UNCLAIMED], slots, verify=2.0)[0] == [0]
    assert _claims([[0.0, 0.0]], [0], [UNCLAIMED], slots, verify=1.99)[0] == [UNCLAIMED]


# what was heard: points on no slot, one sender heard at two times ----------------------------


def test_a_claim_on_no_slot_of_the_pattern_hides_none_of_its_slots():
    """Robot 1 claims (10, 10), far from both slots (another pattern's slot): robot 0 still
    takes its nearest slot, s1."""
    slots = [[0.0, 5.0], [0.0, 1.0]]
    positions = [[0.0, 0.0], [10.0, 10.0]]
    assert _claims(positions, [0], [UNCLAIMED], slots, [(0, 1, [10.0, 10.0], -1)])[0] == [1]


def test_two_slots_are_claimed_within_half_their_spacing_only():
    slots = np.array([[0.0, 0.0], [1.0, 0.0]])
    assert SlotIndex.of(slots).tolerance == 0.5
    # robot 1 claims a point 3 m off both slots: it hides neither from robot 0
    positions = [[0.0, 0.2], [0.0, 3.0]]
    assert _claims(positions, [0], [UNCLAIMED], slots, [(0, 1, [0.0, 3.0], -1)])[0] == [0]


def test_one_sender_heard_at_two_times_is_matched_point_by_point():
    """Robot 2 is heard by robot 0 claiming ``old`` (an older message still in memory) and
    by robot 1 claiming ``new``; each receiver sees the claim on the slot of the point it
    heard. Robot 0 holds the slot at ``old`` from 0.9 m, robot 2 claims it from 0.1 m:
    robot 0 gives it up for its nearest free slot. Robot 1 keeps the far slot s3."""
    slots = [[0.0, 0.0], [0.0, 1.0], [1.0, 1.0], [10.0, 10.0]]
    cases = (  # (old, new, robot 0's position, its slot before, after)
        ([1.0, 1.0], [0.0, 1.0], [1.0, 0.1], 2, 0),
        ([0.0, 1.0], [1.0, 1.0], [0.0, 0.1], 1, 0),
        ([0.0, 1.0], [0.0, 0.0], [0.9, 1.0], 1, 2),
    )
    for old, new, at, before, after in cases:
        positions = [at, [10.0, 10.1], [5.0, 5.0]]
        edges = [(0, 2, old, -1), (1, 2, new, -1)]
        claims, _ = _claims(positions, [0, 1], [before, 3], slots, edges, distances=[0.1, 0.1])
        assert claims == [after, 3]


# herds: rivals for the lost slot, searchers ahead for the chosen one -------------------------

LINE = [[float(x), 0.0] for x in range(6)]  # six slots 1 m apart on the x axis


def test_a_robot_that_lost_its_slot_to_two_rivals_takes_its_second_free_slot():
    """Robot 2 at (0, -0.5) held s0 = (0, 0); robots 0 and 1, above it, claim s0 from
    nearer. Its free slots, nearest first: (0, -1), (0, -2). Neither rival is nearer to
    (0, -1), but two rivals took s0 from it: it takes the second, (0, -2)."""
    slots = [[0.0, 0.0], [0.0, -1.0], [0.0, -2.0]]
    positions = [[0.0, 0.1], [0.0, 0.3], [0.0, -0.5]]
    edges = [(2, 0, slots[0], -1), (2, 1, slots[0], -1)]
    assert _claims(positions, [2], [0], slots, edges)[0] == [2]


def test_an_unclaimed_robot_counts_no_rivals_for_a_slot_it_did_not_hold():
    """Robot 2 (unclaimed, at (0, 0.6)) hears robots 0 and 1 claim s0 from nearer. It held
    nothing, so it lost nothing: it takes its nearest free slot s1 = (0, 1), which robot 1
    (0.7 m off) is no nearer to."""
    slots = [[0.0, 0.0], [0.0, 1.0], [0.0, 2.0]]
    positions = [[0.0, 0.1], [0.0, 0.3], [0.0, 0.6]]
    edges = [(2, 0, slots[0], -1), (2, 1, slots[0], -1)]
    assert _claims(positions, [2], [UNCLAIMED], slots, edges)[0] == [1]


def test_a_herd_robot_with_nothing_free_in_reach_disputes_and_does_not_take_a_claimed_slot():
    """``candidates=1``: a bounded search of the 4 nearest slots. Robot 2 lost s0 to robots
    0 and 1; s1 to s3 are claimed from far away (robots 3 to 5, 50 m off), s4 is free but
    fifth nearest. Nothing free in reach: it disputes s1 (claimed from farther than it is)."""
    positions = [[0.0, 0.1], [0.0, 0.3], [0.0, 0.5], [50.0, 50.0], [51.0, 50.0], [52.0, 50.0]]
    edges = [(2, 0, LINE[0], -1), (2, 1, LINE[0], -1)]
    edges += [(2, 3 + i, LINE[1 + i], -1) for i in range(3)]
    assert _claims(positions, [2], [0], LINE, edges, candidates=1)[0] == [1]


def test_a_searcher_in_the_first_row_of_the_round_also_yields_to_a_nearer_one():
    """Two unclaimed robots hear each other; both see slot 0 = (1, 0) as the nearest free.
    Robot 0 is the farther (0.6 m): it takes the second, slot 1 = (2, 0)."""
    slots = [[1.0, 0.0], [2.0, 0.0]]
    positions = [[1.0, 0.6], [1.0, 0.2]]
    edges = [(0, 1, NAN2, -1), (1, 0, NAN2, -1)]
    assert _claims(positions, [0, 1], [UNCLAIMED, UNCLAIMED], slots, edges)[0] == [1, 0]


def test_searchers_at_the_same_distance_are_not_ahead_of_each_other():
    """Robots at (-1, 0) and (1, 0), both unclaimed, both 1 m from slot 0 at the origin:
    neither is nearer, so both claim it this round (the tie rule settles it next round)."""
    slots = [[0.0, 0.0], [-3.0, 0.0], [3.0, 0.0]]
    positions = [[-1.0, 0.0], [1.0, 0.0]]
    edges = [(0, 1, NAN2, -1), (1, 0, NAN2, -1)]
    assert _claims(positions, [0, 1], [UNCLAIMED, UNCLAIMED], slots, edges)[0] == [0, 0]


def test_a_robot_keeping_its_claim_is_not_moved_on_by_a_searcher_nearer_to_it():
    """Robot 0 holds s0 undisputed; robot 1, unclaimed and nearer to s0, is heard. Robot 2
    looks for a slot elsewhere (so the herd rule runs this round). Robot 0 keeps s0."""
    slots = [[0.0, 0.0], [0.0, -1.0], [20.0, 0.0]]
    positions = [[0.0, -0.5], [0.0, 0.3], [20.0, 1.0]]
    claims, _ = _claims(positions, [0, 2], [0, UNCLAIMED], slots, [(0, 1, NAN2, -1)])
    assert claims == [0, 2]


# swaps --------------------------------------------------------------------------------------


def test_a_steady_robot_that_just_lost_its_claim_offers_no_swap():
    """Robot 0 at (4, 1) held s0 = (3, 1); robot 2 claims it from nearer, so robot 0 takes
    the only free slot, s1 = (10, 1). Robot 3 at (10, 1.5) claims s2 = (5, 1): trading would
    gain 61.25 - 1.25 = 60 m^2, but a robot whose claim just changed does not swap."""
    slots = [[3.0, 1.0], [10.0, 1.0], [5.0, 1.0]]
    positions = [[4.0, 1.0], [0.0, 0.0], [3.0, 1.5], [10.0, 1.5]]
    edges = [(0, 2, slots[0], -1), (0, 3, slots[2], -1)]
    claims, proposals = _claims(positions, [0], [0], slots, edges, steady=np.array([True]))
    assert claims == [1] and proposals == [-1]
    # once settled on s1, it proposes the trade to robot 3
    edges = [(0, 3, slots[2], -1)]
    assert _claims(positions, [0], [1], slots, edges)[1] == [3]


def test_a_contested_slot_is_not_swapped_into_whatever_else_was_heard():
    """The contested case of ``test_claims.py`` with one more heard claim, of a smaller key
    (robot 0 hears robot 3 claim s0): robot 1 still makes no offer for the contested s1."""
    slots = np.array([[3.0, 1.0], [4.0, 1.0], [9.0, 9.0]])
    positions = np.array([[9.0, 9.0], [4.0, 1.0], [3.0, 1.0], [4.0, 4.0]])
    edges = [(0, 3, slots[0], -1), (1, 2, slots[1], -1)]
    assert _claims(positions, [0, 1], [2, 0], slots, edges)[1] == [-1, 2]
    edges.append((1, 3, slots[1], -1))
    assert _claims(positions, [0, 1], [2, 0], slots, edges)[1] == [-1, -1]


# vacancies: taken beyond the bounded search, vouched for, relayed ---------------------------


def test_a_vouched_vacancy_beyond_the_search_is_taken_the_nearest_first():
    """``candidates=1`` (the 4 nearest slots searched) and ``verify`` 1 m: robot 0 at
    (-10, 0) knows no slot free itself. Neighbours vouch for s5 = (5, 0), then also for
    s4 = (4, 0): it takes the vouched one, the nearer of two."""
    positions = [[-10.0, 0.0], [-10.0, 1.0], [-10.0, -1.0]]
    one = [(0, 1, NAN2, -1)]
    claims, _ = _claims(
        positions,
        [0],
        [UNCLAIMED],
        LINE,
        one,
        vacancies=[LINE[5]],
        hops=[0],
        candidates=1,
        verify=1.0,
    )
    assert claims == [5]
    two = [(0, 1, NAN2, -1), (0, 2, NAN2, -1)]
    claims, _ = _claims(
        positions,
        [0],
        [UNCLAIMED],
        LINE,
        two,
        vacancies=[LINE[4], LINE[5]],
        hops=[0, 0],
        candidates=1,
        verify=1.0,
    )
    assert claims == [4]
    # a vouched slot that a neighbour is heard claiming is no vacancy
    positions.append([5.0, 0.5])
    claimed = [(0, 1, NAN2, -1), (0, 3, LINE[5], -1)]
    claims, _ = _claims(
        positions,
        [0],
        [UNCLAIMED],
        LINE,
        claimed,
        vacancies=[LINE[5], NAN2],
        hops=[0, 0],
        candidates=1,
        verify=1.0,
    )
    assert claims == [UNCLAIMED]


def test_a_free_slot_it_can_check_beats_a_farther_vouched_one():
    positions = [[0.0, 0.5], [0.0, 1.0]]
    claims, _ = _claims(
        positions,
        [0],
        [UNCLAIMED],
        LINE,
        [(0, 1, NAN2, -1)],
        vacancies=[LINE[5]],
        hops=[0],
        candidates=1,
        verify=1.0,
    )
    assert claims == [0]


def _vouch(positions, claims, slots, edges, verify, **heard):
    points, hops = vouch_vacancies(
        np.asarray(positions, dtype=float),
        np.arange(len(claims)),
        np.asarray(claims, dtype=np.int64),
        np.asarray(slots, dtype=float),
        _heard(positions, edges, **heard),
        verify,
    )
    return points.tolist(), hops.tolist()


def test_without_slots_or_robots_nobody_vouches_and_a_single_slot_is_vouched_for():
    none = _heard([[0.0, 0.0]], [])
    points, hops = vouch_vacancies(
        np.zeros((2, 2)), np.arange(2), np.full(2, UNCLAIMED), np.zeros((0, 2)), none, 2.0
    )
    assert points.shape == (2, 2) and np.isnan(points).all()
    assert hops.tolist() == [0, 0] and hops.dtype.kind == "i"
    points, hops = vouch_vacancies(
        np.zeros((1, 2)),
        np.zeros(0, dtype=np.int64),
        np.zeros(0, dtype=np.int64),
        np.array([[1.0, 0.0]]),
        none,
        2.0,
    )
    assert points.shape == (0, 2) and hops.shape == (0,)
    assert _vouch([[0.0, 0.0]], [UNCLAIMED], [[1.0, 0.0]], [], 2.0) == ([[1.0, 0.0]], [0])


def test_the_vacancy_vouched_for_may_be_slot_0_and_only_within_verify():
    slots = [[0.0, 0.0], [1.0, 0.0]]
    assert _vouch([[0.0, 0.0]], [1], slots, [], 2.5) == ([[0.0, 0.0]], [0])
    far = [[5.0, 0.0], [1.0, 0.0]]  # slot 0 beyond verify, slot 1 its own claim
    points, _ = _vouch([[0.0, 0.0]], [1], far, [], 2.5)
    assert np.isnan(points).all()


def test_a_slot_claimed_from_exactly_verify_is_no_vacancy():
    slots = [[0.0, 0.0], [1.0, 0.0], [6.0, 0.0]]
    positions = [[0.0, 0.0], [1.0, 2.5]]  # robot 1 claims slot 1 from exactly 2.5 m
    points, _ = _vouch(positions, [0, 1], slots, [(0, 1, slots[1], -1)], 2.5)
    assert np.isnan(points[0]).all()
    positions = [[0.0, 0.0], [1.0, 2.6]]  # from farther: on its way, the slot still counts
    points, _ = _vouch(positions, [0, 1], slots, [(0, 1, slots[1], -1)], 2.5)
    assert points[0] == [1.0, 0.0]


SPREAD = [[10.0, 0.0], [11.0, 0.0], [12.0, 0.0], [16.0, 0.0], [10.0, -7.0]]


def test_of_two_vacancies_heard_the_nearest_is_relayed_and_claimed_ones_are_not():
    """Robots 0 to 2 on s0 to s2 claim them (``verify`` 2.5 m: nothing else in reach). Robot
    2 vouches for s3 (6 m from robot 0), robot 1 for s4 (7 m): robot 0 relays s3, one hop
    more. Once robot 3, on s3, is heard claiming it, robot 0 relays s4 instead."""
    positions = SPREAD[:3] + [SPREAD[3]]
    edges = [(0, 2, SPREAD[2], -1), (0, 1, SPREAD[1], -1)]
    points, hops = _vouch(
        positions, [0, 1, 2, 3], SPREAD, edges, 2.5, vacancies=[SPREAD[3], SPREAD[4]], hops=[2, 0]
    )
    assert points[0] == SPREAD[3] and hops[0] == 3
    edges.append((0, 3, SPREAD[3], -1))
    points, hops = _vouch(
        positions,
        [0, 1, 2, 3],
        SPREAD,
        edges,
        2.5,
        vacancies=[SPREAD[3], SPREAD[4], NAN2],
        hops=[2, 0, 0],
    )
    assert points[0] == SPREAD[4] and hops[0] == 1


def test_a_vacancy_two_hops_short_of_the_limit_is_relayed_to_one_short():
    edges = [(0, 2, SPREAD[2], -1), (0, 1, SPREAD[1], -1)]
    points, hops = _vouch(
        SPREAD[:3],
        [0, 1, 2],
        SPREAD,
        edges,
        2.5,
        vacancies=[SPREAD[3], NAN2],
        hops=[VACANCY_HOPS - 2, 0],
    )
    assert points[0] == SPREAD[3] and hops[0] == VACANCY_HOPS - 1


# several patterns in one round ----------------------------------------------------------------


def _ring(centre, count, radius):
    angles = np.linspace(0, 2 * np.pi, count, endpoint=False)
    return np.asarray(centre) + radius * np.column_stack([np.cos(angles), np.sin(angles)])


def test_a_holder_of_a_small_pattern_never_claims_past_its_slots_in_a_shared_round():
    """Pattern 0 has two slots, both claimed from nearer than robot 0 (robots 2 and 3);
    pattern 1 (a ring far away, 20 slots, then 70: the sorted table, then the tree) has an
    unclaimed holder, robot 1. Robot 0 has nothing free and nothing to dispute: unclaimed,
    steering to its nearest slot; robot 1 claims its nearest ring slot."""
    small = np.array([[0.0, 0.0], [1.0, 0.0]])
    positions = np.array([[0.5, 1.0], [100.0, 0.0], [0.0, 0.1], [1.0, 0.1]])
    heard = _heard(positions, [(0, 2, small[0], -1), (0, 3, small[1], -1)])
    for count in (20, 70):
        ring = _ring([100.0, 0.0], count, 5.0)
        book = SlotBook.of([SlotIndex.of(small), SlotIndex.of(ring)])
        result = claim_round(
            positions,
            np.array([0, 1]),
            np.array([0, 1]),
            np.full(2, UNCLAIMED),
            book,
            heard,
            np.full(2, -1),
            np.ones(2, dtype=bool),
            np.inf,
        )
        nearest = int(np.argmin(np.linalg.norm(ring - positions[1], axis=1)))
        assert result.claims.tolist() == [UNCLAIMED, nearest]
        assert result.nearest.tolist() == [0, UNCLAIMED]


def test_a_vacancy_is_relayed_within_the_second_pattern_of_a_shared_round():
    """Pattern 0 (robot 0, on its only slot) and pattern 1, slots (100, 0), (101, 0),
    (102, 0) and (106, 0) held by robots 1 to 3 on the first three. Robot 1 hears robots 2
    and 3 claim theirs (from 0 m, within ``verify``), and robot 3 vouch for (106, 0), two
    hops out: robot 1 relays it at three hops."""
    first = np.array([[0.0, 0.0]])
    second = np.array([[100.0, 0.0], [101.0, 0.0], [102.0, 0.0], [106.0, 0.0]])
    positions = np.array([[0.0, 0.0], [100.0, 0.0], [101.0, 0.0], [102.0, 0.0]])
    heard = _heard(
        positions,
        [(1, 2, second[1], -1), (1, 3, second[2], -1)],
        vacancies=[NAN2, second[3]],
        hops=[0, 2],
    )
    book = SlotBook.of([SlotIndex.of(first), SlotIndex.of(second)])
    result = claim_round(
        positions,
        np.arange(4),
        np.array([0, 1, 1, 1]),
        np.array([0, 0, 1, 2]),
        book,
        heard,
        np.full(4, -1),
        np.ones(4, dtype=bool),
        2.5,
    )
    assert result.claims.tolist() == [0, 0, 1, 2]
    assert result.vacancies[1].tolist() == [106.0, 0.0] and result.vacancy_hops[1] == 3
