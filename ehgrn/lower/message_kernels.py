"""Compiled passes of the message round (``lower/messages.py``, ``lower/controller.py``).

Each kernel does in one or two passes over the edges what the vectorised code did with a
chain of small array operations (sort, run starts, first row per group, scatter), with the
same results: the same rows win the same ties (the earliest row among equal keys, as a
stable sort puts first) and entries come out in the same order. Pure functions over plain
arrays; edge k of an inbox carries row ``rows[k]`` of each broadcast table.
"""

from __future__ import annotations

import numba
import numpy as np

NOBODY = -1


@numba.njit(cache=True)
def election_round(
    leader,
    stamp,
    hop,
    parent,
    receivers,
    senders,
    rows,
    heard_leader,
    heard_stamp,
    heard_hop,
    organising,
    active,
    now,
    oldest,
    latency,
):
    """One leader-election round in place (``Election.step``). Candidates per robot, in
    this order: its own row, the heartbeats it heard (inbox order; one hop further, parent =
    the sender), its own claim to lead (organising and working). A row counts if it names
    another robot as leader, the robot works, and its heartbeat is no older than ``oldest``
    (``now - memory``) less ``latency`` per hop. The best is the smallest (leader, hop,
    parent named, -stamp, parent), the first of equals winning. "Parent named" is what the
    array code's "switch from the current parent" computed: it compared with the parent
    after resetting it to NOBODY, so a row naming any parent ranks after one naming none
    (the known bug of ``test_the_tree_keeps_its_parent_among_equal_hops``, kept here)."""
    count = len(leader)
    best_leader = np.full(count, NOBODY, dtype=np.int64)
    best_hop = np.zeros(count, dtype=np.int64)
    best_stamp = np.full(count, -np.inf)
    best_parent = np.full(count, NOBODY, dtype=np.int64)
    found = np.zeros(count, dtype=np.bool_)
    for candidate in range(count + len(receivers) + count):
        if candidate < count:
            robot = candidate
            row_leader, row_stamp = np.int64(leader[robot]), np.float64(stamp[robot])
            row_hop, row_parent = np.int64(hop[robot]), np.int64(parent[robot])
        elif candidate < count + len(receivers):
            edge = candidate - count
            robot, row = receivers[edge], rows[edge]
            row_leader, row_stamp = np.int64(heard_leader[row]), np.float64(heard_stamp[row])
            row_hop, row_parent = np.int64(heard_hop[row]) + 1, np.int64(senders[edge])
        else:
            robot = candidate - count - len(receivers)
            if not (organising[robot] and active[robot]):
                continue
            row_leader, row_stamp, row_hop, row_parent = robot, now, 0, NOBODY
        if candidate < count + len(receivers):
            if row_leader < 0 or row_leader == robot or not active[robot]:
                continue
            if not row_stamp >= oldest - row_hop * latency - 1e-9:
                continue
        if found[robot]:
            held_switch = best_parent[robot] != NOBODY
            row_switch = row_parent != NOBODY
            if row_leader != best_leader[robot]:
                better = row_leader < best_leader[robot]
            elif row_hop != best_hop[robot]:
                better = row_hop < best_hop[robot]
            elif row_switch != held_switch:
                better = not row_switch
            elif row_stamp != best_stamp[robot]:
                better = row_stamp > best_stamp[robot]
            else:
                better = row_parent < best_parent[robot]
            if not better:
                continue
        found[robot] = True
        best_leader[robot], best_hop[robot] = row_leader, row_hop
        best_stamp[robot], best_parent[robot] = row_stamp, row_parent
    leader[:] = best_leader
    stamp[:] = best_stamp
    hop[:] = best_hop
    parent[:] = best_parent


@numba.njit(cache=True, inline="always")
def _stable_by(robots, edges, count):
    """``edges`` in a stable order by ``robots[edge]`` (ids 0..count-1): a counting sort."""
    tally = np.zeros(count + 1, dtype=np.int64)
    for edge in edges:
        tally[robots[edge] + 1] += 1
    for robot in range(count):
        tally[robot + 1] += tally[robot]
    ordered = np.empty(len(edges), dtype=np.int64)
    for edge in edges:
        ordered[tally[robots[edge]]] = edge
        tally[robots[edge]] += 1
    return ordered


@numba.njit(cache=True)
def same_words(first, second):
    """Whether two 1-D arrays of one length of unsigned words hold the same words: the
    differences (xor) of a block of 4096 words or-ed together, and no further block once one
    differs. Each block is a slice looped over from 0 to its length, which the compiler
    vectorises; a loop bounded by ``min(start + 4096, len(first))`` it did not (15 against 140
    us on 38000 words out of cache: ``tools/bench_same_bits.py``)."""
    start = 0
    while start < len(first):
        stop = min(start + 4096, len(first))
        first_block, second_block = first[start:stop], second[start:stop]
        difference = np.uint64(0)
        for index in range(len(first_block)):
            difference |= first_block[index] ^ second_block[index]
        if difference:
            return False
        start = stop
    return True


