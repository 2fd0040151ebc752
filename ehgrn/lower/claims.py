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

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from ehgrn.lower import claims_kernels as kernels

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


#: m between the planes on which a ``SlotBook`` lays its patterns: more than any distance
#: within an arena, so that a robot finds every slot of its own pattern before another's.
PLANE_SEPARATION = 1e7


@dataclass(frozen=True)
class SlotBook:
    """Several patterns' slots in one table for one claim round over all of them: pattern
    g's slots are rows ``starts[g]:starts[g] + sizes[g]`` of ``slots`` (m), claimed within
    ``tolerances[g]`` (m). One KD-tree serves every pattern: pattern g's slots lie on the
    plane z = g * ``PLANE_SEPARATION`` and a robot queries from its pattern's plane, so it
    meets its own pattern's slots first, at the very distances a tree of that pattern alone
    gives (the third coordinate adds an exact zero). A book of one pattern uses its tree."""

    slots: NDArray  # (T, 2)
    starts: NDArray[np.int64]  # (G,)
    sizes: NDArray[np.int64]  # (G,), each at least 1
    tolerances: NDArray  # (G,)
    tree: cKDTree
    width: int  # the largest pattern's slot count: a claim's key is row * width + slot
    padded: NDArray | None  # (G, width, 2): each pattern's slots, then +inf (small books)

    @classmethod
    def of(cls, indices: Sequence[SlotIndex]) -> SlotBook:
        """From the patterns' slot indices (none of them empty)."""
        sizes = np.array([len(index.slots) for index in indices], dtype=np.int64)
        tolerances = np.array([index.tolerance for index in indices])
        if len(indices) == 1:
            slots, tree = indices[0].slots, indices[0].tree
        else:
            slots = np.vstack([index.slots for index in indices])
            planes = np.repeat(np.arange(len(indices)) * PLANE_SEPARATION, sizes)
            tree = cKDTree(np.column_stack([slots, planes]))
        starts = np.cumsum(sizes) - sizes
        width = int(sizes.max())
        padded = None
        if width <= DENSE_WIDTH:
            padded = np.full((len(sizes), width, 2), np.inf)
            padded[
                np.repeat(np.arange(len(sizes)), sizes),
                np.arange(len(slots)) - np.repeat(starts, sizes),
            ] = slots
        return cls(slots, starts, sizes, tolerances, tree, width, padded)

    def point(self, groups: NDArray[np.int64], slots: NDArray[np.int64]) -> NDArray:
        """Where (m) slot ``slots[i]`` of pattern ``groups[i]`` is."""
        return self.slots[self.starts[groups] + slots]

    def match(
        self, points: NDArray, groups: NDArray[np.int64]
    ) -> tuple[NDArray[np.bool_], NDArray[np.int64]]:
        """Which ``points`` (m) lie within their pattern's tolerance of one of its slots,
        and that slot for each of those (one tree query for all)."""
        # the bound only prunes the search: a slot within the tolerance is found either way
        bound = np.nextafter(self.tolerances.max(), np.inf)
        gap, slot = self.tree.query(self._lift(points, groups), distance_upper_bound=bound)
        same = gap <= self.tolerances[groups]
        return same, np.asarray(slot, dtype=np.int64)[same] - self.starts[groups[same]]

    def nearest(
        self, points: NDArray, groups: NDArray[np.int64], k: NDArray[np.int64]
    ) -> tuple[NDArray, NDArray[np.int64], NDArray[np.bool_]]:
        """The ``k[i]`` slots of pattern ``groups[i]`` nearest ``points[i]``, nearest first:
        distances (m) and slots (n, max k), and which columns count (the first ``k[i]``)."""
        width = int(k.max(initial=1))
        distance, slot = self.tree.query(self._lift(points, groups), k=width)
        distance, slot = distance.reshape(len(points), width), slot.reshape(len(points), width)
        valid = np.arange(width) < k[:, None]
        return distance, slot - self.starts[groups][:, None], valid

    def _lift(self, points: NDArray, groups: NDArray[np.int64]) -> NDArray:
        if len(self.sizes) == 1:
            return points
        return np.column_stack([points, groups * PLANE_SEPARATION])


