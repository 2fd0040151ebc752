"""The slot-claim rounds as array code, as ``ehgrn/lower/claims.py`` computed them before
its chains of small array operations became the kernels of ``claims_kernels.py`` (commit
3c834c4): the reference that ``test_claims_kernels.py`` holds the kernels to, bit for bit."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ehgrn.lower.claims import (  # unchanged by the kernels: shared, not copied
    UNCLAIMED,
    UNPROPOSED,
    VACANCY_HOPS,
    ClaimRound,
    NeighbourClaims,
    SlotBook,
    SlotIndex,
    _rows,
    _SlotClaims,
    _where,
)
from ehgrn.lower.messages import run_starts


class _Nearby:
    """The slots of each robot's pattern, nearest first, for the robots of one round at
    ``mine`` (R, 2) m holding patterns ``groups`` of ``book``. Small books sort a table of
    every distance once, computed as the KD-tree computes it (the root of dx^2 + dy^2, so
    the same bits); large ones query the tree each time."""

    def __init__(self, book: SlotBook, mine: NDArray, groups: NDArray[np.int64]) -> None:
        self.book, self.mine, self.groups = book, mine, groups
        self.table: tuple[NDArray, NDArray[np.int64]] | None = None
        if book.padded is not None and len(mine):
            offsets = mine[:, None, :] - book.padded[groups]  # (R, width, 2), -inf past the end
            distance = np.sqrt(offsets[..., 0] ** 2 + offsets[..., 1] ** 2)
            order = np.argsort(distance, axis=1, kind="stable")
            self.table = distance[np.arange(len(mine))[:, None], order], order

    def nearest(
        self, rows: NDArray[np.int64], k: NDArray[np.int64]
    ) -> tuple[NDArray, NDArray[np.int64], NDArray[np.bool_]]:
        """``SlotBook.nearest`` for the robots ``rows``."""
        if self.table is None:
            return self.book.nearest(self.mine[rows], self.groups[rows], k)
        width = int(k.max(initial=1))
        distance, slot = self.table[0][rows, :width], self.table[1][rows, :width]
        return distance, slot, np.arange(width) < k[:, None]


def claim_round(
    positions: NDArray,
    robots: NDArray[np.int64],
    groups: NDArray[np.int64],
    current: NDArray[np.int64],
    book: SlotBook,
    heard: NeighbourClaims,
    previous: NDArray[np.int64],
    steady: NDArray[np.bool_],
    verify: float,
    candidates: int = 12,
    swap_gain: float = 0.05,
) -> ClaimRound:
    """``claim_slots`` then ``vouch_vacancies`` for the holders of every pattern in one
    round: robot ``robots[r]`` holds pattern ``groups[r]`` of ``book``; each pattern's
    holders see only the claims they heard, as if its round ran alone (the same result),
    but the number of array operations does not grow with the number of patterns."""
    claims, proposals, hearing, nearby = _claim_pass(
        positions,
        robots,
        groups,
        current,
        book,
        heard,
        previous,
        steady,
        verify,
        candidates,
        swap_gain,
    )
    vacancies, hops = _vacancies(
        positions, robots, claims, nearby, hearing, heard, verify, candidates
    )
    nearest = np.full(len(robots), UNCLAIMED, dtype=np.int64)
    lost = _where(claims < 0)
    if len(lost):
        nearest[lost] = nearby.nearest(lost, np.ones(len(lost), dtype=np.int64))[1][:, 0]
    return ClaimRound(claims, proposals, vacancies, hops, nearest)


def _prepare(
    positions: NDArray,
    robots: NDArray[np.int64],
    groups: NDArray[np.int64],
    book: SlotBook,
    heard: NeighbourClaims,
) -> tuple[_Hearing, _Nearby]:
    return (
        _Hearing.of(heard, _rows(len(positions), robots), groups, book),
        _Nearby(book, positions[robots], groups),
    )


def _claim_pass(
    positions: NDArray,
    robots: NDArray[np.int64],
    groups: NDArray[np.int64],
    current: NDArray[np.int64],
    book: SlotBook,
    heard: NeighbourClaims,
    previous: NDArray[np.int64],
    steady: NDArray[np.bool_] | None,
    verify: float,
    candidates: int,
    swap_gain: float,
) -> tuple[NDArray[np.int64], NDArray[np.int64], _Hearing, _Nearby]:
    """The claims and swap proposals of one round over ``book``, with what the round heard
    and its nearest-slot search (``claim_round`` reuses both for the vacancies)."""
    hearing, nearby = _prepare(positions, robots, groups, book, heard)
    claims, proposals = _claims(
        positions,
        robots,
        current,
        nearby,
        hearing,
        heard,
        previous,
        steady,
        verify,
        candidates,
        swap_gain,
    )
    return claims, proposals, hearing, nearby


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
    if len(slots) == 0 or len(robots) == 0:
        none = np.full(len(robots), UNCLAIMED, dtype=np.int64)
        return none, none.copy()
    book = SlotBook.of([index or SlotIndex.of(slots)])
    groups = np.zeros(len(robots), dtype=np.int64)
    if previous is None:
        previous = np.full(len(robots), UNPROPOSED, dtype=np.int64)
    claims, proposals, _, _ = _claim_pass(
        positions,
        robots,
        groups,
        current,
        book,
        heard,
        previous,
        steady,
        verify,
        candidates,
        swap_gain,
    )
    return claims, proposals


@dataclass(frozen=True)
class _Hearing:
    """A round's heard claims on its holders' slots, and the vacancies vouched to them:
    edge ``vouched_edges[k]`` (of the heard claims) told row ``vouched_rows[k]`` that slot
    ``vouched_slots[k]`` is free."""

    on: _SlotClaims
    vouched_edges: NDArray[np.int64]
    vouched_rows: NDArray[np.int64]
    vouched_slots: NDArray[np.int64]

    @classmethod
    def of(
        cls,
        heard: NeighbourClaims,
        rows: NDArray[np.int64],
        groups: NDArray[np.int64],
        book: SlotBook,
    ) -> _Hearing:
        receiving = rows[heard.receivers]
        listening = receiving >= 0
        claimed = _where(listening & _finite(heard.points))
        told = np.zeros(0, dtype=np.int64)
        points = heard.points[claimed]
        if heard.vacancies is not None:  # claims and vacancies matched in one query
            told = _where(listening & _finite(heard.vacancies))
            points = np.concatenate([points, heard.vacancies[told]])
        edges = np.concatenate([claimed, told])
        # a sender's claim (and vacancy) reaches all its neighbours: one source per message
        sources = heard.senders[edges]
        sources[len(claimed) :] += len(rows)
        same, slot = _match_once_per_source(
            book, points, groups[receiving[edges]], sources, 2 * len(rows)
        )
        split = int(np.count_nonzero(same[: len(claimed)]))
        edges = edges[same]
        on, vouched = edges[:split], edges[split:]
        return cls(
            _SlotClaims(
                receiving[on],
                heard.receivers[on],
                heard.senders[on],
                slot[:split],
                heard.distances[on],
                heard.positions[on],
                heard.proposals[on],
            ),
            vouched,
            receiving[vouched],
            slot[split:],
        )


def _match_once_per_source(
    book: SlotBook,
    points: NDArray,
    groups: NDArray[np.int64],
    sources: NDArray[np.int64],
    count: int,
) -> tuple[NDArray[np.bool_], NDArray[np.int64]]:
    """``book.match(points, groups)`` where most points repeat their source's (``sources``
    below ``count``): one point per source is matched, then only the points that differ
    from their source's in position or pattern (the same answers: a match depends on the
    point and the pattern alone)."""
    picked = np.full(count, -1, dtype=np.int64)
    picked[sources] = np.arange(len(sources))  # any one of each source's points
    first = picked[sources]
    repeat = (groups[first] == groups) & _same_rows(points[first], points)
    repeat[first] = False  # the picked points themselves are matched directly
    direct = _where(~repeat)
    found, slot = book.match(points[direct], groups[direct])
    slots = np.full(len(points), -1, dtype=np.int64)
    slots[direct[found]] = slot
    slots[repeat] = slots[first[repeat]]
    same = slots >= 0
    return same, slots[same]


def _same_rows(one: NDArray, other: NDArray) -> NDArray[np.bool_]:
    """Rows of two (n, 2) arrays that are equal in both coordinates."""
    return (one[:, 0] == other[:, 0]) & (one[:, 1] == other[:, 1])


def _length(offsets: NDArray) -> NDArray:
    """Each row's Euclidean length (m): what ``np.linalg.norm(offsets, axis=1)`` computes,
    without its checks (this runs a few times every round)."""
    return np.sqrt(np.add.reduce(offsets * offsets, axis=1))


def _finite(points: NDArray) -> NDArray[np.bool_]:
    """Rows of ``points`` (n, 2) with both coordinates finite."""
    return np.isfinite(points[:, 0]) & np.isfinite(points[:, 1])


def _claims(
    positions: NDArray,
    robots: NDArray[np.int64],
    current: NDArray[np.int64],
    nearby: _Nearby,
    hearing: _Hearing,
    heard: NeighbourClaims,
    previous: NDArray[np.int64],
    steady: NDArray[np.bool_] | None,
    verify: float,
    candidates: int,
    swap_gain: float,
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """The claim round of ``claim_slots``, for the holders of every pattern of a book."""
    book, mine, groups = nearby.book, nearby.mine, nearby.groups
    width = book.width
    # keys come in row order (the heard edges are sorted by receiver): a merge sort of such
    # runs is several times faster than the default sort, and sorts to the same keys
    vouched = np.sort(hearing.vouched_rows * width + hearing.vouched_slots, kind="stable")
    on = hearing.on
    here = positions[on.receivers]  # each edge's receiver, and the slot it heard claimed
    their_points = book.point(groups[on.rows], on.slots)
    to_theirs = here - their_points
    blocked, claimed = (np.sort(keys, kind="stable") for keys in _blocked(on, to_theirs, width))
    held = (current >= 0) & (current < book.sizes[groups])
    held_slot = np.where(held, current, 0)
    held_keys = np.arange(len(robots)) * width + held_slot
    keep = held & ~_contains(blocked, held_keys, ordered=True)
    # a claim beyond what the robot can check holds only while a neighbour vouches for it
    far = _length(mine - book.point(groups, held_slot)) > verify
    keep &= ~far | _contains(vouched, held_keys, ordered=True)
    claims = np.where(keep, held_slot, UNCLAIMED).astype(np.int64)
    moving = ~keep  # only a robot whose claim is disputed (or that has none) looks again
    if moving.any():
        known = _Known(claimed, blocked, vouched, verify)
        claims[moving] = _next_claims(nearby, _where(moving), known, candidates)
        ahead = _searchers_ahead(claims, moving, _rows(len(positions), robots), nearby, on, heard)
        _spread_rivals(claims, moving & held, held_keys, nearby, known, 4 * candidates, ahead)
    if steady is not None:
        keep = keep & steady
    # two neighbours claim it: never swap into it (sorted, as the claims are)
    contested = claimed[1:][claimed[1:] == claimed[:-1]]
    return _swap(
        (here, their_points, to_theirs),
        groups,
        claims,
        keep,
        previous,
        book,
        on,
        swap_gain,
        contested,
    )


@dataclass(frozen=True)
class _Known:
    """What a claim round knows, as sorted keys (row * width + slot): slots a heard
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
    moving: NDArray[np.bool_],
    rows: NDArray[np.int64],
    nearby: _Nearby,
    on: _SlotClaims,
    heard: NeighbourClaims,
) -> NDArray[np.int64]:
    """For each robot of the round that just chose a slot: how many heard neighbours that
    look for one too (unclaimed, or claiming a slot a heard robot claims from nearer) are
    nearer to it: they would take it first. ``rows``: each robot's row in the round."""
    book, mine, groups = nearby.book, nearby.mine, nearby.groups
    ahead = np.zeros(len(claims), dtype=np.int64)
    # per (receiver, slot) heard claimed: the nearest claimer keeps it, the others lose it
    _, edge_group = np.unique(on.rows * book.width + on.slots, return_inverse=True)
    nearest = np.full(int(edge_group.max(initial=-1)) + 1, np.inf)
    np.minimum.at(nearest, edge_group, on.distances)
    losing = on.distances > nearest[edge_group]
    receiving = rows[heard.receivers]
    unclaimed = (receiving >= 0) & ~_finite(heard.points)
    row = np.concatenate([on.rows[losing], receiving[unclaimed]])
    positions = np.concatenate([on.positions[losing], heard.positions[unclaimed]])
    chose = moving[row] & (claims[row] >= 0)
    row, positions = row[chose], positions[chose]
    target = book.point(groups[row], claims[row])
    nearer = _length(positions - target) < _length(mine[row] - target)
    np.add.at(ahead, row[nearer], 1)
    return ahead


