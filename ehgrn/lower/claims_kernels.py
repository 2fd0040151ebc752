"""Compiled kernels of the slot-claim rounds (``claims.py``): each fuses a chain of small
array operations of one round into a loop over the heard edges or the round's robots, with
the same IEEE operations in the same order (distances are the root of dx^2 + dy^2, as the
KD-tree and ``np.linalg.norm`` compute them). A claim's key is row * width + slot
(``claims.SlotBook``); a set of keys is a sorted array searched by bisection, or for a small
book (``claim_round_padded``) each key's count, indexed by key. Nothing here grows faster
than the heard edges or the robots times the columns searched or a small book's width.
The helpers (``_``) are inlined: a compiled call that passes arrays counts references,
which in the loops over slots and edges cost some 50 times the work (measured). No helper
calls another that takes arrays: numba inlines one level cleanly, but a helper inlined
into a helper leaves an atomic reference count per iteration (``first_allowed`` over 100
robots' 20 columns: 26 us so, 3 us flattened)."""

from __future__ import annotations

import math

import numba
import numpy as np


@numba.njit(cache=True, inline="always")
def _count(keys: np.ndarray, value: int, dense: bool) -> int:
    """How often ``value`` is in a key set: ``keys`` sorted (two bisections: where its run
    of equals starts, then where it ends, so that a key many neighbours claim costs no
    more), or if ``dense`` each key's count (indexed by key: a small book's rows * width
    keys). It calls no helper: one inlined into another keeps reference counting on their
    arrays inside the caller's loop (measured 2-8 times slower)."""
    if dense:
        return keys[value]
    low, high = 0, len(keys)
    while low < high:
        middle = (low + high) >> 1
        if keys[middle] < value:
            low = middle + 1
        else:
            high = middle
    end, high = low, len(keys)
    while end < high:
        middle = (end + high) >> 1
        if keys[middle] <= value:
            end = middle + 1
        else:
            high = middle
    return end - low


@numba.njit(cache=True, inline="always")
def _has(keys: np.ndarray, value: int, dense: bool) -> bool:
    """Whether ``value`` is in a key set (``_count``): one bisection for a sorted set, the
    first of ``_count``'s, written out again because one helper must not call the other
    (the module's docstring)."""
    if dense:
        return keys[value] > 0
    low, high = 0, len(keys)
    while low < high:
        middle = (low + high) >> 1
        if keys[middle] < value:
            low = middle + 1
        else:
            high = middle
    return low < len(keys) and keys[low] == value


@numba.njit(cache=True, inline="always")
def _key_set(keys: np.ndarray, size: int, dense: bool) -> np.ndarray:
    """``keys`` as a key set: sorted, or if ``dense`` counted (``size`` keys)."""
    if not dense:
        return np.sort(keys)
    counts = np.zeros(size, dtype=np.int64)
    for key in keys:
        counts[key] += 1
    return counts


@numba.njit(cache=True, inline="always")
def _ordered(keys: np.ndarray, dense: bool) -> np.ndarray:
    """A key set's keys in ascending order."""
    if not dense:
        return keys
    return np.repeat(np.arange(len(keys)), keys)


@numba.njit(cache=True, inline="always")
def _distance(x: float, y: float, to_x: float, to_y: float) -> float:
    dx, dy = x - to_x, y - to_y
    return math.sqrt(dx * dx + dy * dy)


@numba.njit(cache=True, inline="always")
def _finite(points: np.ndarray, row: int) -> bool:
    return math.isfinite(points[row, 0]) and math.isfinite(points[row, 1])


@numba.njit(cache=True, inline="always")
def _minimum(value: float, other: float) -> float:
    """``np.minimum``: NaN wins."""
    if value != value or other != other:
        return np.nan
    return other if other < value else value


@numba.njit(cache=True, inline="always")
def _before(value: float, other: float) -> bool:
    """numpy's sort order for floats: NaN after everything."""
    return value < other or (other != other and value == value)