@numba.njit(cache=True)
def memory_plan(
    receivers,
    senders,
    count,
    old_receivers,
    old_senders,
    old_heard,
    now,
    oldest,
    new_receivers,
    new_senders,
    heard,
    source,
):
    """The neighbour memory after one round (``NeighbourMemory.update``): per (receiver,
    sender) key the round's first message replaces what was remembered, entries stay in key
    order, and an entry heard before ``oldest`` s is dropped. Writes the new receivers,
    senders, heard times and each entry's source (an edge k >= 0 of the inbox, or ``-1 - i``
    for remembered entry i) into the first entries of the last four arrays (room for every
    edge and every remembered entry); returns how many entries there are."""
    edges = len(receivers)
    # stable sort of the edges by (receiver, sender): by sender, then by receiver
    order = _stable_by(receivers, _stable_by(senders, np.arange(edges), count), count)
    kept, position, old = 0, 0, 0
    new_key, old_key = np.int64(0), np.int64(0)
    while position < edges or old < len(old_receivers):
        if position < edges:
            edge = order[position]
            new_key = receivers[edge] * count + senders[edge]
        if old < len(old_receivers):
            old_key = old_receivers[old] * count + old_senders[old]
        if position < edges and (old >= len(old_receivers) or new_key <= old_key):
            if old < len(old_receivers) and new_key == old_key:
                old += 1  # replaced
            position += 1
            while position < edges:  # later messages with the same key are not taken
                later = order[position]
                if receivers[later] * count + senders[later] != new_key:
                    break
                position += 1
            if now >= oldest:
                new_receivers[kept], new_senders[kept] = receivers[edge], senders[edge]
                heard[kept], source[kept] = now, edge
                kept += 1
        else:
            if old_heard[old] >= oldest:
                new_receivers[kept], new_senders[kept] = old_receivers[old], old_senders[old]
                heard[kept], source[kept] = old_heard[old], -1 - old
                kept += 1
            old += 1
    return kept


@numba.njit(cache=True)
def merge_column(out, table, rows, old, source):
    """Entry j of ``out`` from the broadcast ``table[rows[source[j]]]`` where
    ``source[j] >= 0``, else from remembered entry ``old[-1 - source[j]]`` (1-D fields)."""
    for entry in range(len(source)):
        from_edge = source[entry]
        if from_edge >= 0:
            out[entry] = table[rows[from_edge]]
        else:
            out[entry] = old[-1 - from_edge]


@numba.njit(cache=True)
def merge_rows(out, table, rows, old, source):
    """``merge_column`` for 2-D fields (a row per entry)."""
    for entry in range(len(source)):
        from_edge = source[entry]
        if from_edge >= 0:
            row = rows[from_edge]
            for column in range(out.shape[1]):
                out[entry, column] = table[row, column]
        else:
            for column in range(out.shape[1]):
                out[entry, column] = old[-1 - from_edge, column]


@numba.njit(cache=True)
def merge_known_sightings(stamps, positions, receivers, rows, starts, items, heard, where):
    """Sparse ``merge_sightings``: each receiver keeps, per item, the freshest sighting among
    its own and the known entries of the rows it heard (a tie keeps the earlier: its own,
    then the first edge)."""
    for edge in range(len(receivers)):
        robot, row = receivers[edge], rows[edge]
        for known in range(starts[row], starts[row + 1]):
            item = items[known]
            if heard[known] > stamps[robot, item]:
                stamps[robot, item] = heard[known]
                positions[robot, item, 0] = where[known, 0]
                positions[robot, item, 1] = where[known, 1]


@numba.njit(cache=True)
def merge_dense_sightings(stamps, positions, receivers, rows, table, position_rows, where):
    """Dense ``merge_sightings``: as ``merge_known_sightings`` over (M, K) stamp tables
    (``where``: (M, K, 2) positions read at ``position_rows``)."""
    for edge in range(len(receivers)):
        robot, row = receivers[edge], rows[edge]
        for item in range(table.shape[1]):
            if table[row, item] > stamps[robot, item]:
                stamps[robot, item] = table[row, item]
                positions[robot, item, 0] = where[position_rows[edge], item, 0]
                positions[robot, item, 1] = where[position_rows[edge], item, 1]


@numba.njit(cache=True)
def count_known(stamps, starts):
    """Where each row's known entries (finite or +inf stamp) of a sightings table (M, K)
    start, into ``starts`` (M + 1); returns how many there are."""
    starts[0] = 0
    for robot in range(stamps.shape[0]):
        known = 0
        for item in range(stamps.shape[1]):
            if stamps[robot, item] > -np.inf:
                known += 1
        starts[robot + 1] = starts[robot] + known
    return starts[stamps.shape[0]]