#: Books whose largest pattern has at most this many slots search a table of each holder's
#: distance to every slot of its pattern (R x width numbers: linear in the holders R, and
#: one sort replaces several tree queries a round); larger ones query the KD-tree.
DENSE_WIDTH = 64


class _Nearby:
    """The slots of each robot's pattern, nearest first, for the robots of one round at
    ``mine`` (R, 2) m holding patterns ``groups`` of ``book``. Small books sort a table of
    every distance once, computed as the KD-tree computes it (the root of dx^2 + dy^2, so
    the same bits); large ones query the tree each time."""

    def __init__(self, book: SlotBook, mine: NDArray, groups: NDArray[np.int64]) -> None:
        self.book, self.mine, self.groups = book, mine, groups
        self.table: tuple[NDArray, NDArray[np.int64]] | None = None
        if book.padded is not None and len(mine):
            self.table = kernels.nearest_table(mine, book.padded, groups)

    def columns(
        self, rows: NDArray[np.int64], k: NDArray[np.int64]
    ) -> tuple[NDArray, NDArray[np.int64], NDArray[np.int64]]:
        """The nearest-first distances (m) and slots of the robots ``rows``, at least their
        ``k`` nearest: tables whose row ``at[i]`` is robot ``rows[i]``'s (the whole table
        of a small book, else a tree query of ``max(k)`` columns)."""
        if self.table is None:
            distance, slot, _ = self.book.nearest(self.mine[rows], self.groups[rows], k)
            return distance, slot, np.arange(len(rows))
        return self.table[0], self.table[1], rows


@dataclass(frozen=True)
class ClaimRound:
    """What one claim round gives each robot: its claim (slot of its pattern, ``UNCLAIMED``:
    none), whom it proposes to swap with (-1: nobody), the vacancy it vouches for (m, NaN:
    none) with its hops, and for a robot left unclaimed its nearest slot (Eq. 20, to steer
    to without claiming it; ``UNCLAIMED`` for the others)."""

    claims: NDArray[np.int64]
    proposals: NDArray[np.int64]
    vacancies: NDArray  # (R, 2)
    vacancy_hops: NDArray[np.int64]
    nearest: NDArray[np.int64]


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
    if book.padded is not None and len(robots):
        relayed = heard.vacancies is not None and heard.vacancy_hops is not None
        done, *result = kernels.claim_round_padded(
            positions,
            robots,
            groups,
            current,
            book.slots,
            book.starts,
            book.sizes,
            book.tolerances,
            book.padded,
            heard.receivers,
            heard.senders,
            heard.points,
            heard.distances,
            heard.positions,
            heard.proposals,
            _NO_POINTS if heard.vacancies is None else heard.vacancies,
            heard.vacancy_hops if relayed else _NO_KEYS,
            relayed,
            previous,
            _NO_STEADY if steady is None else steady,
            verify,
            candidates,
            swap_gain,
            VACANCY_HOPS,
        )
        if done:  # else a heard point lies as near two slots: the KD-tree decides
            return ClaimRound(*result)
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
        _, slot, at = nearby.columns(lost, np.ones(len(lost), dtype=np.int64))
        nearest[lost] = slot[at, 0]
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


UNPROPOSED = -1


def _rows(count: int, robots: NDArray[np.int64]) -> NDArray[np.int64]:
    """Each of ``count`` robots' row in ``robots`` (-1: not there)."""
    rows = np.full(count, -1, dtype=np.int64)
    rows[robots] = np.arange(len(robots))
    return rows