@numba.njit(cache=True)
def nearest_table(
    mine: np.ndarray, padded: np.ndarray, groups: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Each robot's distance (m) to every slot of its pattern (``padded[groups[r]]``, +inf
    past its end) and those slots, nearest first (a stable sort: ties by slot)."""
    count, width = len(mine), padded.shape[1]
    distance = np.empty((count, width))
    order = np.empty((count, width), dtype=np.int64)
    for row in range(count):
        pattern = groups[row]
        for slot in range(width):
            gap = _distance(
                mine[row, 0], mine[row, 1], padded[pattern, slot, 0], padded[pattern, slot, 1]
            )
            at = slot
            while at > 0 and _before(gap, distance[row, at - 1]):
                distance[row, at] = distance[row, at - 1]
                order[row, at] = order[row, at - 1]
                at -= 1
            distance[row, at] = gap
            order[row, at] = slot
    return distance, order


@numba.njit(cache=True)
def heard_points(
    receivers: np.ndarray,
    senders: np.ndarray,
    points: np.ndarray,
    vacancies: np.ndarray,
    rows: np.ndarray,
    groups: np.ndarray,
) -> tuple[np.ndarray, int, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The heard points to match against the receivers' patterns: the edges whose receiver
    is in the round (``rows``, -1: not) with a finite claim, then those with a finite
    vacancy (``vacancies`` (E, 2), or none); how many are claims; for each, the point its
    source's match stands for (each sender's claim, and its vacancy, is one source: one
    point per source is matched, and the others only where they differ from it in position
    or pattern); and the points to match with their patterns."""
    robot_count = len(rows)
    edges = np.empty(len(receivers) + len(vacancies), dtype=np.int64)
    count = 0
    for edge in range(len(receivers)):
        if rows[receivers[edge]] >= 0 and _finite(points, edge):
            edges[count] = edge
            count += 1
    claimed = count
    for edge in range(len(vacancies)):
        if rows[receivers[edge]] >= 0 and _finite(vacancies, edge):
            edges[count] = edge
            count += 1
    edges = edges[:count]
    where = np.empty((count, 2))
    pattern = np.empty(count, dtype=np.int64)
    picked = np.full(2 * robot_count, -1, dtype=np.int64)
    for i in range(count):
        edge = edges[i]
        source = senders[edge]
        if i < claimed:
            where[i, 0], where[i, 1] = points[edge, 0], points[edge, 1]
        else:
            where[i, 0], where[i, 1] = vacancies[edge, 0], vacancies[edge, 1]
            source += robot_count
        pattern[i] = groups[rows[receivers[edge]]]
        picked[source] = i  # the last point of each source stands for it
    first = np.empty(count, dtype=np.int64)
    direct = np.empty(count, dtype=np.int64)
    matched = 0
    for i in range(count):
        source = senders[edges[i]] + (robot_count if i >= claimed else 0)
        stand = picked[source]
        first[i] = stand
        same = pattern[stand] == pattern[i]
        same = same and where[stand, 0] == where[i, 0] and where[stand, 1] == where[i, 1]
        if stand == i or not same:
            first[i] = i
            direct[matched] = i
            matched += 1
    direct = direct[:matched]
    return edges, claimed, first, direct, where[direct], pattern[direct]


#: ``match_padded``'s answer for a point as near two slots, within the tolerance: which of
#: them the KD-tree gives depends on how it is built, so its query settles it
TIED = -2


@numba.njit(cache=True)
def match_padded(
    padded: np.ndarray,
    sizes: np.ndarray,
    tolerances: np.ndarray,
    points: np.ndarray,
    groups: np.ndarray,
) -> np.ndarray:
    """``SlotBook.match`` by a scan of each point's pattern (``padded`` (G, width, 2)): the
    nearest slot if within the pattern's tolerance, else -1; ``TIED`` where two slots are
    nearest."""
    slots = np.full(len(points), -1, dtype=np.int64)
    for i in range(len(points)):
        pattern = groups[i]
        best, at, tied = np.inf, -1, False
        for slot in range(sizes[pattern]):
            gap = _distance(
                points[i, 0], points[i, 1], padded[pattern, slot, 0], padded[pattern, slot, 1]
            )
            if gap < best:
                best, at, tied = gap, slot, False
            elif gap == best:
                tied = True
        if at >= 0 and best <= tolerances[pattern]:
            slots[i] = TIED if tied else at
    return slots


@numba.njit(cache=True)
def heard_slots(
    edges: np.ndarray,
    claimed: int,
    first: np.ndarray,
    direct: np.ndarray,
    matched: np.ndarray,
    rows: np.ndarray,
    receivers: np.ndarray,
    senders: np.ndarray,
    distances: np.ndarray,
    positions: np.ndarray,
    proposals: np.ndarray,
):
    """The heard claims on a slot of the receiver's pattern (``claims._SlotClaims``'s
    columns) and the vacancies vouched (edges, rows, slots), from ``heard_points``'s edges
    and the slots ``matched`` to its ``direct`` points (-1: none)."""
    count = len(edges)
    slots = np.empty(count, dtype=np.int64)
    for j in range(len(direct)):
        slots[direct[j]] = matched[j]
    on = 0
    for i in range(count):
        if first[i] != i:
            slots[i] = slots[first[i]]
        if i < claimed and slots[i] >= 0:
            on += 1
    told = 0
    for i in range(claimed, count):
        if slots[i] >= 0:
            told += 1
    on_rows = np.empty(on, dtype=np.int64)
    on_receivers = np.empty(on, dtype=np.int64)
    on_senders = np.empty(on, dtype=np.int64)
    on_slots = np.empty(on, dtype=np.int64)
    on_distances = np.empty(on, dtype=distances.dtype)
    on_positions = np.empty((on, 2), dtype=positions.dtype)
    on_proposals = np.empty(on, dtype=np.int64)
    vouched_edges = np.empty(told, dtype=np.int64)
    vouched_rows = np.empty(told, dtype=np.int64)
    vouched_slots = np.empty(told, dtype=np.int64)
    on, told = 0, 0
    for i in range(count):
        if slots[i] < 0:
            continue
        edge = edges[i]
        if i < claimed:
            on_rows[on] = rows[receivers[edge]]
            on_receivers[on] = receivers[edge]
            on_senders[on] = senders[edge]
            on_slots[on] = slots[i]
            on_distances[on] = distances[edge]
            on_positions[on, 0], on_positions[on, 1] = positions[edge, 0], positions[edge, 1]
            on_proposals[on] = proposals[edge]
            on += 1
        else:
            vouched_edges[told] = edge
            vouched_rows[told] = rows[receivers[edge]]
            vouched_slots[told] = slots[i]
            told += 1
    return (
        on_rows,
        on_receivers,
        on_senders,
        on_slots,
        on_distances,
        on_positions,
        on_proposals,
        vouched_edges,
        vouched_rows,
        vouched_slots,
    )


