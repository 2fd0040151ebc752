"""Unit tests of the decentralised slot claims (``lower/claims.py``), one rule at a time.

Each case is small enough to work out by hand: slots and robots on a few grid points, the
claims each robot heard written out edge by edge.
"""

import numpy as np

from ehgrn.lower.claims import (
    UNCLAIMED,
    NeighbourClaims,
    SlotBook,
    SlotIndex,
    claim_round,
    claim_slots,
    vouch_vacancies,
)


def _heard(positions, *edges):
    """Claims heard: each edge ``(receiver, sender, slot point, proposal)``; the sender's
    distance to the point is measured from its position in ``positions``."""
    if not edges:
        none = np.zeros(0, dtype=np.int64)
        return NeighbourClaims(none, none, np.zeros((0, 2)), np.zeros(0), np.zeros((0, 2)), none)
    receivers, senders, points, proposals = zip(*edges, strict=True)
    senders = np.array(senders)
    points = np.array(points, dtype=float)
    return NeighbourClaims(
        np.array(receivers),
        senders,
        points,
        np.linalg.norm(positions[senders] - points, axis=1),
        positions[senders],
        np.array(proposals),
    )


def _claim(positions, robots, current, slots, *edges, **options):
    positions = np.asarray(positions, dtype=float)
    slots = np.asarray(slots, dtype=float)
    return claim_slots(
        positions,
        np.asarray(robots),
        np.asarray(current),
        slots,
        _heard(positions, *edges),
        **options,
    )


def test_without_slots_or_robots_nobody_claims_or_proposes():
    claims, proposals = _claim([[0, 0], [1, 0]], [0, 1], [2, 0], np.zeros((0, 2)))
    assert claims.tolist() == [UNCLAIMED, UNCLAIMED]
    assert proposals.tolist() == [-1, -1]
    claims, proposals = _claim([[0, 0]], np.zeros(0, dtype=np.int64), [], [[0, 0]])
    assert claims.shape == proposals.shape == (0,)


def test_a_robot_that_hears_nothing_claims_its_nearest_slot():
    # one slot, one robot: it takes it
    claims, proposals = _claim([[2, 2]], [0], [UNCLAIMED], [[0, 0]])
    assert claims.tolist() == [0] and proposals.tolist() == [-1]
    # three slots: the nearest, whatever the order
    slots = [[5, 0], [0, 1], [0, 3]]
    claims, _ = _claim([[0, 0]], [0], [UNCLAIMED], slots)
    assert claims.tolist() == [1]


def test_a_claim_index_past_the_last_slot_counts_as_no_claim():
    slots = [[0, 0], [4, 0], [8, 0]]
    claims, _ = _claim([[3.5, 0]], [0], [3], slots)
    assert claims.tolist() == [1]


def test_an_undisputed_claim_is_kept_even_where_another_slot_is_nearer():
    slots = [[0, 0], [4, 0], [8, 0]]
    claims, _ = _claim([[0.1, 0]], [0], [2], slots)
    assert claims.tolist() == [2]


def test_the_farther_claimant_moves_whichever_its_id():
    """Robot 0 is the farther of two claimants of slot 1 at (3, 1): it moves to slot 0,
    robot 1 keeps slot 1 (the tie rule plays no part: 2 m against 1 m)."""
    slots = [[6, 1], [3, 1]]
    positions = [[3, -1], [3, 0]]
    claims, _ = _claim(positions, [0, 1], [1, 1], slots, (0, 1, slots[1], -1), (1, 0, slots[1], -1))
    assert claims.tolist() == [0, 1]


def test_a_tie_in_distance_leaves_the_slot_to_the_smaller_id():
    slots = [[2, 1], [5, 1]]
    for positions in ([[1, 1], [3, 1]], [[3, 1], [1, 1]]):
        claims, _ = _claim(
            positions, [0, 1], [0, 0], slots, (0, 1, slots[0], -1), (1, 0, slots[0], -1)
        )
        assert claims.tolist() == [0, 1]


def test_a_neighbour_without_a_claim_does_not_hide_the_claims_of_the_others():
    """Robot 0 hears robot 1 claim nothing (a NaN point) and robot 2 claim slot 0 from
    nearer: robot 0 gives slot 0 up for slot 1."""
    slots = [[0, 0], [0, 3]]
    positions = np.array([[0, -1.0], [5, 5], [0, -0.5]])
    claims, _ = _claim(
        positions, [0], [0], slots, (0, 1, [np.nan, np.nan], -1), (0, 2, slots[0], -1)
    )
    assert claims.tolist() == [1]


