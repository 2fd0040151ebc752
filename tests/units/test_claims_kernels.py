"""The compiled claim-round kernels (``lower/claims_kernels.py``) against the array code they
replaced (``claims_arrays.py``, the module as it was): bit for bit, on random rounds laid on
a grid (so that distances tie: equally near slots, claims from as far as one's own), with
claims and vacancies missing (NaN), points between slots, claims out of range, books small
enough for the distance table and large enough for the KD-tree, and empty inputs."""

import numpy as np
import pytest

from ehgrn.lower import claims, claims_kernels
from ehgrn.lower.claims import NeighbourClaims

from . import claims_arrays

GRID = 0.25  # m between the grid points robots and slots stand on


def _slots(rng: np.random.Generator, count: int) -> np.ndarray:
    """``count`` distinct slots on a grid of 2 GRID (so that half their spacing is a grid
    step: a point can lie exactly within the tolerance of two)."""
    side = int(np.ceil(np.sqrt(4 * count)))
    cells = rng.choice(side * side, count, replace=False)
    return np.column_stack([cells % side, cells // side]) * 2 * GRID


def _scenario(rng: np.random.Generator, robots: int, sizes: list[int], hearing: int) -> dict:
    """A claim round's inputs: ``robots`` robots (about two thirds of them in the round),
    patterns of ``sizes`` slots, each robot hearing up to ``hearing`` others."""
    patterns = [_slots(rng, size) for size in sizes]
    positions = rng.integers(0, 16, (robots, 2)) * GRID
    in_round = np.flatnonzero(rng.random(robots) < 0.7)
    groups = rng.integers(0, len(sizes), len(in_round))
    table = np.array(sizes)[groups]
    current = rng.integers(-1, table + 2)
    # each sender's claim and vacancy (a slot, beside one, between two, off the pattern, none)
    claim_points = np.full((robots, 2), np.nan)
    vacancy_points = np.full((robots, 2), np.nan)
    for points in (claim_points, vacancy_points):
        for robot in range(robots):
            kind = rng.integers(5)
            slots = patterns[rng.integers(len(patterns))]
            if kind <= 1:
                points[robot] = slots[rng.integers(len(slots))]
            elif kind == 2:
                points[robot] = slots[rng.integers(len(slots))] + rng.integers(-1, 2, 2) * GRID
            elif kind == 3:
                points[robot] = rng.integers(0, 16, 2) * GRID
    receivers, senders = [], []
    for receiver in range(robots):
        others = np.delete(np.arange(robots), receiver)
        heard = rng.choice(others, min(len(others), rng.integers(hearing + 1)), replace=False)
        receivers += [receiver] * len(heard)
        senders += sorted(heard.tolist())
    receivers, senders = np.array(receivers, dtype=np.int64), np.array(senders, dtype=np.int64)
    points = claim_points[senders]
    vacancies = vacancy_points[senders]
    stale = rng.random(len(senders)) < 0.1  # an older message: another point
    points[stale] = rng.integers(0, 16, (int(stale.sum()), 2)) * GRID
    distances = np.sqrt(np.sum((positions[senders] - points) ** 2, axis=1))
    distances[~np.isfinite(distances)] = np.inf
    proposals = np.where(rng.random(len(senders)) < 0.5, receivers, rng.integers(-1, robots))
    previous = rng.integers(-1, robots, len(in_round))
    heard_ids = [senders[receivers == robot] for robot in in_round]
    for row, ids in enumerate(heard_ids):
        if len(ids) and rng.random() < 0.6:
            previous[row] = rng.choice(ids)
    return {
        "positions": positions,
        "robots": in_round,
        "groups": groups,
        "current": current,
        "patterns": patterns,
        "heard": dict(
            receivers=receivers,
            senders=senders,
            points=points,
            distances=distances,
            positions=positions[senders],
            proposals=proposals,
            vacancies=vacancies,
            vacancy_hops=rng.integers(0, claims.VACANCY_HOPS + 2, len(senders)),
        ),
        "previous": previous,
        "steady": rng.random(len(in_round)) < 0.7,
        "verify": float(rng.choice([0.5, 1.0, 2.0, np.inf])),
    }


def _round(module, case: dict, vouching: bool = True):
    book = module.SlotBook.of([module.SlotIndex.of(slots) for slots in case["patterns"]])
    heard = dict(case["heard"])
    if not vouching:
        heard["vacancies"] = heard["vacancy_hops"] = None
    return module.claim_round(
        case["positions"],
        case["robots"],
        case["groups"],
        case["current"],
        book,
        module.NeighbourClaims(**heard),
        case["previous"],
        case["steady"],
        case["verify"],
    )


def _same(one, other) -> None:
    for name in ("claims", "proposals", "vacancies", "vacancy_hops", "nearest"):
        old, new = getattr(one, name), getattr(other, name)
        assert old.dtype == new.dtype, name
        np.testing.assert_array_equal(old, new, err_msg=name, strict=True)


@pytest.mark.parametrize(
    ("robots", "sizes", "hearing"),
    [
        (12, [6], 4),
        (20, [20, 20], 8),
        (30, [1, 5, 12], 10),
        (40, [18, 3, 25, 40], 6),
        (30, [70], 8),  # beyond DENSE_WIDTH: the KD-tree path
        (30, [70, 10], 8),
    ],
)
def test_a_claim_round_is_the_array_codes_bit_for_bit(robots, sizes, hearing):
    rng = np.random.default_rng(robots * 1000 + sum(sizes))
    for _ in range(40):
        case = _scenario(rng, robots, sizes, hearing)
        _same(_round(claims_arrays, case), _round(claims, case))
        _same(_round(claims_arrays, case, False), _round(claims, case, False))


def test_claim_slots_and_vouch_vacancies_are_the_array_codes():
    rng = np.random.default_rng(7)
    for _ in range(30):
        case = _scenario(rng, 16, [9], 6)
        robots, slots = case["robots"], case["patterns"][0]
        arguments = (case["positions"], robots, case["current"], slots)
        old = claims_arrays.claim_slots(
            *arguments, claims_arrays.NeighbourClaims(**case["heard"]), verify=case["verify"]
        )
        new = claims.claim_slots(
            *arguments, NeighbourClaims(**case["heard"]), verify=case["verify"]
        )
        for a, b in zip(old, new, strict=True):
            np.testing.assert_array_equal(a, b, strict=True)
        vouched = [
            module.vouch_vacancies(
                case["positions"],
                robots,
                old[0],
                slots,
                module.NeighbourClaims(**case["heard"]),
                case["verify"],
            )
            for module in (claims_arrays, claims)
        ]
        for a, b in zip(*vouched, strict=True):
            np.testing.assert_array_equal(a, b, strict=True)


def test_a_round_without_anything_heard_or_without_robots():
    rng = np.random.default_rng(3)
    case = _scenario(rng, 10, [5, 4], 3)
    none = np.zeros(0, dtype=np.int64)
    case["heard"] = dict(
        receivers=none,
        senders=none,
        points=np.zeros((0, 2)),
        distances=np.zeros(0),
        positions=np.zeros((0, 2)),
        proposals=none,
        vacancies=np.zeros((0, 2)),
        vacancy_hops=none,
    )
    _same(_round(claims_arrays, case), _round(claims, case))
    _same(_round(claims_arrays, case, False), _round(claims, case, False))
    for name in ("robots", "groups", "current", "previous"):
        case[name] = none
    case["steady"] = np.zeros(0, dtype=bool)
    _same(_round(claims_arrays, case), _round(claims, case))


def test_the_distance_table_sorts_as_numpy_does_with_ties_and_nans():
    rng = np.random.default_rng(5)
    patterns = [_slots(rng, 9), _slots(rng, 4), _slots(rng, 1)]
    book = claims.SlotBook.of([claims.SlotIndex.of(slots) for slots in patterns])
    mine = rng.integers(0, 10, (50, 2)) * GRID
    mine[::7, 0] = np.nan
    mine[3::11] = np.inf
    groups = rng.integers(0, 3, 50)
    with np.errstate(invalid="ignore"):  # inf - inf, as the array code met it
        old = claims_arrays._Nearby(book, mine, groups).table
    new = claims_kernels.nearest_table(mine, book.padded, groups)
    for a, b in zip(old, new, strict=True):
        np.testing.assert_array_equal(a, b, strict=True)
    empty = claims_kernels.nearest_table(np.zeros((0, 2)), book.padded, groups[:0])
    assert [part.shape for part in empty] == [(0, book.width), (0, book.width)]


def test_matching_points_to_slots_is_the_trees_even_between_two_slots():
    rng = np.random.default_rng(11)
    tied = 0
    for _ in range(100):
        patterns = [_slots(rng, int(rng.integers(1, 30))) for _ in range(int(rng.integers(1, 4)))]
        book = claims.SlotBook.of([claims.SlotIndex.of(slots) for slots in patterns])
        points = rng.integers(0, 40, (100, 2)) * GRID / 2
        groups = rng.integers(0, len(patterns), 100)
        found, slot = book.match(points, groups)
        expected = np.full(len(points), -1, dtype=np.int64)
        expected[found] = slot
        matched = claims_kernels.match_padded(
            book.padded, book.sizes, book.tolerances, points, groups
        )
        tied += int(np.count_nonzero(matched == claims_kernels.TIED))
        np.testing.assert_array_equal(claims._match(book, points, groups), expected, strict=True)
        assert len(claims._match(book, points[:0], groups[:0])) == 0
    assert tied > 0  # the grid put points exactly between two slots


def test_a_swap_is_the_array_codes_on_mutual_proposals():
    """Every robot settled and proposing to each neighbour: agreed swaps and ties in
    profit (grid positions) decide."""
    rng = np.random.default_rng(13)
    for _ in range(30):
        case = _scenario(rng, 14, [12], 13)
        case["steady"][:] = True
        case["current"] = rng.integers(0, 12, len(case["robots"]))
        case["heard"]["proposals"] = case["heard"]["receivers"].copy()
        case["verify"] = np.inf
        _same(_round(claims_arrays, case), _round(claims, case))


def test_the_controllers_round_inputs_and_state_are_the_array_codes():
    """``claim_holders`` and ``keep_claims`` against ``SwarmController._claim_all``'s array
    code: copies not in the book, robots not holding, claims kept and lost."""
    rng = np.random.default_rng(17)
    for count in (0, 1, 9, 40):
        for _ in range(20):
            pattern_of = rng.integers(-1, 6, count)
            holding = (pattern_of >= 0) & (rng.random(count) < 0.8)
            ids = np.unique(rng.integers(0, 6, int(rng.integers(1, 5))))
            claim = rng.integers(-1, 5, count)
            swap_with = rng.integers(-1, count + 1, count)
            pattern_before = np.where(rng.random(count) < 0.8, pattern_of, rng.integers(0, 6))
            claim_before = np.where(rng.random(count) < 0.8, claim, rng.integers(-1, 5))
            # the array code
            robots = np.flatnonzero(holding)
            held = pattern_of[robots]
            groups = np.minimum(np.searchsorted(ids, held), len(ids) - 1)
            member = ids[groups] == held
            robots, groups, held = robots[member], groups[member], held[member]
            steady = (pattern_before[robots] == held) & (claim_before[robots] == claim[robots])
            expected = (robots, groups, claim[robots], swap_with[robots], steady)
            got = claims_kernels.claim_holders(
                holding, pattern_of, ids, pattern_before, claim_before, claim, swap_with
            )
            for a, b in zip(expected, got, strict=True):
                np.testing.assert_array_equal(a, b, strict=True)

            book = claims.SlotBook.of(
                [claims.SlotIndex.of(_slots(rng, int(rng.integers(1, 8)))) for _ in ids]
            )
            sizes = book.sizes[groups]
            result = claims.ClaimRound(
                np.where(rng.random(len(robots)) < 0.7, rng.integers(0, sizes), -1),
                rng.integers(-1, count + 1, len(robots)),
                np.where(rng.random((len(robots), 1)) < 0.5, rng.random((len(robots), 2)), np.nan),
                rng.integers(0, 9, len(robots)),
                rng.integers(0, sizes),
            )
            positions = rng.integers(0, 16, (count, 2)) * GRID
            state = [
                claim.copy(),
                swap_with.copy(),
                np.full((count, 2), np.nan),
                np.zeros(count, dtype=np.int64),
                np.full((count, 2), np.nan),
                np.full(count, np.inf),
            ]
            expected = [part.copy() for part in state]
            (
                new_claim,
                new_swap,
                vacancy,
                vacancy_hops,
                steering_to,
                claim_distance,
            ) = expected
            new_claim[robots], new_swap[robots] = result.claims, result.proposals
            vacancy[robots], vacancy_hops[robots] = result.vacancies, result.vacancy_hops
            given = result.claims >= 0
            steering_to[robots[given]] = book.point(groups[given], result.claims[given])
            lost = ~given
            steering_to[robots[lost]] = book.point(groups[lost], result.nearest[lost])
            claim_distance[robots] = np.linalg.norm(
                positions[robots] - book.point(groups, np.maximum(result.claims, 0)), axis=1
            )
            claims_kernels.keep_claims(
                robots,
                groups,
                book.slots,
                book.starts,
                positions,
                result.claims,
                result.proposals,
                result.vacancies,
                result.vacancy_hops,
                result.nearest,
                *state,
            )
            for a, b in zip(expected, state, strict=True):
                np.testing.assert_array_equal(a, b, strict=True)


def test_claimed_points_are_the_array_codes():
    """``claimed_points`` against ``SwarmController._claimed_points``' array code: robots
    without a copy or a claim, claims past their copy's end, copies without slots."""
    rng = np.random.default_rng(19)
    for count in (0, 1, 12, 50):
        for _ in range(20):
            ids = np.unique(rng.integers(0, 9, int(rng.integers(1, 5))))
            copies = [_slots(rng, int(rng.integers(0, 7))) for _ in ids]
            sizes = np.array([len(slots) for slots in copies], dtype=np.int64)
            starts = np.cumsum(sizes) - sizes
            table = np.vstack([*copies, np.zeros((0, 2))])
            pattern_of = np.where(rng.random(count) < 0.8, rng.choice(ids, count), -1)
            claim = rng.integers(-1, 9, count)
            robots = rng.permutation(count)[: int(rng.integers(0, count + 1))]
            # the array code
            expected = np.full((len(robots), 2), np.nan)
            held, claimed = pattern_of[robots], claim[robots]
            rows = np.flatnonzero((held >= 0) & (claimed >= 0))
            where = np.searchsorted(ids, held[rows])
            size = sizes[where]
            given = size > 0
            rows, where, size = rows[given], where[given], size[given]
            expected[rows] = table[starts[where] + np.minimum(claimed[rows], size - 1)]
            got = claims_kernels.claimed_points(
                robots, pattern_of, claim, ids, starts, sizes, table
            )
            np.testing.assert_array_equal(got, expected, strict=True)


@pytest.mark.parametrize("seed", range(8))
def test_held_copies_are_the_distinct_copies_held_ascending(seed):
    rng = np.random.default_rng(seed)
    robots = int(rng.integers(0, 60))
    pattern_of = rng.integers(-1, 6, robots) * int(rng.integers(1, 1000))
    holding = (pattern_of >= 0) & (rng.random(robots) < 0.8)
    held = claims_kernels.held_copies(holding, pattern_of)
    assert held.dtype == np.int64
    assert np.array_equal(held, np.unique(pattern_of[holding]))


def test_held_copies_of_nobody_holding_are_none():
    pattern_of = np.array([3, 1, 3], dtype=np.int64)
    assert len(claims_kernels.held_copies(np.zeros(3, dtype=bool), pattern_of)) == 0
    assert claims_kernels.held_copies(np.ones(3, dtype=bool), pattern_of).tolist() == [1, 3]


@pytest.mark.parametrize("seed", range(4))
def test_a_key_sets_count_is_how_often_the_key_is_in_it(seed):
    """``_count`` on a sorted key set with long runs of equal keys (a slot many neighbours
    claim) and on the same set counted by key (``dense``), for keys in, between and beyond."""
    rng = np.random.default_rng(seed)
    keys = np.sort(np.repeat(rng.choice(60, 12, replace=False), rng.integers(1, 40, 12)))
    counts = claims_kernels._key_set(keys, 64, True)
    for value in range(64):
        expected = int(np.count_nonzero(keys == value))
        assert claims_kernels._count(keys, value, False) == expected
        assert claims_kernels._count(counts, value, True) == expected
    assert claims_kernels._count(keys[:0], 5, False) == 0