@numba.njit(cache=True, inline="always")
def _point(slots: np.ndarray, starts: np.ndarray, pattern: int, slot: int) -> tuple[float, float]:
    row = starts[pattern] + slot
    return slots[row, 0], slots[row, 1]


@numba.njit(cache=True)
def settle_claims(
    positions: np.ndarray,
    robots: np.ndarray,
    groups: np.ndarray,
    current: np.ndarray,
    slots: np.ndarray,
    starts: np.ndarray,
    sizes: np.ndarray,
    width: int,
    on_rows: np.ndarray,
    on_receivers: np.ndarray,
    on_senders: np.ndarray,
    on_slots: np.ndarray,
    on_distances: np.ndarray,
    vouched_rows: np.ndarray,
    vouched_slots: np.ndarray,
    verify: float,
    dense: bool,
):
    """Which claims a round keeps (``claims._claims``): a robot keeps the slot it holds
    unless a heard neighbour claims it from nearer (ties: the smaller id), or it lies
    beyond ``verify`` (m) and nobody vouches for it. Returns the kept claims (-1: looks
    again), which are kept, which robots held a slot of their pattern, their held keys,
    and the key sets (``_key_set``) of the slots claimed from nearer, claimed at all, and
    vouched for."""
    size = len(robots) * width
    vouched = _key_set(vouched_rows * width + vouched_slots, size, dense)
    count = len(on_rows)
    keys = np.empty(count, dtype=np.int64)
    nearer = np.empty(count, dtype=np.int64)
    closer = 0
    for edge in range(count):
        receiver = on_receivers[edge]
        x, y = _point(slots, starts, groups[on_rows[edge]], on_slots[edge])
        ours = _distance(positions[receiver, 0], positions[receiver, 1], x, y)
        theirs = on_distances[edge]
        keys[edge] = on_rows[edge] * width + on_slots[edge]
        if theirs < ours or (theirs == ours and on_senders[edge] < receiver):
            nearer[closer] = keys[edge]
            closer += 1
    blocked = _key_set(nearer[:closer], size, dense)
    claimed = _key_set(keys, size, dense)
    robot_count = len(robots)
    claims = np.full(robot_count, -1, dtype=np.int64)
    keep = np.zeros(robot_count, dtype=np.bool_)
    held = np.zeros(robot_count, dtype=np.bool_)
    held_keys = np.empty(robot_count, dtype=np.int64)
    for row in range(robot_count):
        pattern, slot = groups[row], current[row]
        held[row] = 0 <= slot < sizes[pattern]
        if not held[row]:
            slot = 0
        held_keys[row] = row * width + slot
        keep[row] = held[row] and not _has(blocked, held_keys[row], dense)
        if keep[row]:
            x, y = _point(slots, starts, pattern, slot)
            robot = robots[row]
            far = _distance(positions[robot, 0], positions[robot, 1], x, y) > verify
            keep[row] = not far or _has(vouched, held_keys[row], dense)
        if keep[row]:
            claims[row] = slot
    return claims, keep, held, held_keys, blocked, claimed, vouched