def test_claims_heard_by_a_robot_outside_the_pattern_are_not_its_holders_business():
    """Robots 0 and 2 hold the pattern; robot 1 does not. What robot 1 heard (a claim on
    slot 1 from 1 cm) must not move robot 2 off slot 1."""
    slots = [[0, 0], [2, 0]]
    positions = np.array([[0, -1.0], [1.99, 0.0], [2, -1.0], [2, 0.01]])
    claims, _ = _claim(positions, [0, 2], [0, 1], slots, (1, 3, slots[1], -1))
    assert claims.tolist() == [0, 1]


def test_a_claim_within_half_the_slot_spacing_is_a_claim_on_that_slot():
    slots = np.array([[0, 0], [3, 0], [3, 4]])  # closest pair 3 m apart
    assert SlotIndex.of(slots).tolerance == 1.5
    assert SlotIndex.of(slots[:1]).tolerance == np.inf
    positions = np.array([[0, -2.0], [5, 5]])
    for offset, disputed in ((1.5, True), (1.6, False)):
        # robot 1, 0.1 m from the point it claims, claims it from nearer than robot 0
        point = [0.0, offset]
        positions[1] = [0.0, offset + 0.1]
        claims, _ = _claim(positions, [0], [0], slots, (0, 1, point, -1))
        assert claims.tolist() == ([1] if disputed else [0])


def test_a_free_slot_is_taken_before_one_claimed_from_farther():
    """Slot 1 is robot 0's nearest, but robot 1 claims it (from 2 m); slot 0 is free."""
    slots = [[0, 2], [0, 1]]
    positions = np.array([[0, 0.0], [0, -1.0]])
    claims, _ = _claim(positions, [0], [UNCLAIMED], slots, (0, 1, slots[1], -1))
    assert claims.tolist() == [0]


def test_when_every_slot_is_claimed_the_robot_disputes_one_claimed_from_farther():
    """Slot 1 (nearest) is claimed from 0.1 m, slot 0 from 5 m: robot 0 (2 m from slot 0)
    takes slot 0."""
    slots = [[0, 2], [0, 1]]
    positions = np.array([[0, 0.0], [0, 1.1], [0, 7.0]])
    claims, _ = _claim(
        positions, [0], [UNCLAIMED], slots, (0, 1, slots[1], -1), (0, 2, slots[0], -1)
    )
    assert claims.tolist() == [0]


def test_a_robot_outnumbering_the_slots_stays_unclaimed():
    """The only slot is claimed from nearer, and there is nothing else to dispute: the
    surplus robot stays unclaimed, as the central solve leaves it (main after 47d0b6f; at
    47d0b6f, where the mutation run was made, it claimed its nearest slot)."""
    positions = np.array([[0, 0.0], [0, 0.9]])
    claims, _ = _claim(positions, [0], [UNCLAIMED], [[0, 1]], (0, 1, [0, 1], -1))
    assert claims.tolist() == [UNCLAIMED]


def _line(origin):
    return [[origin + 1.0 * i, 0.0] for i in range(1, 6)]


def test_the_search_widens_to_four_times_the_candidates_then_disputes():
    """``candidates=1``: a robot whose nearest slot is claimed looks at its 4 nearest. Two
    robots, one per row of five slots 1 m apart (robot 1 is the second row of the search)."""
    slots = _line(0.0) + _line(100.0)  # slots 0-4 for robot 0, 5-9 for robot 1
    positions = np.array([[0, 0.0], [100, 0.0], [50, 50.0]])
    claimant = 2  # claims from 50 m and more: never nearer than robots 0 or 1
    unclaimed = [UNCLAIMED, UNCLAIMED]
    # nearest claimed, second free: the wider search finds it
    edges = [(0, claimant, slots[0], -1), (1, claimant, slots[5], -1)]
    claims, _ = _claim(positions, [0, 1], unclaimed, slots, *edges, candidates=1)
    assert claims.tolist() == [1, 6]
    # each robot's own first free slot: the second for robot 0, the third for robot 1
    edges.append((1, claimant, slots[6], -1))
    claims, _ = _claim(positions, [0, 1], unclaimed, slots, *edges, candidates=1)
    assert claims.tolist() == [1, 7]
    # the four nearest claimed, the fifth free: beyond the search, so the robot disputes its
    # nearest claimed (from farther) rather than travel to the fifth
    edges = [(0, claimant, slots[i], -1) for i in range(4)]
    edges += [(1, claimant, slots[i], -1) for i in range(5, 9)]
    claims, _ = _claim(positions, [0, 1], unclaimed, slots, *edges, candidates=1)
    assert claims.tolist() == [0, 5]


def test_what_a_robot_keeping_its_claim_heard_does_not_steer_the_others():
    """Robot 0 keeps slot 0 and heard slot 2 claimed; robots 1 and 2 look again. Slot 2 is
    robot 2's nearest and nobody robot 2 heard claims it."""
    slots = [[0, 0], [10, 0], [20, 0]]
    positions = np.array([[0, -1.0], [10, -1.0], [20, -1.0], [20, -30.0]])
    claims, _ = _claim(positions, [0, 1, 2], [0, UNCLAIMED, UNCLAIMED], slots, (0, 3, slots[2], -1))
    assert claims.tolist() == [0, 1, 2]