def _spread_rivals(
    claims: NDArray[np.int64],
    lost: NDArray[np.bool_],
    held_keys: NDArray[np.int64],
    nearby: _Nearby,
    known: _Known,
    candidates: int,
    ahead: NDArray[np.int64],
) -> None:
    """Robots looking for a slot at once take their next best in order of distance: a
    robot with r heard rivals nearer to the slot it lost, or r - 1 heard searchers nearer
    to the slot it chose (``ahead``), takes its r-th nearest free slot (among its
    ``candidates`` nearest), not the nearest, which every rival would take too. Without it
    a herd jumps as one to the next free slot, loses it again one radio round trip later,
    and so on: under a latency of two control periods 45 of 97 robots were seen claiming
    one slot (family-2026-085, docs/model.md, "Herds"). With one rival and nobody ahead
    this is the nearest free slot, as before. Changes ``claims`` in place."""
    rivals = np.zeros(len(claims), dtype=np.int64)
    rows = _where(lost)
    at = np.searchsorted(known.blocked, held_keys[rows], side="left")
    rivals[rows] = np.searchsorted(known.blocked, held_keys[rows], side="right") - at
    rivals = np.maximum(rivals, np.where(claims >= 0, ahead + 1, 0))
    herd = _where(rivals > 1)
    if len(herd) == 0:
        return
    k = np.minimum(nearby.book.sizes[nearby.groups[herd]], candidates)
    distance, slot, valid = nearby.nearest(herd, k)
    free = valid & known.free(herd[:, None] * nearby.book.width + slot, distance)
    seen = np.cumsum(free, axis=1)
    wanted = np.minimum(rivals[herd], seen[:, -1])  # the r-th free, else the farthest found
    pick = np.argmax(seen >= wanted[:, None], axis=1)
    found = wanted > 0
    claims[herd[found]] = slot[found, pick[found]]