@numba.njit(cache=True)
def first_allowed(
    distance: np.ndarray,
    slot: np.ndarray,
    at: np.ndarray,
    rows: np.ndarray,
    k: np.ndarray,
    factor: int,
    sizes: np.ndarray,
    groups: np.ndarray,
    width: int,
    verify: float,
    vouched: np.ndarray,
    claimed: np.ndarray,
    blocked: np.ndarray,
    free: bool,
    dense: bool,
) -> tuple[np.ndarray, np.ndarray]:
    """Each robot ``rows[i]``'s nearest allowed slot among the first min(its pattern's
    size, ``factor`` * ``k[i]``) columns of row ``at[i]`` of the nearest-first ``distance``
    and ``slot`` tables, and its distance; -1 and inf where none is. Allowed, if ``free``:
    nobody heard claims the slot, and it is within ``verify`` (m) or vouched for; else
    disputable: a heard neighbour claims it, and none from nearer (``blocked``)."""
    best = np.full(len(rows), -1, dtype=np.int64)
    gap = np.full(len(rows), np.inf)
    for i in range(len(rows)):
        row = rows[i]
        limit = min(sizes[groups[row]], factor * k[i], distance.shape[1])
        for column in range(limit):
            candidate = slot[at[i], column]
            near = distance[at[i], column]
            key = row * width + candidate
            if free:
                allowed = (near <= verify or _has(vouched, key, dense)) and not _has(
                    claimed, key, dense
                )
            else:
                allowed = _has(claimed, key, dense) and not _has(blocked, key, dense)
            if allowed:
                best[i], gap[i] = candidate, near
                break
    return best, gap


@numba.njit(cache=True)
def vouched_nearer(
    best: np.ndarray,
    gap: np.ndarray,
    rows: np.ndarray,
    mine: np.ndarray,
    groups: np.ndarray,
    slots: np.ndarray,
    starts: np.ndarray,
    width: int,
    vouched: np.ndarray,
    claimed: np.ndarray,
    dense: bool,
) -> None:
    """Each robot ``rows[i]`` takes the nearest vacancy vouched to it that no heard
    neighbour claims, where nearer than its ``best`` free slot (``gap[i]`` m away; the
    first of equally near ones, in key order). Changes ``best`` in place."""
    local = np.full(len(mine), -1, dtype=np.int64)
    local[rows] = np.arange(len(rows))
    nearest = np.full(len(rows), np.inf)
    chosen = np.full(len(rows), -1, dtype=np.int64)
    for key in _ordered(vouched, dense):
        owner, slot = key // width, key % width
        i = local[owner]
        if i < 0 or _has(claimed, key, dense):
            continue
        x, y = _point(slots, starts, groups[owner], slot)
        distance = _distance(mine[owner, 0], mine[owner, 1], x, y)
        if chosen[i] < 0 or _before(distance, nearest[i]):
            nearest[i], chosen[i] = distance, slot
    for i in range(len(rows)):
        if chosen[i] >= 0 and nearest[i] < gap[i]:
            best[i] = chosen[i]


@numba.njit(cache=True)
def searchers_ahead(
    claims: np.ndarray,
    moving: np.ndarray,
    rows: np.ndarray,
    mine: np.ndarray,
    groups: np.ndarray,
    slots: np.ndarray,
    starts: np.ndarray,
    width: int,
    on_rows: np.ndarray,
    on_slots: np.ndarray,
    on_distances: np.ndarray,
    on_positions: np.ndarray,
    receivers: np.ndarray,
    points: np.ndarray,
    positions: np.ndarray,
    dense: bool,
) -> np.ndarray:
    """``claims._searchers_ahead``: per robot that just chose a slot, the heard searchers
    nearer to it (those that heard a slot claimed, from farther than its nearest claimer,
    and those heard claiming nothing). ``rows``: each robot's row in the round (-1: not)."""
    ahead = np.zeros(len(claims), dtype=np.int64)
    keys = on_rows * width + on_slots
    # per edge: the nearest claimer's distance (m) of its (receiver, slot) heard claimed
    least = np.empty(len(keys))
    if dense:
        nearest = np.full(len(claims) * width, np.inf)
        for edge in range(len(keys)):
            nearest[keys[edge]] = _minimum(nearest[keys[edge]], on_distances[edge])
        for edge in range(len(keys)):
            least[edge] = nearest[keys[edge]]
    else:
        order = np.argsort(keys)
        start = 0
        while start < len(order):
            end = start
            nearest_of_key = np.inf
            while end < len(order) and keys[order[end]] == keys[order[start]]:
                nearest_of_key = _minimum(nearest_of_key, on_distances[order[end]])
                end += 1
            for edge in order[start:end]:
                least[edge] = nearest_of_key
            start = end
    for edge in range(len(keys)):  # counts only: the order of the edges does not matter
        if on_distances[edge] > least[edge]:
            _count_ahead(
                ahead,
                claims,
                moving,
                mine,
                groups,
                slots,
                starts,
                on_rows[edge],
                on_positions,
                edge,
            )
    for edge in range(len(receivers)):
        row = rows[receivers[edge]]
        if row >= 0 and not _finite(points, edge):
            _count_ahead(ahead, claims, moving, mine, groups, slots, starts, row, positions, edge)
    return ahead


