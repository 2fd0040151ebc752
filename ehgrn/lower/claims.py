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

    def subset(self, rows: NDArray[np.int64]) -> NeighbourClaims:
        """The claims heard on edges ``rows`` only, in that order."""
        return NeighbourClaims(
            self.receivers[rows],
            self.senders[rows],
            self.points[rows],
            self.distances[rows],
            self.positions[rows],
            self.proposals[rows],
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
    reach: float = np.inf,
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

    ``reach`` (m, the radio's range): a robot looking again takes no slot farther than this,
    since whoever claims it there may be out of its hearing. A robot that finds none stays
    unclaimed (``UNCLAIMED``), as the central solve leaves a surplus robot unassigned: when
    one of two rings beyond radio range of each other loses a slot, its surplus robot does
    not cross to the other ring's slots that only look free (Fig. 6, docs/model.md).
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
    heard = _on_slots(heard, local, tree, tolerance)
    blocked_keys, claimed_keys = _blocked(positions, local, slots, heard)
    held = (current >= 0) & (current < count)
    held_slot = np.where(held, current, 0)
    keep = held & ~_contains(blocked_keys, np.arange(len(robots)) * count + held_slot)
    claims = np.where(keep, held_slot, UNCLAIMED).astype(np.int64)
    moving = ~keep  # only a robot whose claim is disputed (or that has none) looks again
    if moving.any():
        claims[moving] = _next_claims(
            mine[moving],
            tree,
            _rows(claimed_keys, moving, count),
            _rows(blocked_keys, moving, count),
            min(count, candidates),
            reach,
        )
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


def _next_claims(
    mine: NDArray,
    tree: cKDTree,
    claimed_keys: NDArray[np.int64],
    blocked_keys: NDArray[np.int64],
    k: int,
    reach: float = np.inf,
) -> NDArray[np.int64]:
    """Each robot's nearest slot no neighbour claims or, if every slot near it is claimed,
    its nearest that no nearer neighbour claims (keys numbered by the rows of ``mine``);
    ``UNCLAIMED`` where that slot lies beyond ``reach`` (m)."""
    best, distance = _choose(mine, tree, claimed_keys, k, fallback=False)
    taken = best < 0  # every slot is claimed: dispute one claimed from farther
    if taken.any():
        best[taken], distance[taken] = _choose(
            mine[taken], tree, _rows(blocked_keys, taken, tree.n), k
        )
    return np.where(distance <= reach, best, UNCLAIMED)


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


def _choose(
    mine: NDArray, tree: cKDTree, excluded: NDArray[np.int64], k: int, fallback: bool = True
) -> tuple[NDArray[np.int64], NDArray]:
    """The nearest slot not in ``excluded`` among each robot's ``k`` nearest, then among its
    ``4 k`` nearest (a bounded search: the cost stays O(k) per robot); if all of those are
    excluded, the nearest outright (``fallback``) or -1."""
    best, distance = _nearest_free(mine, tree, excluded, k)
    crowded = best < 0
    wider = min(tree.n, 4 * k)
    if crowded.any() and wider > k:
        best[crowded], distance[crowded] = _nearest_free(
            mine[crowded], tree, _rows(excluded, crowded, tree.n), wider
        )
    stuck = best < 0
    if fallback and stuck.any():
        distance[stuck], best[stuck] = tree.query(mine[stuck])
    return best, distance


def _rows(keys: NDArray[np.int64], rows: NDArray[np.bool_], count: int) -> NDArray[np.int64]:
    """Keys (row * count + slot) renumbered to the chosen ``rows`` only."""
    remap = np.full(len(rows), -1, dtype=np.int64)
    remap[rows] = np.arange(int(rows.sum()))
    owner, slot = np.divmod(keys, count)
    picked = remap[owner] >= 0
    return remap[owner[picked]] * count + slot[picked]


def _nearest_free(
    mine: NDArray, tree: cKDTree, blocked_keys: NDArray[np.int64], k: int
) -> tuple[NDArray[np.int64], NDArray]:
    """Each robot's nearest slot among its ``k`` nearest that no nearer neighbour claims
    (-1 if all are claimed), and its distance (m)."""
    count = tree.n
    distance, slot = tree.query(mine, k=k)
    distance, slot = distance.reshape(len(mine), k), slot.reshape(len(mine), k)
    free = ~_contains(blocked_keys, np.arange(len(mine))[:, None] * count + slot)
    first = np.argmax(free, axis=1)
    rows = np.arange(len(mine))
    found = free[rows, first]
    return np.where(found, slot[rows, first], -1), np.where(found, distance[rows, first], np.inf)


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


def _contains(keys: NDArray[np.int64], values: NDArray[np.int64]) -> NDArray[np.bool_]:
    """Whether each of ``values`` is one of ``keys`` (``np.isin``, by a binary search)."""
    if len(keys) == 0:
        return np.zeros(np.shape(values), dtype=bool)
    keys = np.sort(keys)
    at = np.minimum(np.searchsorted(keys, values), len(keys) - 1)
    return keys[at] == values


def _spacing(slots: NDArray, tree: cKDTree) -> float:
    """Smallest distance (m) between two slots (inf for a single slot)."""
    if len(slots) < 2:
        return np.inf
    gaps, _ = tree.query(slots, k=2)
    return float(gaps[:, 1].min())