def _next_claims(
    nearby: _Nearby, rows: NDArray[np.int64], known: _Known, candidates: int
) -> NDArray[np.int64]:
    """For the robots ``rows`` (of ``nearby``): the nearest free slot (searching the
    ``candidates`` then 4x as many nearest, then any vacancy vouched for), else the nearest
    to dispute, else ``UNCLAIMED``."""
    book, mine, held = nearby.book, nearby.mine, nearby.groups[rows]
    k = np.minimum(book.sizes[held], candidates)
    best, distance = _nearest_allowed(nearby, rows, k, known.free)
    owner, slot = np.divmod(known.vouched, book.width)
    local = _rows(len(mine), rows)
    usable = (local[owner] >= 0) & ~_contains(known.claimed, known.vouched, ordered=True)
    if usable.any():
        owner, slot = local[owner[usable]], slot[usable]
        gap = _length(mine[rows[owner]] - book.point(held[owner], slot))
        order = np.lexsort((gap, owner))
        first = order[run_starts(owner[order])]
        nearer = gap[first] < distance[owner[first]]
        best[owner[first][nearer]] = slot[first][nearer]
    taken = best < 0  # nothing free it knows of: dispute one claimed from farther
    if taken.any():
        best[taken], _ = _nearest_allowed(nearby, rows[taken], k[taken], known.disputable)
    return best