@numba.njit(cache=True, inline="always")
def _count_ahead(
    ahead: np.ndarray,
    claims: np.ndarray,
    moving: np.ndarray,
    mine: np.ndarray,
    groups: np.ndarray,
    slots: np.ndarray,
    starts: np.ndarray,
    row: int,
    positions: np.ndarray,
    edge: int,
) -> None:
    """One more searcher ahead of ``row`` if the sender of ``edge`` is nearer the slot it
    chose. The slot's point is looked up here, not by ``_point``: a helper inlined into a
    helper keeps reference counting on their arrays in the caller's loop."""
    if moving[row] and claims[row] >= 0:
        at = starts[groups[row]] + claims[row]
        x, y = slots[at, 0], slots[at, 1]
        theirs = _distance(positions[edge, 0], positions[edge, 1], x, y)
        if theirs < _distance(mine[row, 0], mine[row, 1], x, y):
            ahead[row] += 1


@numba.njit(cache=True)
def herd_rivals(
    lost: np.ndarray,
    held_keys: np.ndarray,
    blocked: np.ndarray,
    claims: np.ndarray,
    ahead: np.ndarray,
    dense: bool,
) -> tuple[np.ndarray, np.ndarray]:
    """The robots with more than one rival (``claims._spread_rivals``), and their rivals:
    the heard claims from nearer on the slot a ``lost`` robot held, or one more than the
    searchers ``ahead`` of it on the slot it chose."""
    herd = np.empty(len(claims), dtype=np.int64)
    rivals = np.empty(len(claims), dtype=np.int64)
    count = 0
    for row in range(len(claims)):
        rival = 0
        if lost[row]:
            rival = _count(blocked, held_keys[row], dense)
        if claims[row] >= 0:
            rival = max(rival, ahead[row] + 1)
        if rival > 1:
            herd[count], rivals[count] = row, rival
            count += 1
    return herd[:count], rivals[:count]


@numba.njit(cache=True)
def pick_rivals(
    claims: np.ndarray,
    herd: np.ndarray,
    rivals: np.ndarray,
    distance: np.ndarray,
    slot: np.ndarray,
    at: np.ndarray,
    k: np.ndarray,
    width: int,
    verify: float,
    vouched: np.ndarray,
    claimed: np.ndarray,
    dense: bool,
) -> None:
    """Each robot ``herd[i]`` takes its ``rivals[i]``-th free slot among the first ``k[i]``
    columns of row ``at[i]`` of the nearest-first tables, else the farthest free one found
    (none: its claim stays). Changes ``claims`` in place."""
    for i in range(len(herd)):
        row = herd[i]
        limit = min(k[i], distance.shape[1])
        free = 0
        for column in range(limit):
            key = row * width + slot[at[i], column]
            near = distance[at[i], column] <= verify
            if (near or _has(vouched, key, dense)) and not _has(claimed, key, dense):
                free += 1
        wanted = min(rivals[i], free)
        if wanted == 0:
            continue
        seen = 0
        for column in range(limit):
            key = row * width + slot[at[i], column]
            near = distance[at[i], column] <= verify
            if (near or _has(vouched, key, dense)) and not _has(claimed, key, dense):
                seen += 1
            if seen >= wanted:
                claims[row] = slot[at[i], column]
                break


@numba.njit(cache=True, inline="always")
def _square(x: float, y: float, to_x: float, to_y: float) -> float:
    dx, dy = x - to_x, y - to_y
    return dx * dx + dy * dy


