"""Decentralised slot claims: Eq. 20's nearest slot, with conflicts settled between neighbours.

Each robot claims one slot of the pattern copy it holds and broadcasts the claimed slot's
position and its distance to it. A robot may hold a slot unless a neighbour it heard
(within its message memory) claims the same slot from nearer (ties: the smaller id keeps
it). A robot whose claim is disputed from nearer (or that has none) takes its nearest slot
that no neighbour claims, or if every slot is claimed, its nearest that nobody nearer
claims: its "next best". A claim nobody disputes is kept; it improves only by a mutual swap
with a neighbour (the 2-opt step of the central minimum-squared-distance solve). No
central solve: each robot looks at its own K nearest slots (a KD-tree query) and the claims
of its neighbours, so a round costs O(N log S) for N robots and S slots with bounded
neighbourhoods. Claims are compared by slot position, so neighbours holding different
versions of a pattern still see each other's claims.

A slot that no heard neighbour claims is free only as far as the robot can know it: within
``verify`` of the robot (the radio's range less r_n: whoever sits within r_n of such a slot
is within range, so heard), or when a neighbour vouches for it. Each robot vouches for one
vacancy a round (``vouch_vacancies``): its nearest slot within ``verify`` that nobody it
hears claims, else the nearest vacancy a neighbour vouched for, one hop further (at most
``VACANCY_HOPS``), so vacancies travel hop by hop. A robot with nothing free it knows of
and nothing to dispute stays unclaimed, as the central solve leaves a surplus robot
unassigned.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from ehgrn.lower.messages import run_starts

UNCLAIMED = -1


@dataclass(frozen=True)
class NeighbourClaims:
    """Claims heard: robot ``receivers[k]`` heard ``senders[k]`` claim the slot at
    ``points[k]`` (m) from ``distances[k]`` (m) away."""

    receivers: NDArray[np.int64]
    senders: NDArray[np.int64]
    points: NDArray  # (E, 2)
    distances: NDArray  # (E,)
    positions: NDArray  # (E, 2), the sender's position estimate
    proposals: NDArray[np.int64]  # (E,), whom the sender proposed to swap with (-1: nobody)
    vacancies: NDArray | None = None  # (E, 2), the slot the sender vouches is free (NaN: none)
    vacancy_hops: NDArray[np.int64] | None = None  # (E,), hops from whoever checked it

    def subset(self, rows: NDArray[np.int64]) -> NeighbourClaims:
        """The claims heard on edges ``rows`` only, in that order."""
        return NeighbourClaims(
            self.receivers[rows],
            self.senders[rows],
            self.points[rows],
            self.distances[rows],
            self.positions[rows],
            self.proposals[rows],
            None if self.vacancies is None else self.vacancies[rows],
            None if self.vacancy_hops is None else self.vacancy_hops[rows],
        )


@dataclass(frozen=True)
class SlotIndex:
    """A pattern's slots (S, 2) m with their KD-tree and claim tolerance (m), built once per
    pattern copy rather than once per round."""

    slots: NDArray
    tree: cKDTree
    tolerance: float  # a claim this near a slot is a claim on it

    @classmethod
    def of(cls, slots: NDArray) -> SlotIndex:
        tree = cKDTree(slots)
        return cls(slots, tree, 0.5 * _spacing(slots, tree))


def claim_slots(
    positions: NDArray,
    robots: NDArray[np.int64],
    current: NDArray[np.int64],
    slots: NDArray,
    heard: NeighbourClaims,
    previous: NDArray[np.int64] | None = None,
    steady: NDArray[np.bool_] | None = None,
    candidates: int = 12,
    swap_gain: float = 0.05,
    index: SlotIndex | None = None,
    verify: float = np.inf,
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """One claim round for the robots ``robots`` that hold the pattern with ``slots`` (S, 2).

    ``positions`` (N, 2) are the robots' own estimates; ``current`` their claimed slot
    index in this pattern (``UNCLAIMED``: none); ``previous`` whom each proposed to swap
    with in its last message (robot ids, -1: nobody); ``steady`` which robots held the same
    pattern copy and claim through the last round (only they may swap). Returns the new claim
    of each robot in ``robots``, and whom each proposes to swap with.

    Swaps are the decentralised 2-opt step of the central minimum-squared-distance solve: a
    robot that kept its claim proposes to the neighbour whose claim it would trade most
    profitably (the two robots' total squared distance falls by more than ``swap_gain``
    m^2); when both last messages proposed the same pair, both swap in the same round (each
    sees both proposals). ``index``: the same ``slots`` with their tree, if already built.
    ``verify`` (m): how near a robot a slot nobody claims must be to count as free without a
    neighbour vouching for it (module docstring); a claim farther than that is kept only
    while a neighbour vouches for its slot; a robot with no slot to take is ``UNCLAIMED``.
    """
    count = len(slots)
    if count == 0 or len(robots) == 0:
        none = np.full(len(robots), UNCLAIMED, dtype=np.int64)
        return none, none.copy()
    index = index or SlotIndex.of(slots)
    tree, tolerance = index.tree, index.tolerance
    local = np.full(len(positions), -1, dtype=np.int64)
    local[robots] = np.arange(len(robots))
    mine = positions[robots]
    vouched_keys = _vouched(heard, local, tree, tolerance)
    told = heard
    heard = _on_slots(heard, local, tree, tolerance)
    blocked_keys, claimed_keys = _blocked(positions, local, slots, heard)
    held = (current >= 0) & (current < count)
    held_slot = np.where(held, current, 0)
    held_keys = np.arange(len(robots)) * count + held_slot
    keep = held & ~_contains(blocked_keys, held_keys)
    # a claim beyond what the robot can check holds only while a neighbour vouches for it
    far = np.linalg.norm(mine - slots[held_slot], axis=1) > verify
    keep &= ~far | _contains(vouched_keys, held_keys)
    claims = np.where(keep, held_slot, UNCLAIMED).astype(np.int64)
    moving = ~keep  # only a robot whose claim is disputed (or that has none) looks again
    if moving.any():
        known = _Known(np.sort(claimed_keys), np.sort(blocked_keys), np.sort(vouched_keys), verify)
        claims[moving] = _next_claims(
            mine, np.flatnonzero(moving), tree, known, min(count, candidates)
        )
        ahead = _searchers_ahead(claims, mine, moving, local, slots, told, heard)
        _spread_rivals(claims, mine, moving & held, held_keys, tree, known, 4 * candidates, ahead)
    if previous is None:
        previous = np.full(len(robots), UNPROPOSED, dtype=np.int64)
    if steady is not None:
        keep = keep & steady
    keys, seen = np.unique(claimed_keys, return_counts=True)
    contested = keys[seen > 1]  # two neighbours claim it: never swap into it
    return _swap(
        positions, robots, local, claims, keep, previous, slots, heard, swap_gain, contested
    )


UNPROPOSED = -1


@dataclass(frozen=True)
class _Known:
    """What a claim round knows, as sorted keys (local robot * S + slot): slots a heard
    neighbour claims, claims from nearer, vacancies vouched for; and ``verify`` (m)."""

    claimed: NDArray[np.int64]
    blocked: NDArray[np.int64]
    vouched: NDArray[np.int64]
    verify: float

    def free(self, keys: NDArray[np.int64], distance: NDArray) -> NDArray[np.bool_]:
        """Nobody heard claims it, and it is near enough to know or vouched for."""
        known = (distance <= self.verify) | _contains(self.vouched, keys, ordered=True)
        return known & ~_contains(self.claimed, keys, ordered=True)

    def disputable(self, keys: NDArray[np.int64], distance: NDArray) -> NDArray[np.bool_]:
        """A heard neighbour claims it, and none from nearer."""
        claimed = _contains(self.claimed, keys, ordered=True)
        return claimed & ~_contains(self.blocked, keys, ordered=True)


def _searchers_ahead(
    claims: NDArray[np.int64],
    mine: NDArray,
    moving: NDArray[np.bool_],
    local: NDArray[np.int64],
    slots: NDArray,
    told: NeighbourClaims,
    heard: _SlotClaims,
) -> NDArray[np.int64]:
    """For each robot that just chose a slot: how many heard neighbours that are looking
    for one too (unclaimed, or claiming a slot a heard robot claims from nearer) are nearer
    to it: they would take it first."""
    ahead = np.zeros(len(claims), dtype=np.int64)
    if len(heard.receivers):
        group = local[heard.receivers] * len(slots) + heard.slots
        nearest = np.full(len(claims) * len(slots), np.inf)
        np.minimum.at(nearest, group, heard.distances)
        losing = heard.distances > nearest[group]
        receivers, positions = heard.receivers[losing], heard.positions[losing]
    else:
        receivers, positions = heard.receivers, heard.positions
    unclaimed = (local[told.receivers] >= 0) & ~np.all(np.isfinite(told.points), axis=1)
    receivers = np.concatenate([receivers, told.receivers[unclaimed]])
    positions = np.vstack([positions, told.positions[unclaimed]])
    row = local[receivers]
    chose = moving[row] & (claims[row] >= 0)
    row, positions = row[chose], positions[chose]
    target = slots[claims[row]]
    nearer = np.linalg.norm(positions - target, axis=1) < np.linalg.norm(mine[row] - target, axis=1)
    np.add.at(ahead, row[nearer], 1)
    return ahead


def _spread_rivals(
    claims: NDArray[np.int64],
    mine: NDArray,
    lost: NDArray[np.bool_],
    held_keys: NDArray[np.int64],
    tree: cKDTree,
    known: _Known,
    k: int,
    ahead: NDArray[np.int64],
) -> None:
    """Robots looking for a slot at once take their next best in order of distance: a
    robot with r heard rivals nearer to the slot it lost, or r - 1 heard searchers nearer
    to the slot it chose (``ahead``), takes its r-th nearest free slot (among its ``k``
    nearest), not the nearest, which every rival would take too. Without it a herd jumps
    as one to the next free slot, loses it again one radio round trip later, and so on:
    under a latency of two control periods 45 of 97 robots were seen claiming one slot
    (family-2026-085, docs/model.md, "Herds"). With one rival and nobody ahead this is the
    nearest free slot, as before. Changes ``claims`` in place."""
    rivals = np.zeros(len(claims), dtype=np.int64)
    rows = np.flatnonzero(lost)
    at = np.searchsorted(known.blocked, held_keys[rows], side="left")
    rivals[rows] = np.searchsorted(known.blocked, held_keys[rows], side="right") - at
    rivals = np.maximum(rivals, np.where(claims >= 0, ahead + 1, 0))
    herd = np.flatnonzero(rivals > 1)
    if len(herd) == 0:
        return
    k = min(tree.n, k)
    distance, slot = tree.query(mine[herd], k=k)
    distance, slot = distance.reshape(len(herd), k), slot.reshape(len(herd), k)
    free = known.free(herd[:, None] * tree.n + slot, distance)
    seen = np.cumsum(free, axis=1)
    wanted = np.minimum(rivals[herd], seen[:, -1])  # the r-th free, else the farthest found
    pick = np.argmax(seen >= wanted[:, None], axis=1)
    found = wanted > 0
    claims[herd[found]] = slot[found, pick[found]]


def _next_claims(
    mine: NDArray, rows: NDArray[np.int64], tree: cKDTree, known: _Known, k: int
) -> NDArray[np.int64]:
    """For the robots ``rows`` (of ``mine``): the nearest free slot (searching the ``k``
    then ``4 k`` nearest, then any vacancy vouched for), else the nearest to dispute, else
    ``UNCLAIMED``."""
    best, distance = _nearest_allowed(mine, rows, tree, k, known.free)
    count = tree.n
    owner, slot = np.divmod(known.vouched, count)
    local = np.full(len(mine), -1, dtype=np.int64)
    local[rows] = np.arange(len(rows))
    usable = (local[owner] >= 0) & ~_contains(known.claimed, known.vouched, ordered=True)
    if usable.any():
        owner, slot = local[owner[usable]], slot[usable]
        gap = np.linalg.norm(mine[rows[owner]] - tree.data[slot], axis=1)
        order = np.lexsort((gap, owner))
        first = order[run_starts(owner[order])]
        nearer = gap[first] < distance[owner[first]]
        best[owner[first][nearer]] = slot[first][nearer]
    taken = best < 0  # nothing free it knows of: dispute one claimed from farther
    if taken.any():
        best[taken], _ = _nearest_allowed(mine, rows[taken], tree, k, known.disputable)
    return best


def _nearest_allowed(
    mine: NDArray, rows: NDArray[np.int64], tree: cKDTree, k: int, allowed
) -> tuple[NDArray[np.int64], NDArray]:
    """Each robot of ``rows``' nearest slot that ``allowed(keys, distances)`` admits among
    its ``k`` nearest, then its ``4 k`` nearest (a bounded search: O(k) per robot); -1 and
    inf where none is."""
    best, distance = _first_allowed(mine, rows, tree, k, allowed)
    crowded = best < 0
    wider = min(tree.n, 4 * k)
    if crowded.any() and wider > k:
        best[crowded], distance[crowded] = _first_allowed(mine, rows[crowded], tree, wider, allowed)
    return best, distance


def _first_allowed(
    mine: NDArray, rows: NDArray[np.int64], tree: cKDTree, k: int, allowed
) -> tuple[NDArray[np.int64], NDArray]:
    distance, slot = tree.query(mine[rows], k=k)
    distance, slot = distance.reshape(len(rows), k), slot.reshape(len(rows), k)
    ok = allowed(rows[:, None] * tree.n + slot, distance)
    first = np.argmax(ok, axis=1)
    at = np.arange(len(rows))
    found = ok[at, first]
    return np.where(found, slot[at, first], -1), np.where(found, distance[at, first], np.inf)


def _vouched(
    heard: NeighbourClaims, local: NDArray[np.int64], tree: cKDTree, tolerance: float
) -> NDArray[np.int64]:
    """Keys (local robot * S + slot) of the slots neighbours vouched to this pattern's
    holders as free."""
    if heard.vacancies is None:
        return np.zeros(0, dtype=np.int64)
    told = (local[heard.receivers] >= 0) & np.all(np.isfinite(heard.vacancies), axis=1)
    gap, slot = tree.query(
        heard.vacancies[told], distance_upper_bound=np.nextafter(tolerance, np.inf)
    )
    same = gap <= tolerance
    return local[heard.receivers[told][same]] * tree.n + np.asarray(slot, dtype=np.int64)[same]


#: Hops a vacancy travels from the robot that checked it (then it is dropped: a vacancy that
#: was filled meanwhile cannot circulate for longer).
VACANCY_HOPS = 8


def vouch_vacancies(
    positions: NDArray,
    robots: NDArray[np.int64],
    claims: NDArray[np.int64],
    slots: NDArray,
    heard: NeighbourClaims,
    verify: float,
    index: SlotIndex | None = None,
    candidates: int = 12,
) -> tuple[NDArray, NDArray[np.int64]]:
    """The vacancy each of ``robots`` vouches for after its claim round (``claims``): its
    nearest slot within ``verify`` (m) that neither it nor any neighbour it heard claims
    from within ``verify`` (0 hops), else the nearest vacancy a neighbour vouched for that
    it hears nobody claim so and that travelled fewer than ``VACANCY_HOPS`` hops (one hop
    more). Returns the vacancies' positions (NaN: none) and hops."""
    points = np.full((len(robots), 2), np.nan)
    hops = np.zeros(len(robots), dtype=np.int64)
    count = len(slots)
    if count == 0 or len(robots) == 0:
        return points, hops
    index = index or SlotIndex.of(slots)
    tree = index.tree
    local = np.full(len(positions), -1, dtype=np.int64)
    local[robots] = np.arange(len(robots))
    on = _on_slots(heard, local, tree, index.tolerance)
    own = np.flatnonzero(claims >= 0)
    # a claim from farther than ``verify`` is a robot on its way, which the vacancy may yet
    # suit better: only claims from robots that can check the slot hide it
    near = on.distances <= verify
    claimed = np.sort(
        np.concatenate(
            [local[on.receivers[near]] * count + on.slots[near], own * count + claims[own]]
        )
    )
    known = _Known(claimed, claimed, np.zeros(0, dtype=np.int64), verify)
    rows = np.arange(len(robots))
    best, _ = _nearest_allowed(positions[robots], rows, tree, min(count, candidates), known.free)
    found = best >= 0
    points[found] = slots[best[found]]
    if heard.vacancies is not None and heard.vacancy_hops is not None:
        told = (local[heard.receivers] >= 0) & np.all(np.isfinite(heard.vacancies), axis=1)
        told &= heard.vacancy_hops + 1 < VACANCY_HOPS
        edges = np.flatnonzero(told)
        gap, slot = tree.query(
            heard.vacancies[edges], distance_upper_bound=np.nextafter(index.tolerance, np.inf)
        )
        same = gap <= index.tolerance
        edges, slot = edges[same], np.asarray(slot, dtype=np.int64)[same]
        owner = local[heard.receivers[edges]]
        relay = ~found[owner] & ~_contains(claimed, owner * count + slot, ordered=True)
        edges, slot, owner = edges[relay], slot[relay], owner[relay]
        if len(owner):
            gap = np.linalg.norm(positions[robots[owner]] - slots[slot], axis=1)
            order = np.lexsort((gap, owner))
            first = order[run_starts(owner[order])]
            points[owner[first]] = slots[slot[first]]
            hops[owner[first]] = heard.vacancy_hops[edges[first]] + 1
    return points, hops