@dataclass(frozen=True)
class _SlotClaims:
    """The heard claims that fall on a slot of the receiver's pattern: edge k's receiver
    ``receivers[k]`` (in row ``rows[k]`` of the round) heard ``senders[k]`` claim slot
    ``slots[k]``."""

    rows: NDArray[np.int64]
    receivers: NDArray[np.int64]
    senders: NDArray[np.int64]
    slots: NDArray[np.int64]
    distances: NDArray
    positions: NDArray
    proposals: NDArray[np.int64]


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
        vacancies = _NO_POINTS if heard.vacancies is None else heard.vacancies
        edges, claimed, first, direct, points, point_groups = kernels.heard_points(
            heard.receivers, heard.senders, heard.points, vacancies, rows, groups
        )
        matched = _match(book, points, point_groups)
        *on, vouched_edges, vouched_rows, vouched_slots = kernels.heard_slots(
            edges,
            claimed,
            first,
            direct,
            matched,
            rows,
            heard.receivers,
            heard.senders,
            heard.distances,
            heard.positions,
            heard.proposals,
        )
        return cls(_SlotClaims(*on), vouched_edges, vouched_rows, vouched_slots)


_NO_POINTS = np.zeros((0, 2))


def _match(book: SlotBook, points: NDArray, groups: NDArray[np.int64]) -> NDArray[np.int64]:
    """The slot of its pattern each of ``points`` lies within the tolerance of (-1: none),
    as ``book.match`` finds it: by a scan of a small book's patterns, by the KD-tree for a
    large book and for a point as near two slots."""
    if book.padded is not None:
        matched = kernels.match_padded(book.padded, book.sizes, book.tolerances, points, groups)
        tied = _where(matched == kernels.TIED)
    else:
        matched, tied = np.full(len(points), -1, dtype=np.int64), np.arange(len(points))
    if len(tied):
        found, slot = book.match(points[tied], groups[tied])
        matched[tied] = -1
        matched[tied[found]] = slot
    return matched


def _where(mask: NDArray[np.bool_]) -> NDArray[np.int64]:
    """``np.flatnonzero`` of a 1-D mask."""
    return mask.nonzero()[0]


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
    on = hearing.on
    claims, keep, held, held_keys, blocked, claimed, vouched = kernels.settle_claims(
        positions,
        robots,
        groups,
        current,
        book.slots,
        book.starts,
        book.sizes,
        book.width,
        on.rows,
        on.receivers,
        on.senders,
        on.slots,
        on.distances,
        hearing.vouched_rows,
        hearing.vouched_slots,
        verify,
        False,
    )
    moving = ~keep  # only a robot whose claim is disputed (or that has none) looks again
    if moving.any():
        known = _Known(claimed, blocked, vouched, verify)
        claims[moving] = _next_claims(nearby, _where(moving), known, candidates)
        ahead = kernels.searchers_ahead(
            claims,
            moving,
            _rows(len(positions), robots),
            mine,
            groups,
            book.slots,
            book.starts,
            book.width,
            on.rows,
            on.slots,
            on.distances,
            on.positions,
            heard.receivers,
            heard.points,
            heard.positions,
            False,
        )
        _spread_rivals(claims, moving & held, held_keys, nearby, known, 4 * candidates, ahead)
    if steady is not None:
        keep = keep & steady
    return kernels.swap(
        claims,
        keep,
        previous,
        groups,
        book.slots,
        book.starts,
        book.sizes,
        book.width,
        positions,
        claimed,
        on.rows,
        on.receivers,
        on.senders,
        on.slots,
        on.positions,
        on.proposals,
        swap_gain,
        False,
    )


@dataclass(frozen=True)
class _Known:
    """What a claim round knows, as sorted keys (row * width + slot): slots a heard
    neighbour claims, claims from nearer, vacancies vouched for; and ``verify`` (m). A slot
    is free if nobody heard claims it and it is within ``verify`` or vouched for;
    disputable if a heard neighbour claims it and none from nearer."""

    claimed: NDArray[np.int64]
    blocked: NDArray[np.int64]
    vouched: NDArray[np.int64]
    verify: float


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
    herd, rivals = kernels.herd_rivals(lost, held_keys, known.blocked, claims, ahead, False)
    if len(herd) == 0:
        return
    book = nearby.book
    k = np.minimum(book.sizes[nearby.groups[herd]], candidates)
    distance, slot, at = nearby.columns(herd, k)
    kernels.pick_rivals(
        claims,
        herd,
        rivals,
        distance,
        slot,
        at,
        k,
        book.width,
        known.verify,
        known.vouched,
        known.claimed,
        False,
    )