@numba.njit(cache=True)
def swap(
    claims: np.ndarray,
    settled: np.ndarray,
    previous: np.ndarray,
    groups: np.ndarray,
    slots: np.ndarray,
    starts: np.ndarray,
    sizes: np.ndarray,
    width: int,
    positions: np.ndarray,
    claimed: np.ndarray,
    on_rows: np.ndarray,
    on_receivers: np.ndarray,
    on_senders: np.ndarray,
    on_slots: np.ndarray,
    on_positions: np.ndarray,
    on_proposals: np.ndarray,
    gain: float,
    dense: bool,
) -> tuple[np.ndarray, np.ndarray]:
    """``claims._swap``: the claims after the swaps agreed (both last messages proposed
    the pair), and whom each ``settled`` robot proposes to swap with (-1: nobody): the
    heard neighbour whose claim it would trade most profitably (the two robots' total
    squared distance falls by more than ``gain`` m^2; ties: the smaller id), never into a
    slot two neighbours claim (``claimed``, a key set: ``_key_set``)."""
    count = len(on_rows)
    proposals = np.full(len(claims), -1, dtype=np.int64)
    result = claims.copy()
    profits = np.empty(count)
    worth = np.zeros(count, dtype=np.bool_)
    swapped = np.zeros(len(claims), dtype=np.bool_)
    for edge in range(count):
        row = on_rows[edge]
        pattern = groups[row]
        if not settled[row] or sizes[pattern] < 2:
            continue
        theirs, ours = on_slots[edge], claims[row]
        receiver = on_receivers[edge]
        x, y = positions[receiver, 0], positions[receiver, 1]
        their_x, their_y = _point(slots, starts, pattern, theirs)
        our_x, our_y = _point(slots, starts, pattern, max(ours, 0))
        other_x, other_y = on_positions[edge, 0], on_positions[edge, 1]
        before = _square(x, y, our_x, our_y) + _square(other_x, other_y, their_x, their_y)
        after = _square(x, y, their_x, their_y) + _square(other_x, other_y, our_x, our_y)
        profit = before - after
        if not (profit > gain and theirs != ours):
            continue
        if _count(claimed, row * width + theirs, dense) >= 2:
            continue
        worth[edge], profits[edge] = True, profit
        if on_proposals[edge] == receiver and previous[row] == on_senders[edge]:
            result[row] = theirs
            swapped[row] = True
    best = np.full(len(claims), -np.inf)
    for edge in range(count):
        row = on_rows[edge]
        if not worth[edge] or swapped[row]:
            continue
        sender, profit = on_senders[edge], profits[edge]
        if proposals[row] < 0 or profit > best[row]:
            proposals[row], best[row] = sender, profit
        elif profit == best[row] and sender < proposals[row]:
            proposals[row] = sender
    return result, proposals


@numba.njit(cache=True)
def vacancy_claims(
    on_rows: np.ndarray,
    on_slots: np.ndarray,
    on_distances: np.ndarray,
    claims: np.ndarray,
    width: int,
    verify: float,
    dense: bool,
) -> np.ndarray:
    """The key set (``_key_set``) of the slots that hide a vacancy: claimed by a heard
    robot from within ``verify`` (m), or by the robot itself."""
    keys = np.empty(len(on_rows) + len(claims), dtype=np.int64)
    count = 0
    for edge in range(len(on_rows)):
        if on_distances[edge] <= verify:
            keys[count] = on_rows[edge] * width + on_slots[edge]
            count += 1
    for row in range(len(claims)):
        if claims[row] >= 0:
            keys[count] = row * width + claims[row]
            count += 1
    return _key_set(keys[:count], len(claims) * width, dense)


@numba.njit(cache=True)
def relay_vacancies(
    best: np.ndarray,
    groups: np.ndarray,
    slots: np.ndarray,
    starts: np.ndarray,
    mine: np.ndarray,
    width: int,
    claimed: np.ndarray,
    vouched_edges: np.ndarray,
    vouched_rows: np.ndarray,
    vouched_slots: np.ndarray,
    heard_hops: np.ndarray,
    hop_limit: int,
    dense: bool,
) -> tuple[np.ndarray, np.ndarray]:
    """``claims._vacancies``' result: each robot's vacancy (m, NaN: none) and its hops:
    its ``best`` free slot (0 hops), else the nearest vacancy vouched to it (edge
    ``vouched_edges[k]``, ``heard_hops`` hops from whoever checked it; the first of equally
    near ones) that travelled fewer than ``hop_limit`` hops and that nobody claims so."""
    count = len(best)
    points = np.full((count, 2), np.nan)
    hops = np.zeros(count, dtype=np.int64)
    for row in range(count):
        if best[row] >= 0:
            points[row, 0], points[row, 1] = _point(slots, starts, groups[row], best[row])
    nearest = np.full(count, np.inf)
    chosen = np.full(count, -1, dtype=np.int64)
    for k in range(len(vouched_edges)):
        owner, slot = vouched_rows[k], vouched_slots[k]
        if heard_hops[vouched_edges[k]] + 1 >= hop_limit or best[owner] >= 0:
            continue
        if _has(claimed, owner * width + slot, dense):
            continue
        x, y = _point(slots, starts, groups[owner], slot)
        distance = _distance(mine[owner, 0], mine[owner, 1], x, y)
        if chosen[owner] < 0 or _before(distance, nearest[owner]):
            nearest[owner], chosen[owner] = distance, k
    for row in range(count):
        k = chosen[row]
        if k >= 0:
            points[row, 0], points[row, 1] = _point(slots, starts, groups[row], vouched_slots[k])
            hops[row] = heard_hops[vouched_edges[k]] + 1
    return points, hops