# Swaps: the decentralised 2-opt step ------------------------------------------------------

# Two slots 1 m apart; robot 0 stands on slot 1 but claims slot 0, robot 1 the other way
# round (no slot at the origin, so a sign slip shows). Before a swap the pair's squared
# distances sum to 1 + 1, after it to 0 + 0: the profit is 2 m^2.
CROSSED_SLOTS = np.array([[3.0, 1.0], [4.0, 1.0]])
CROSSED = np.array([[4.0, 1.0], [3.0, 1.0]])


def _crossed(previous=None, answers=(-1, -1), **options):
    return _claim(
        CROSSED,
        [0, 1],
        [0, 1],
        CROSSED_SLOTS,
        (0, 1, CROSSED_SLOTS[1], answers[0]),
        (1, 0, CROSSED_SLOTS[0], answers[1]),
        previous=None if previous is None else np.array(previous),
        **options,
    )


def test_two_robots_on_crossed_slots_propose_then_swap_together():
    claims, proposals = _crossed()
    assert claims.tolist() == [0, 1]  # the first round only proposes
    assert proposals.tolist() == [1, 0]
    # next round each has proposed to the other and hears the other's proposal: both swap,
    # and a robot that swapped makes no new offer
    claims, proposals = _crossed(previous=[1, 0], answers=(0, 1))
    assert claims.tolist() == [1, 0]
    assert proposals.tolist() == [-1, -1]


def test_a_swap_needs_both_proposals():
    # robot 0 proposed to robot 1, but robot 1's last message proposed nobody
    claims, proposals = _crossed(previous=[1, -1], answers=(-1, 1))
    assert claims.tolist() == [0, 1]
    assert proposals.tolist() == [1, 0]


def test_a_swap_must_gain_more_than_swap_gain():
    _, proposals = _crossed(swap_gain=2.0)  # the profit is exactly 2 m^2: not more
    assert proposals.tolist() == [-1, -1]
    _, proposals = _crossed(swap_gain=1.99)
    assert proposals.tolist() == [1, 0]


def test_the_default_swap_gain_is_a_twentieth_of_a_square_metre():
    """Half a metre of crossing (0.5 m^2 gained) is worth a swap at the default 0.05 m^2."""
    slots = np.array([[3.0, 1.0], [3.5, 1.0]])
    positions = slots[::-1]
    _, proposals = _claim(
        positions, [0, 1], [0, 1], slots, (0, 1, slots[1], -1), (1, 0, slots[0], -1)
    )
    assert proposals.tolist() == [1, 0]


def test_robots_whose_claim_or_pattern_just_changed_do_not_swap():
    claims, proposals = _crossed(previous=[1, 0], answers=(0, 1), steady=np.array([False, False]))
    assert claims.tolist() == [0, 1] and proposals.tolist() == [-1, -1]


def test_a_neighbour_claiming_nothing_profitable_gets_no_offer():
    # each robot stands on the slot it claims: trading would only cost
    slots = np.array([[3.0, 1.0], [4.0, 1.0]])
    edges = ((0, 1, slots[1], -1), (1, 0, slots[0], -1))
    _, proposals = _claim(slots, [0, 1], [0, 1], slots, *edges)
    assert proposals.tolist() == [-1, -1]
    # robot 1 half a metre off its slot: trading would cost robot 0 1 m^2 and robot 1
    # 3.25 m^2 of squared distance, against 0.25 m^2 now
    positions = np.array([[3.0, 1.0], [4.0, 1.5]])
    _, proposals = _claim(positions, [0, 1], [0, 1], slots, *edges)
    assert proposals.tolist() == [-1, -1]


def test_a_robot_proposes_to_its_most_profitable_partner():
    """Robot 0 at (4, 2) claims s0 = (3, 1) (2 m^2). Robot 1 at s0 claims s1 = (5, 1):
    trading gains 2 + 4 - (2 + 0) = 4 m^2. Robot 2 at (3, 1.5) claims s2 = (3, 3): trading
    gains 2 + 2.25 - (2 + 0.25) = 2 m^2. Robot 0 proposes to robot 1."""
    slots = np.array([[3.0, 1.0], [5.0, 1.0], [3.0, 3.0]])
    positions = np.array([[4.0, 2.0], [3.0, 1.0], [3.0, 1.5]])
    _, proposals = _claim(positions, [0], [0], slots, (0, 1, slots[1], -1), (0, 2, slots[2], -1))
    assert proposals.tolist() == [1]
    # without robot 1, robot 2 is the best partner
    _, proposals = _claim(positions, [0], [0], slots, (0, 2, slots[2], -1))
    assert proposals.tolist() == [2]