def _nearest_allowed(
    nearby: _Nearby, rows: NDArray[np.int64], k: NDArray[np.int64], allowed
) -> tuple[NDArray[np.int64], NDArray]:
    """Each robot of ``rows``' nearest slot (of its pattern) that ``allowed(keys,
    distances)`` admits among its ``k`` nearest, then its ``4 k`` nearest (a bounded search:
    O(k) per robot); -1 and inf where none is."""
    wider = np.minimum(nearby.book.sizes[nearby.groups[rows]], 4 * k)
    if nearby.table is not None:
        # one pass over the table's first ``wider`` columns, nearest first, finds what the
        # two passes find: the first allowed slot lies among the first ``k`` if any does
        return _first_allowed(nearby, rows, wider, allowed)
    best, distance = _first_allowed(nearby, rows, k, allowed)
    crowded = (best < 0) & (wider > k)
    if crowded.any():
        best[crowded], distance[crowded] = _first_allowed(
            nearby, rows[crowded], wider[crowded], allowed
        )
    return best, distance


def _first_allowed(
    nearby: _Nearby, rows: NDArray[np.int64], k: NDArray[np.int64], allowed
) -> tuple[NDArray[np.int64], NDArray]:
    distance, slot, valid = nearby.nearest(rows, k)
    ok = allowed(rows[:, None] * nearby.book.width + slot, distance) & valid
    first = np.argmax(ok, axis=1)
    at = np.arange(len(rows))
    found = ok[at, first]
    return np.where(found, slot[at, first], -1), np.where(found, distance[at, first], np.inf)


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
    if len(slots) == 0 or len(robots) == 0:
        return np.full((len(robots), 2), np.nan), np.zeros(len(robots), dtype=np.int64)
    book = SlotBook.of([index or SlotIndex.of(slots)])
    groups = np.zeros(len(robots), dtype=np.int64)
    hearing, nearby = _prepare(positions, robots, groups, book, heard)
    return _vacancies(positions, robots, claims, nearby, hearing, heard, verify, candidates)