@numba.njit(cache=True)
def claim_round_padded(
    positions: np.ndarray,
    robots: np.ndarray,
    groups: np.ndarray,
    current: np.ndarray,
    slots: np.ndarray,
    starts: np.ndarray,
    sizes: np.ndarray,
    tolerances: np.ndarray,
    padded: np.ndarray,
    receivers: np.ndarray,
    senders: np.ndarray,
    points: np.ndarray,
    distances: np.ndarray,
    heard_positions: np.ndarray,
    proposals: np.ndarray,
    vacancies: np.ndarray,
    vacancy_hops: np.ndarray,
    relayed: bool,
    previous: np.ndarray,
    steady: np.ndarray,
    verify: float,
    candidates: int,
    swap_gain: float,
    hop_limit: int,
):
    """``claims.claim_round`` over a book of padded patterns (``SlotBook.padded``), the
    kernels above in the order the module calls them, without handing the arrays between
    them back to Python. Returns False (and empty arrays) if a heard point lies exactly as
    near two slots of its pattern (the KD-tree's choice then; ``match_padded``), else True
    and the round's claims, proposals, vacancies, their hops and the unclaimed robots'
    nearest slots (``claims.ClaimRound``). ``vacancies`` (E, 2) or (0, 2); ``relayed``:
    whether the heard vacancies carry their hops; ``steady`` (R,) or (0,): none."""
    width = padded.shape[1]
    count = len(robots)
    rows = np.full(len(positions), -1, dtype=np.int64)
    rows[robots] = np.arange(count)
    edges, claimed_count, first, direct, where, pattern = heard_points(
        receivers, senders, points, vacancies, rows, groups
    )
    matched = match_padded(padded, sizes, tolerances, where, pattern)
    none = np.zeros(0, dtype=np.int64)
    if np.any(matched == TIED):
        return False, none, none, np.zeros((0, 2)), none, none
    (
        on_rows,
        on_receivers,
        on_senders,
        on_slots,
        on_distances,
        on_positions,
        on_proposals,
        vouched_edges,
        vouched_rows,
        vouched_slots,
    ) = heard_slots(
        edges,
        claimed_count,
        first,
        direct,
        matched,
        rows,
        receivers,
        senders,
        distances,
        heard_positions,
        proposals,
    )
    mine = np.empty((count, 2))
    for row in range(count):
        mine[row, 0], mine[row, 1] = positions[robots[row], 0], positions[robots[row], 1]
    table_distance, table_slot = nearest_table(mine, padded, groups)
    claims, keep, held, held_keys, blocked, claimed, vouched = settle_claims(
        positions,
        robots,
        groups,
        current,
        slots,
        starts,
        sizes,
        width,
        on_rows,
        on_receivers,
        on_senders,
        on_slots,
        on_distances,
        vouched_rows,
        vouched_slots,
        verify,
        True,
    )
    moving = ~keep
    if np.any(moving):
        looking = np.flatnonzero(moving)
        k = np.minimum(sizes[groups[looking]], candidates)
        best, gap = first_allowed(
            table_distance,
            table_slot,
            looking,
            looking,
            k,
            4,
            sizes,
            groups,
            width,
            verify,
            vouched,
            claimed,
            blocked,
            True,
            True,
        )
        vouched_nearer(
            best, gap, looking, mine, groups, slots, starts, width, vouched, claimed, True
        )
        taken = np.flatnonzero(best < 0)
        if len(taken):
            disputed, _ = first_allowed(
                table_distance,
                table_slot,
                looking[taken],
                looking[taken],
                k[taken],
                4,
                sizes,
                groups,
                width,
                verify,
                vouched,
                claimed,
                blocked,
                False,
                True,
            )
            best[taken] = disputed
        claims[looking] = best
        ahead = searchers_ahead(
            claims,
            moving,
            rows,
            mine,
            groups,
            slots,
            starts,
            width,
            on_rows,
            on_slots,
            on_distances,
            on_positions,
            receivers,
            points,
            heard_positions,
            True,
        )
        herd, rivals = herd_rivals(moving & held, held_keys, blocked, claims, ahead, True)
        if len(herd):
            k = np.minimum(sizes[groups[herd]], 4 * candidates)
            pick_rivals(
                claims,
                herd,
                rivals,
                table_distance,
                table_slot,
                herd,
                k,
                width,
                verify,
                vouched,
                claimed,
                True,
            )
    for row in range(len(steady)):
        keep[row] = keep[row] and steady[row]
    claims, proposed = swap(
        claims,
        keep,
        previous,
        groups,
        slots,
        starts,
        sizes,
        width,
        positions,
        claimed,
        on_rows,
        on_receivers,
        on_senders,
        on_slots,
        on_positions,
        on_proposals,
        swap_gain,
        True,
    )
    hidden = vacancy_claims(on_rows, on_slots, on_distances, claims, width, verify, True)
    everyone = np.arange(count)
    free, _ = first_allowed(
        table_distance,
        table_slot,
        everyone,
        everyone,
        np.minimum(sizes[groups], candidates),
        4,
        sizes,
        groups,
        width,
        verify,
        np.zeros(count * width, dtype=np.int64),
        hidden,
        hidden,
        True,
        True,
    )
    found, hops = relay_vacancies(
        free,
        groups,
        slots,
        starts,
        mine,
        width,
        hidden,
        vouched_edges if relayed else none,
        vouched_rows,
        vouched_slots,
        vacancy_hops,
        hop_limit,
        True,
    )
    nearest = np.full(count, -1, dtype=np.int64)
    for row in range(count):
        if claims[row] < 0:
            nearest[row] = table_slot[row, 0]
    return True, claims, proposed, found, hops, nearest