def test_a_slot_two_neighbours_claim_is_never_swapped_into():
    """Robot 1 (the second holder) stands on s1 and claims s0; robot 2, on s0, claims s1, a
    swap worth 2 m^2. Once robot 3 claims s1 as well, s1 is contested: no offer."""
    slots = np.array([[3.0, 1.0], [4.0, 1.0], [9.0, 9.0]])
    positions = np.array([[9.0, 9.0], [4.0, 1.0], [3.0, 1.0], [4.0, 4.0]])
    edges = [(1, 2, slots[1], -1)]
    _, proposals = _claim(positions, [0, 1], [2, 0], slots, *edges)
    assert proposals.tolist() == [-1, 2]
    _, proposals = _claim(positions, [0, 1], [2, 0], slots, *edges, (1, 3, slots[1], -1))
    assert proposals.tolist() == [-1, -1]


def _three_patterns(rng, sizes):
    """Three patterns' rings of ``sizes`` slots 0.5 m apart, their centres 2 m from one
    another (they overlap), with three robots more than slots about each; every robot hears
    the robots within 3 m (their claims, a random proposal and vacancy), whichever pattern
    they hold."""
    rings, robots_at, groups = [], [], []
    for group, size in enumerate(sizes):
        radius = 0.5 * size / (2 * np.pi)
        angles = np.linspace(0, 2 * np.pi, size, endpoint=False)
        ring = [2.0 * group, 0.0] + radius * np.column_stack([np.cos(angles), np.sin(angles)])
        rings.append(ring)
        # three robots more than slots, one of them 4 m out
        around = ring[np.arange(size + 3) % size] + rng.normal(0, 0.4, (size + 3, 2))
        around[-1] += 4.0
        robots_at.append(around)
        groups.append(np.full(size + 3, group))
    positions, groups = np.vstack(robots_at), np.concatenate(groups)
    count = len(positions)
    slot = (rng.random(count) * np.array(sizes)[groups]).astype(np.int64)
    current = np.where(rng.random(count) < 0.7, slot, UNCLAIMED)
    gaps = np.linalg.norm(positions[:, None] - positions[None], axis=2)
    receivers, senders = np.nonzero((gaps < 3.0) & (gaps > 0))
    held = current[senders]
    points = np.array(
        [
            rings[groups[s]][c] if c >= 0 else [np.nan, np.nan]
            for s, c in zip(senders, held, strict=True)
        ]
    )
    vacancies = np.where(rng.random((len(senders), 1)) < 0.3, points[::-1], np.nan)
    heard = NeighbourClaims(
        receivers,
        senders,
        points,
        np.linalg.norm(positions[senders] - points, axis=1),
        positions[senders],
        np.where(rng.random(len(senders)) < 0.5, receivers, -1),
        vacancies,
        rng.integers(0, 9, len(senders)),
    )
    previous = rng.integers(-1, count, count)
    return positions, rings, groups, current, heard, previous, rng.random(count) < 0.8


def test_one_round_over_several_patterns_gives_each_what_its_own_round_gives():
    rng = np.random.default_rng(3)
    for sizes in ((12, 1, 30), (20, 7, 90)):  # a small book (a table), a large one (a tree)
        positions, rings, groups, current, heard, previous, steady = _three_patterns(rng, sizes)
        robots = np.arange(len(positions))
        book = SlotBook.of([SlotIndex.of(ring) for ring in rings])
        batch = claim_round(
            positions, robots, groups, current, book, heard, previous, steady, verify=2.0
        )
        for group, ring in enumerate(rings):
            mine = np.flatnonzero(groups == group)
            edges = np.flatnonzero(groups[heard.receivers] == group)
            own = NeighbourClaims(*(None if f is None else f[edges] for f in vars(heard).values()))
            claims, proposals = claim_slots(
                positions, mine, current[mine], ring, own, previous[mine], steady[mine], verify=2.0
            )
            vacancies, hops = vouch_vacancies(positions, mine, claims, ring, own, 2.0)
            assert batch.claims[mine].tolist() == claims.tolist()
            assert batch.proposals[mine].tolist() == proposals.tolist()
            np.testing.assert_array_equal(batch.vacancies[mine], vacancies)
            assert batch.vacancy_hops[mine].tolist() == hops.tolist()
            lost = claims < 0
            _, nearest = SlotIndex.of(ring).tree.query(positions[mine[lost]])
            assert batch.nearest[mine[lost]].tolist() == np.atleast_1d(nearest).tolist()
            assert (batch.nearest[mine[~lost]] == UNCLAIMED).all()
        assert (batch.claims >= 0).sum() > len(robots) // 2  # the case is not vacuous
        assert (batch.proposals >= 0).any() and np.isfinite(batch.vacancies).any()
        assert (batch.claims < 0).any()