def _next_claims(
    nearby: _Nearby, rows: NDArray[np.int64], known: _Known, candidates: int
) -> NDArray[np.int64]:
    """For the robots ``rows`` (of ``nearby``): the nearest free slot (searching the
    ``candidates`` then 4x as many nearest, then any vacancy vouched for), else the nearest
    to dispute, else ``UNCLAIMED``."""
    book = nearby.book
    k = np.minimum(book.sizes[nearby.groups[rows]], candidates)
    best, distance = _nearest_allowed(nearby, rows, k, known, free=True)
    kernels.vouched_nearer(
        best,
        distance,
        rows,
        nearby.mine,
        nearby.groups,
        book.slots,
        book.starts,
        book.width,
        known.vouched,
        known.claimed,
        False,
    )
    taken = best < 0  # nothing free it knows of: dispute one claimed from farther
    if taken.any():
        best[taken], _ = _nearest_allowed(nearby, rows[taken], k[taken], known, free=False)
    return best


def _nearest_allowed(
    nearby: _Nearby, rows: NDArray[np.int64], k: NDArray[np.int64], known: _Known, free: bool
) -> tuple[NDArray[np.int64], NDArray]:
    """Each robot of ``rows``' nearest slot (of its pattern) that is free (``free``), else
    disputable (``_Known``), among its ``k`` nearest, then its ``4 k`` nearest (a bounded
    search: O(k) per robot); -1 and inf where none is."""
    if nearby.table is not None:
        # one pass over the table's first 4 k columns, nearest first, finds what the two
        # passes find: the first allowed slot lies among the first ``k`` if any does
        return _first_allowed(nearby, rows, k, 4, known, free)
    best, distance = _first_allowed(nearby, rows, k, 1, known, free)
    wider = np.minimum(nearby.book.sizes[nearby.groups[rows]], 4 * k)
    crowded = (best < 0) & (wider > k)
    if crowded.any():
        best[crowded], distance[crowded] = _first_allowed(
            nearby, rows[crowded], wider[crowded], 1, known, free
        )
    return best, distance


def _first_allowed(
    nearby: _Nearby,
    rows: NDArray[np.int64],
    k: NDArray[np.int64],
    factor: int,
    known: _Known,
    free: bool,
) -> tuple[NDArray[np.int64], NDArray]:
    """The first allowed among each robot's ``factor * k`` nearest (at most its pattern's
    size)."""
    distance, slot, at = nearby.columns(rows, k)
    return kernels.first_allowed(
        distance,
        slot,
        at,
        rows,
        k,
        factor,
        nearby.book.sizes,
        nearby.groups,
        nearby.book.width,
        known.verify,
        known.vouched,
        known.claimed,
        known.blocked,
        free,
        False,
    )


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
    book, groups, on = nearby.book, nearby.groups, hearing.on
    # a claim from farther than ``verify`` is a robot on its way, which the vacancy may yet
    # suit better: only claims from robots that can check the slot hide it
    claimed = kernels.vacancy_claims(
        on.rows, on.slots, on.distances, claims, book.width, verify, False
    )
    known = _Known(claimed, claimed, _NO_KEYS, verify)
    rows = np.arange(len(robots))
    k = np.minimum(book.sizes[groups], candidates)
    best, _ = _nearest_allowed(nearby, rows, k, known, free=True)
    relayed = heard.vacancy_hops is not None
    return kernels.relay_vacancies(
        best,
        groups,
        book.slots,
        book.starts,
        nearby.mine,
        book.width,
        claimed,
        hearing.vouched_edges if relayed else _NO_KEYS,
        hearing.vouched_rows,
        hearing.vouched_slots,
        heard.vacancy_hops if relayed else _NO_KEYS,
        VACANCY_HOPS,
        False,
    )


_NO_KEYS = np.zeros(0, dtype=np.int64)
_NO_STEADY = np.zeros(0, dtype=bool)


def _spacing(slots: NDArray, tree: cKDTree) -> float:
    """Smallest distance (m) between two slots (inf for a single slot)."""
    if len(slots) < 2:
        return np.inf
    gaps, _ = tree.query(slots, k=2)
    return float(gaps[:, 1].min())