@numba.njit(cache=True)
def held_copies(holding: np.ndarray, pattern_of: np.ndarray) -> np.ndarray:
    """The pattern copies the robots ``holding`` hold, each once, ascending
    (``np.unique(pattern_of[holding])`` in one compiled call)."""
    held = np.sort(pattern_of[holding])
    distinct = np.empty(len(held), dtype=pattern_of.dtype)
    count = 0
    for value in held:
        if count == 0 or value != distinct[count - 1]:
            distinct[count] = value
            count += 1
    return distinct[:count]


@numba.njit(cache=True)
def claim_holders(
    holding: np.ndarray,
    pattern_of: np.ndarray,
    ids: np.ndarray,
    pattern_before: np.ndarray,
    claim_before: np.ndarray,
    claim: np.ndarray,
    swap_with: np.ndarray,
):
    """The controller's input to a claim round (``SwarmController._claim_all``): the robots
    ``holding`` a pattern copy among ``ids`` (ascending), the row of their copy in ``ids``,
    their claims, whom they last proposed to, and whether they held the same copy and
    claim through the last round."""
    robots = np.empty(len(holding), dtype=np.int64)
    count = 0
    for robot in range(len(holding)):
        if holding[robot] and len(ids):
            at = min(np.searchsorted(ids, pattern_of[robot]), len(ids) - 1)
            if ids[at] == pattern_of[robot]:
                robots[count] = robot
                count += 1
    robots = robots[:count]
    groups = np.searchsorted(ids, pattern_of[robots])
    steady = np.empty(count, dtype=np.bool_)
    for row in range(count):
        robot = robots[row]
        same_copy = pattern_before[robot] == pattern_of[robot]
        steady[row] = same_copy and claim_before[robot] == claim[robot]
    return robots, groups, claim[robots], swap_with[robots], steady


@numba.njit(cache=True)
def keep_claims(
    robots: np.ndarray,
    groups: np.ndarray,
    slots: np.ndarray,
    starts: np.ndarray,
    positions: np.ndarray,
    claims: np.ndarray,
    proposals: np.ndarray,
    vacancies: np.ndarray,
    hops: np.ndarray,
    nearest: np.ndarray,
    claim: np.ndarray,
    swap_with: np.ndarray,
    vacancy: np.ndarray,
    vacancy_hops: np.ndarray,
    steering_to: np.ndarray,
    claim_distance: np.ndarray,
) -> None:
    """The controller's state after a claim round (``SwarmController._claim_all``), in
    place: each robot's claim, proposal and vacancy; it steers to its claimed slot, else
    to its nearest (Eq. 20); its distance (m) to its claimed slot (to slot 0 unclaimed)."""
    for row in range(len(robots)):
        robot, pattern, slot = robots[row], groups[row], claims[row]
        claim[robot], swap_with[robot] = slot, proposals[row]
        vacancy[robot, 0], vacancy[robot, 1] = vacancies[row, 0], vacancies[row, 1]
        vacancy_hops[robot] = hops[row]
        x, y = _point(slots, starts, pattern, slot if slot >= 0 else nearest[row])
        steering_to[robot, 0], steering_to[robot, 1] = x, y
        x, y = _point(slots, starts, pattern, max(slot, 0))
        claim_distance[robot] = _distance(positions[robot, 0], positions[robot, 1], x, y)


@numba.njit(cache=True)
def claimed_points(
    robots: np.ndarray,
    pattern_of: np.ndarray,
    claim: np.ndarray,
    ids: np.ndarray,
    starts: np.ndarray,
    sizes: np.ndarray,
    table: np.ndarray,
) -> np.ndarray:
    """The position (m) of each robot's claimed slot on the copy it holds (NaN: none), from
    every copy's slots stacked in ``table`` (copies ``ids`` ascending, their first rows
    ``starts`` and ``sizes``; a claim past the end is its copy's last slot)."""
    points = np.full((len(robots), 2), np.nan)
    for row in range(len(robots)):
        robot = robots[row]
        held, slot = pattern_of[robot], claim[robot]
        if held < 0 or slot < 0:
            continue
        at = np.searchsorted(ids, held)
        if at >= len(ids):
            raise IndexError("a robot holds a pattern copy the controller does not know")
        if sizes[at] > 0:
            source = starts[at] + min(slot, sizes[at] - 1)
            points[row, 0], points[row, 1] = table[source, 0], table[source, 1]
    return points