@numba.njit(cache=True)
def gather_known(stamps, positions, items, known_stamps, known_positions):
    """The known entries of a sightings table (M, K) and its positions (M, K, 2), row by
    row in item order, into ``items``, ``known_stamps`` and ``known_positions``."""
    at = 0
    for robot in range(stamps.shape[0]):
        for item in range(stamps.shape[1]):
            if stamps[robot, item] > -np.inf:
                items[at] = item
                known_stamps[at] = stamps[robot, item]
                known_positions[at, 0] = positions[robot, item, 0]
                known_positions[at, 1] = positions[robot, item, 1]
                at += 1


@numba.njit(cache=True)
def newest_versions(
    receivers,
    rows,
    offered,
    offered_stamps,
    ids,
    leaders,
    active,
    held_stamps,
    robots,
    versions,
    stamps,
):
    """``SwarmController._adopt_patterns``: per working receiver, the newest offered pattern
    version among the known ones (``ids`` ascending, their ``leaders``; ties: the smaller
    leader, then the first edge; a NaN stamp last), kept only if newer than the one it
    holds. Writes (robots ascending, versions, stamps) into the first entries of the last
    three arrays (one entry per robot) and returns how many there are."""
    count = len(active)
    best = np.full(count, -1, dtype=np.int64)
    best_stamp = np.empty(count)
    best_leader = np.empty(count, dtype=np.int64)
    searched, looked_up, where = False, 0, 0  # the last version searched for in ids (most
    # edges offer the one before them again)
    for edge in range(len(receivers)):
        robot, row = receivers[edge], rows[edge]
        if not active[robot] or len(ids) == 0:
            continue
        version = offered[row]
        if not searched or version != looked_up:
            where = min(np.searchsorted(ids, version), len(ids) - 1)
            searched, looked_up = True, version
        if ids[where] != version:
            continue
        stamp, leader = offered_stamps[row], leaders[where]
        if best[robot] >= 0:
            held = best_stamp[robot]
            if np.isnan(stamp) != np.isnan(held):
                if np.isnan(stamp):
                    continue  # a NaN stamp comes last
            elif stamp != held and not np.isnan(stamp):
                if not stamp > held:
                    continue
            elif not leader < best_leader[robot]:
                continue
        best[robot], best_stamp[robot], best_leader[robot] = version, stamp, leader
    taken = 0
    for robot in range(count):
        if best[robot] >= 0 and best_stamp[robot] > held_stamps[robot]:
            robots[taken], versions[taken], stamps[taken] = robot, best[robot], best_stamp[robot]
            taken += 1
    return taken


@numba.njit(cache=True)
def subtree_sums(
    receivers, heard, parents, leaders, subtrees, leader, active, recent_since, subtree
):
    """The convergecast (``messages.subtree_counts``), into ``subtree``: each working
    robot's one plus the counts its remembered children (naming it parent under its leader,
    heard since ``recent_since`` s) reported, in memory order."""
    for robot in range(len(active)):
        subtree[robot] = 1.0 if active[robot] else 0.0
    for entry in range(len(receivers)):
        robot = receivers[entry]
        if (
            parents[entry] == robot
            and leaders[entry] == leader[robot]
            and leader[robot] >= 0
            and heard[entry] >= recent_since
        ):
            subtree[robot] += subtrees[entry]
    for robot in range(len(active)):
        if not active[robot]:
            subtree[robot] = 0.0


@numba.njit(cache=True)
def settle_counts(subtree, previous, steady_rounds, settle_rounds, robot_count_estimate):
    """Count each robot's rounds with an unchanged subtree count (``subtree`` against
    ``previous``; a change restarts at 0) in ``steady_rounds``, and take the count as the
    robot's swarm-size estimate once it held for ``settle_rounds`` rounds (in place)."""
    for robot in range(len(subtree)):
        if subtree[robot] == previous[robot]:
            steady_rounds[robot] += 1
        else:
            steady_rounds[robot] = 0
        if steady_rounds[robot] >= settle_rounds:
            robot_count_estimate[robot] = subtree[robot]


@numba.njit(cache=True)
def record_sightings(observers, items, positions, stamps, estimates, now):
    """A robot's own sightings into its tables (in place): observer ``observers[k]`` saw
    item ``items[k]`` at ``positions[k]`` (m) at time ``now`` (s); the last of repeated
    pairs wins, as a fancy-indexed assignment."""
    for k in range(len(observers)):
        robot, item = observers[k], items[k]
        stamps[robot, item] = now
        estimates[robot, item, 0] = positions[k, 0]
        estimates[robot, item, 1] = positions[k, 1]


@numba.njit(cache=True)
def organisers(active, observers):
    """The working robots among ``observers`` (the robots that see a target), as a mask."""
    organising = np.zeros(len(active), dtype=np.bool_)
    for robot in observers:
        organising[robot] = active[robot]
    return organising


@numba.njit(cache=True)
def leaders_of(organising, leader, robot_count_estimate):
    """The robots (ascending) that organise, lead themselves and know their swarm's size."""
    chosen = np.empty(len(organising), dtype=np.int64)
    count = 0
    for robot in range(len(organising)):
        if organising[robot] and leader[robot] == robot and robot_count_estimate[robot] > 0:
            chosen[count] = robot
            count += 1
    return chosen[:count]