def _vacancies(
    positions: NDArray,
    robots: NDArray[np.int64],
    claims: NDArray[np.int64],
    nearby: _Nearby,
    hearing: _Hearing,
    heard: NeighbourClaims,
    verify: float,
    candidates: int,
) -> tuple[NDArray, NDArray[np.int64]]:
    """``vouch_vacancies`` for the holders of every pattern of a book."""
    book, groups = nearby.book, nearby.groups
    points = np.full((len(robots), 2), np.nan)
    hops = np.zeros(len(robots), dtype=np.int64)
    width, on = book.width, hearing.on
    own = _where(claims >= 0)
    # a claim from farther than ``verify`` is a robot on its way, which the vacancy may yet
    # suit better: only claims from robots that can check the slot hide it
    near = on.distances <= verify
    claimed = np.sort(
        np.concatenate([on.rows[near] * width + on.slots[near], own * width + claims[own]]),
        kind="stable",
    )
    known = _Known(claimed, claimed, np.zeros(0, dtype=np.int64), verify)
    rows = np.arange(len(robots))
    k = np.minimum(book.sizes[groups], candidates)
    best, _ = _nearest_allowed(nearby, rows, k, known.free)
    found = best >= 0
    points[found] = book.point(groups[found], best[found])
    if heard.vacancy_hops is not None and len(hearing.vouched_edges):
        edges, owner = hearing.vouched_edges, hearing.vouched_rows
        relay = heard.vacancy_hops[edges] + 1 < VACANCY_HOPS
        relay &= ~found[owner]
        relay &= ~_contains(claimed, owner * width + hearing.vouched_slots, ordered=True)
        edges, owner, slot = edges[relay], owner[relay], hearing.vouched_slots[relay]
        if len(owner):
            gap = _length(positions[robots[owner]] - book.point(groups[owner], slot))
            order = np.lexsort((gap, owner))
            first = order[run_starts(owner[order])]
            points[owner[first]] = book.point(groups[owner[first]], slot[first])
            hops[owner[first]] = heard.vacancy_hops[edges[first]] + 1
    return points, hops


def _swap(
    edges: tuple[NDArray, NDArray, NDArray],
    groups: NDArray[np.int64],
    claims: NDArray[np.int64],
    settled: NDArray[np.bool_],
    previous: NDArray[np.int64],
    book: SlotBook,
    heard: _SlotClaims,
    gain: float,
    contested: NDArray[np.int64],
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Swaps agreed and proposed (``claim_slots``); ``edges``: per heard edge the receiver's
    position, the claimed slot's and the offset between them (m)."""
    proposals = np.full(len(claims), UNPROPOSED, dtype=np.int64)
    row = heard.rows
    # a pattern of one slot has nothing to swap
    keep = settled[row] & (book.sizes[groups[row]] >= 2)
    if not keep.any():
        return claims, proposals
    # every edge's gain is computed (cheaper than gathering the settled ones first); only
    # the settled ones count
    here, their_slot, to_theirs = edges
    theirs, others = heard.slots, heard.positions
    ours = claims[row]
    our_slot = book.point(groups, np.maximum(claims, 0))[row]
    before = _square(here - our_slot) + _square(others - their_slot)
    after = _square(to_theirs) + _square(others - our_slot)
    profit = before - after
    worth = keep & (profit > gain) & (theirs != ours)
    worth &= ~_contains(contested, row * book.width + theirs, ordered=True)
    if not worth.any():
        return claims, proposals
    row, senders, theirs, profit, answers, receivers = (
        column[worth]
        for column in (row, heard.senders, theirs, profit, heard.proposals, heard.receivers)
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
    heard: _SlotClaims, to_theirs: NDArray, width: int
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Keys (row * width + slot) of the slots a nearer neighbour claims, and of the slots
    any neighbour claims; ``to_theirs``: each receiver's offset to the slot it heard (m)."""
    receivers, slot = heard.receivers, heard.slots
    theirs, senders = heard.distances, heard.senders
    ours = _length(to_theirs)
    nearer = (theirs < ours) | ((theirs == ours) & (senders < receivers))
    keys = heard.rows * width + slot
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