@dataclass(frozen=True)
class _SlotClaims:
    """The claims heard by this pattern's holders that fall on one of its slots: edge k's
    receiver ``receivers[k]`` heard ``senders[k]`` claim slot ``slots[k]``."""

    receivers: NDArray[np.int64]
    senders: NDArray[np.int64]
    slots: NDArray[np.int64]
    distances: NDArray
    positions: NDArray
    proposals: NDArray[np.int64]


def _on_slots(
    heard: NeighbourClaims, local: NDArray[np.int64], tree: cKDTree, tolerance: float
) -> _SlotClaims:
    """The heard claims of this pattern's holders on its slots (one tree query for all)."""
    claimed = (local[heard.receivers] >= 0) & np.all(np.isfinite(heard.points), axis=1)
    # the bound only prunes the search: a slot within the tolerance is found either way
    bound = np.nextafter(tolerance, np.inf)
    gap, slot = tree.query(heard.points[claimed], distance_upper_bound=bound)
    same = gap <= tolerance
    rows = np.flatnonzero(claimed)[same]
    return _SlotClaims(
        heard.receivers[rows],
        heard.senders[rows],
        np.asarray(slot, dtype=np.int64)[same],
        heard.distances[rows],
        heard.positions[rows],
        heard.proposals[rows],
    )


def _swap(
    positions: NDArray,
    robots: NDArray[np.int64],
    local: NDArray[np.int64],
    claims: NDArray[np.int64],
    settled: NDArray[np.bool_],
    previous: NDArray[np.int64],
    slots: NDArray,
    heard: _SlotClaims,
    gain: float,
    contested: NDArray[np.int64],
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    proposals = np.full(len(robots), UNPROPOSED, dtype=np.int64)
    if len(heard.receivers) == 0 or len(slots) < 2:
        return claims, proposals
    row = local[heard.receivers]
    keep = np.flatnonzero(settled[row])
    receivers, senders, row = heard.receivers[keep], heard.senders[keep], row[keep]
    theirs, others, answers = heard.slots[keep], heard.positions[keep], heard.proposals[keep]
    ours = claims[row]
    here = positions[receivers]
    before = _square(here - slots[ours]) + _square(others - slots[theirs])
    after = _square(here - slots[theirs]) + _square(others - slots[ours])
    profit = before - after
    worth = (profit > gain) & (theirs != ours)
    worth &= ~_contains(contested, row * len(slots) + theirs)
    if not worth.any():
        return claims, proposals
    row, senders, theirs, profit, answers, receivers = (
        row[worth],
        senders[worth],
        theirs[worth],
        profit[worth],
        answers[worth],
        receivers[worth],
    )
    agreed = (answers == receivers) & (previous[row] == senders)
    claims = claims.copy()
    claims[row[agreed]] = theirs[agreed]
    swapped = np.zeros(len(claims), dtype=bool)
    swapped[row[agreed]] = True
    open_offer = ~swapped[row]
    row, senders, profit = row[open_offer], senders[open_offer], profit[open_offer]
    order = np.lexsort((senders, -profit, row))
    first = run_starts(row[order])
    proposals[row[order[first]]] = senders[order[first]]
    return claims, proposals


def _square(offsets: NDArray) -> NDArray:
    return np.einsum("ij,ij->i", offsets, offsets)


def _blocked(
    positions: NDArray, local: NDArray[np.int64], slots: NDArray, heard: _SlotClaims
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Keys (local robot * S + slot) of the slots a nearer neighbour claims, and of the
    slots any neighbour claims."""
    receivers, slot = heard.receivers, heard.slots
    theirs, senders = heard.distances, heard.senders
    ours = np.linalg.norm(positions[receivers] - slots[slot], axis=1)
    nearer = (theirs < ours) | ((theirs == ours) & (senders < receivers))
    keys = local[receivers] * len(slots) + slot
    return keys[nearer], keys


def _contains(
    keys: NDArray[np.int64], values: NDArray[np.int64], ordered: bool = False
) -> NDArray[np.bool_]:
    """Whether each of ``values`` is one of ``keys`` (``np.isin``, by a binary search;
    ``ordered``: ``keys`` are sorted already)."""
    if len(keys) == 0:
        return np.zeros(np.shape(values), dtype=bool)
    if not ordered:
        keys = np.sort(keys)
    at = np.minimum(np.searchsorted(keys, values), len(keys) - 1)
    return keys[at] == values


def _spacing(slots: NDArray, tree: cKDTree) -> float:
    """Smallest distance (m) between two slots (inf for a single slot)."""
    if len(slots) < 2:
        return np.inf
    gaps, _ = tree.query(slots, k=2)
    return float(gaps[:, 1].min())
