"""What a robot does with its inbox: information that travels one radio hop per round.

Every control step is one message round: each working robot broadcasts one bounded message
(its outbox row), the radio delivers what survives loss and latency, and each robot merges
what it received into its own state. Nothing here sees more than a robot's own state and
the edges (sender, receiver) of the messages that actually arrived; nothing is combined
over a radio component in one step.

A message holds (no list of robot ids, whatever the swarm's size):

- the sender's position estimate and whether it is organising;
- its sightings table: per target and obstacle id, the freshest position estimate it knows
  and the time of that sighting (size = the scene's targets + obstacles);
- leader election and a spanning tree for the robot count: the smallest organiser id it
  knows (``leader``), that leader's heartbeat time, its hop count, its parent and the robot
  count of its subtree (a convergecast: a robot's subtree is one plus the latest subtree
  counts its children reported);
- the pattern it holds by version (id and generation time); the version stands for the
  curve's inputs (targets, obstacles, robot count), from which a receiver regenerates the
  same curve (the simulation shares the regenerated result instead of computing it again);
- its slot claim: the claimed slot's position and its distance to it (``lower/claims.py``).

Frames: every position is a world-frame estimate made from the robot's own noisy pose
estimate (the "global localisation" model, e.g. an overhead tracker or odometry with
corrections); robots share one clock.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

NOBODY = -1


@dataclass(frozen=True)
class Detections:
    """Sparse detections: robot ``observers[k]`` sensed item ``items[k]`` at ``positions[k]``
    (a world-frame estimate, m). ``count`` is the number of distinct items that exist."""

    observers: NDArray[np.int64]
    items: NDArray[np.int64]
    positions: NDArray  # (E, 2)
    count: int

    @classmethod
    def none(cls, count: int = 0) -> Detections:
        empty = np.zeros(0, dtype=np.int64)
        return cls(empty, empty.copy(), np.zeros((0, 2)), count)

    def __len__(self) -> int:
        return len(self.observers)


class GatheredFields(Mapping[str, NDArray]):
    """Per-edge message fields read from the broadcast rows: field ``name`` on edge k is
    ``outbox[name][rows[k]]``, copied out per edge only when first asked for (a reader that
    needs a wide field on a few edges reads it through ``outbox`` and ``rows``)."""

    def __init__(self, outbox: Mapping[str, NDArray], rows: NDArray[np.int64]) -> None:
        self.outbox, self.rows = outbox, rows
        self._gathered: dict[str, NDArray] = {}

    def __getitem__(self, name: str) -> NDArray:
        if name not in self._gathered:
            self._gathered[name] = self.outbox[name][self.rows]
        return self._gathered[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self.outbox)

    def __len__(self) -> int:
        return len(self.outbox)


def _rows_of(fields: Mapping[str, NDArray], name: str) -> tuple[NDArray, NDArray[np.int64]]:
    """Field ``name`` as (table, rows): edge k carries ``table[rows[k]]``."""
    if isinstance(fields, GatheredFields):
        return fields.outbox[name], fields.rows
    table = fields[name]
    return table, np.arange(len(table))


@dataclass(frozen=True)
class Inbox:
    """The messages that arrived this round: edge k went from ``senders[k]`` to
    ``receivers[k]`` and carried the sender's outbox row ``fields[name][k]``."""

    senders: NDArray[np.int64]
    receivers: NDArray[np.int64]
    fields: Mapping[str, NDArray] = field(default_factory=dict)

    @classmethod
    def empty(cls) -> Inbox:
        none = np.zeros(0, dtype=np.int64)
        return cls(none, none.copy(), {})

    def __len__(self) -> int:
        return len(self.senders)


def run_starts(ordered: NDArray) -> NDArray[np.int64]:
    """Where each run of equal values starts in the sorted array ``ordered`` (what
    ``np.unique(ordered, return_index=True)`` gives for it, without sorting again)."""
    if len(ordered) == 0:
        return np.zeros(0, dtype=np.int64)
    return np.flatnonzero(np.concatenate([[True], ordered[1:] != ordered[:-1]]))


#: Rows from which ``first_per_group`` filters key by key instead of sorting (measured: the
#: two cross between 500 and 1000 rows).
SORT_BELOW = 512


def first_per_group(groups: NDArray[np.int64], *keys: NDArray) -> NDArray[np.int64]:
    """Index of the best row of each group: rows sorted by ``keys`` (first key most
    significant, ascending, NaN last), the first row of every distinct group value; in
    ascending group order.

    The rows ``np.lexsort`` on (groups, *keys) puts first. From ``SORT_BELOW`` rows on they
    are found without a sort (a multi-key sort costs tens of ms on 20 000 rows): key by key,
    each group keeps only its rows at the group's minimum (one ``minimum.at`` per key over
    a table indexed by group), then the earliest row."""
    count = len(groups)
    if count == 0:
        return np.zeros(0, dtype=np.int64)
    if count < SORT_BELOW:
        order = np.lexsort((*reversed(keys), groups))
        return order[run_starts(groups[order])]
    low, high = int(groups.min()), int(groups.max())
    if low >= 0 and high < 4 * count + 1024:
        slots, size = groups, high + 1
    else:  # sparse or negative group values: number them densely, in ascending order
        values, slots = np.unique(groups, return_inverse=True)
        size = len(values)
    rows = np.arange(count)
    for key in keys:
        if len(rows) == 0:
            break
        slot, value = slots[rows], key[rows]
        if value.dtype.kind == "f":
            best = np.full(size, np.nan)
            np.fmin.at(best, slot, value)
            at = best[slot]
            rows = rows[(value == at) | np.isnan(at)]
        else:
            value = value.astype(np.int64, copy=False)
            best = np.full(size, np.iinfo(np.int64).max)
            np.minimum.at(best, slot, value)
            rows = rows[value == best[slot]]
    first = np.full(size, count)
    np.minimum.at(first, slots[rows], rows)
    return first[first < count]


#: Sightings tables up to this many cells first check whether any message can be news (two
#: passes over the tables; worth it for a small swarm that sees every item itself, not for
#: thousands of robots that each know a few of hundreds of targets).
QUICK_CHECK_CELLS = 1 << 14


@dataclass(frozen=True)
class KnownSightings:
    """A broadcast's sightings table (M robots x K items) as its known entries only (those
    with a finite stamp): entries ``starts[r]:starts[r + 1]`` are robot r's, in item order.
    One pass over the table builds it, where a copy of the table would be N x K (30 MB a
    round at 5000 robots and 250 targets, while each robot knows a few)."""

    starts: NDArray[np.int64]  # (M + 1,)
    items: NDArray[np.int64]  # (known,)
    stamps: NDArray  # (known,) s
    positions: NDArray  # (known, 2) m

    @classmethod
    def of(cls, stamps: NDArray, positions: NDArray) -> KnownSightings:
        """From ``stamps`` (M, K) s (-inf: unknown) and ``positions`` (M, K, 2) m."""
        rows, items = np.nonzero(stamps > -np.inf)
        starts = np.zeros(len(stamps) + 1, dtype=np.int64)
        np.cumsum(np.bincount(rows, minlength=len(stamps)), out=starts[1:])
        return cls(starts, items, stamps[rows, items], positions[rows, items])

    @classmethod
    def stack(cls, parts: Sequence[KnownSightings]) -> KnownSightings:
        """Several broadcasts' tables one after the other (rows renumbered in order)."""
        offsets = np.cumsum([0, *(int(part.starts[-1]) for part in parts[:-1])])
        return cls(
            np.concatenate(
                [parts[0].starts[:1]]
                + [part.starts[1:] + offset for part, offset in zip(parts, offsets, strict=True)]
            ),
            np.concatenate([part.items for part in parts]),
            np.concatenate([part.stamps for part in parts]),
            np.concatenate([part.positions for part in parts]),
        )

    def __len__(self) -> int:
        return len(self.starts) - 1


def merge_sightings(
    stamps: NDArray,
    positions: NDArray,
    inbox: Inbox,
    stamp_key: str,
    position_key: str | None = None,
) -> None:
    """Keep, per robot and item, the freshest sighting among its own and its inbox (in
    place). ``stamps`` (N, K) s (-inf: unknown), ``positions`` (N, K, 2) m. The inbox field
    ``stamp_key`` is either a dense (M, K) stamp table, its positions under
    ``position_key``, or ``KnownSightings`` (positions included)."""
    if len(inbox) == 0 or stamps.shape[1] == 0:
        return
    table, rows = _rows_of(inbox.fields, stamp_key)  # (M, K) or KnownSightings, (E,)
    sparse = isinstance(table, KnownSightings)
    if stamps.size <= QUICK_CHECK_CELLS:
        newest = table.stamps.max(initial=-np.inf) if sparse else table.max(axis=0)
        if np.all(newest <= stamps.min(axis=0)):
            return  # no message can be fresher than what every robot holds (a swarm in sight)
    # only the items a sender knows (a finite stamp) can be news: expand those per edge,
    # in (edge, item) order
    if sparse:
        first_known = table.starts[:-1]
        per_row, known_item = np.diff(table.starts), table.items
    else:
        known_row, known_item = np.nonzero(table > -np.inf)
        per_row = np.bincount(known_row, minlength=len(table))
        first_known = np.cumsum(per_row) - per_row
    per_edge = per_row[rows]
    edge = np.repeat(np.arange(len(rows)), per_edge)
    start = np.cumsum(per_edge) - per_edge
    known = first_known[rows][edge] + np.arange(len(edge)) - start[edge]
    item = known_item[known]
    heard = table.stamps[known] if sparse else table[rows[edge], item]
    news = heard > stamps[inbox.receivers[edge], item]
    edge, item, heard, known = edge[news], item[news], heard[news], known[news]
    if len(edge) == 0:
        return
    receiver = inbox.receivers[edge]
    best = first_per_group(receiver * stamps.shape[1] + item, -heard)
    edge, item, receiver, known = edge[best], item[best], receiver[best], known[best]
    stamps[receiver, item] = heard[best]
    if sparse:
        positions[receiver, item] = table.positions[known]
        return
    where, position_rows = _rows_of(inbox.fields, position_key)
    positions[receiver, item] = where[position_rows[edge], item]


def _key_order(
    receivers: NDArray[np.int64], senders: NDArray[np.int64], count: int
) -> NDArray[np.int64]:
    """``np.argsort(receivers * count + senders, kind="stable")``: for ids below 2^16, two
    stable radix passes (by sender, then by receiver), five times faster on 19 000 edges."""
    if count > 1 << 16:
        return np.argsort(receivers * count + senders, kind="stable")
    by_sender = np.argsort(senders.astype(np.uint16), kind="stable")
    return by_sender[np.argsort(receivers.astype(np.uint16)[by_sender], kind="stable")]


class NeighbourMemory:
    """Each robot's memory of the last message it heard from each neighbour (soft state).

    Entries are keyed by (receiver, sender), replaced by a newer message from the same
    sender and forgotten ``memory`` seconds after they were heard. Size: one entry per
    radio edge, so O(N) with bounded neighbourhoods.
    """

    def __init__(self, robot_count: int, memory: float, names: tuple[str, ...]) -> None:
        self.robot_count, self.memory, self.names = robot_count, memory, names
        self.receivers = np.zeros(0, dtype=np.int64)
        self.senders = np.zeros(0, dtype=np.int64)
        self.heard = np.zeros(0)
        self.values: dict[str, NDArray] = {}

    def __len__(self) -> int:
        return len(self.receivers)

    def update(self, inbox: Inbox, now: float) -> None:
        if len(inbox):
            self._merge(inbox, now)
        fresh = self.heard >= now - self.memory - 1e-9
        if not fresh.all():
            self.receivers, self.senders, self.heard = (
                self.receivers[fresh],
                self.senders[fresh],
                self.heard[fresh],
            )
            self.values = {name: value[fresh] for name, value in self.values.items()}

    def _merge(self, inbox: Inbox, now: float) -> None:
        """Take the inbox in: per (receiver, sender) key the inbox's first message replaces
        what was remembered. Entries stay sorted by key; the remembered ones are sorted
        already, so only the inbox is sorted and the two are merged by ``searchsorted``."""
        keys = inbox.receivers * self.robot_count + inbox.senders
        order = _key_order(inbox.receivers, inbox.senders, self.robot_count)
        ordered = keys[order]
        starts = run_starts(ordered)
        new_rows, new_keys = order[starts], ordered[starts]
        old_keys = self.receivers * self.robot_count + self.senders
        if np.array_equal(old_keys, new_keys):  # the same neighbours heard as remembered
            kept = np.zeros(0, dtype=np.int64)
        else:
            where = np.minimum(np.searchsorted(new_keys, old_keys), len(new_keys) - 1)
            kept = np.flatnonzero(new_keys[where] != old_keys)
        if len(kept):
            kept_keys = old_keys[kept]
            at_new = np.arange(len(new_rows)) + np.searchsorted(kept_keys, new_keys)
            at_old = np.arange(len(kept)) + np.searchsorted(new_keys, kept_keys)

        def column(new: NDArray, old: NDArray | None) -> NDArray:
            if old is None or len(kept) == 0:
                return new
            merged = np.empty((len(new) + len(kept),) + new.shape[1:], np.result_type(new, old))
            merged[at_new] = new
            merged[at_old] = old[kept]
            return merged

        self.receivers = column(inbox.receivers[new_rows], self.receivers)
        self.senders = column(inbox.senders[new_rows], self.senders)
        self.heard = column(np.full(len(new_rows), now), self.heard)
        values, picked = {}, {}
        for name in self.names:
            table, rows = _rows_of(inbox.fields, name)
            if id(rows) not in picked:  # the fields of one broadcast share their rows
                picked[id(rows)] = (rows, rows[new_rows])
            values[name] = column(table[picked[id(rows)][1]], self.values.get(name))
        self.values = values

    def forget(self, robots: NDArray[np.bool_]) -> None:
        """Drop what stopped robots remember and what was heard from them."""
        keep = ~robots[self.receivers] & ~robots[self.senders]
        self.receivers, self.senders, self.heard = (
            self.receivers[keep],
            self.senders[keep],
            self.heard[keep],
        )
        self.values = {name: value[keep] for name, value in self.values.items()}


@dataclass
class Election:
    """Leader election by the smallest organiser id heard, with a heartbeat, and the BFS
    spanning tree it induces (hop count, parent) for the convergecast robot count."""

    leader: NDArray[np.int64]
    stamp: NDArray  # s, the leader's heartbeat time as last heard
    hop: NDArray[np.int64]
    parent: NDArray[np.int64]

    @classmethod
    def start(cls, count: int) -> Election:
        return cls(
            np.full(count, NOBODY, dtype=np.int64),
            np.full(count, -np.inf),
            np.zeros(count, dtype=np.int64),
            np.full(count, NOBODY, dtype=np.int64),
        )

    def step(
        self,
        inbox: Inbox,
        organising: NDArray[np.bool_],
        active: NDArray[np.bool_],
        now: float,
        memory: float,
        latency: float = 0.0,
    ) -> None:
        """One round: each robot keeps the best of its own claim to lead (if organising),
        what it held, and what it heard; the best is the smallest leader id heard within
        ``memory`` s (plus ``latency`` s per hop the heartbeat travelled: the radio's delay,
        so that a latency over ``memory`` does not cut the tree two hops out), then the
        fewest hops, then the current parent, then the freshest heartbeat. Its parent is
        the sender it came from."""
        count = len(self.leader)
        me = np.arange(count)
        rows = [(me, self.leader, self.stamp, self.hop, self.parent)]
        if len(inbox):
            rows.append(
                (
                    inbox.receivers,
                    inbox.fields["leader"],
                    inbox.fields["leader_stamp"],
                    inbox.fields["hop"] + 1,
                    inbox.senders,
                )
            )
        robot, leader, stamp, hop, parent = (
            np.concatenate(column) for column in zip(*rows, strict=True)
        )
        # a robot leads only while it organises: echoes of its own leadership are ignored
        valid = (leader >= 0) & (leader != robot) & (stamp >= now - memory - hop * latency - 1e-9)
        valid &= active[robot]
        leads = organising & active
        robot = np.concatenate([robot[valid], me[leads]])
        leader = np.concatenate([leader[valid], me[leads]])
        stamp = np.concatenate([stamp[valid], np.full(int(leads.sum()), now)])
        hop = np.concatenate([hop[valid], np.zeros(int(leads.sum()), dtype=np.int64)])
        parent = np.concatenate([parent[valid], np.full(int(leads.sum()), NOBODY)])
        self.leader[:] = NOBODY
        self.stamp[:] = -np.inf
        self.hop[:] = 0
        self.parent[:] = NOBODY
        # fewest hops, then the current parent (a lost message does not move the tree: the
        # robot's own row, heard within the memory, still names it), then the freshest
        switch = parent != self.parent[robot]
        # (leader, hop, switch) packed into one key of the same order (all three >= 0)
        ranked = (leader * (int(hop.max(initial=0)) + 1) + hop) * 2 + switch
        best = first_per_group(robot, ranked, -stamp, parent)
        chosen = robot[best]
        self.leader[chosen] = leader[best]
        self.stamp[chosen] = stamp[best]
        self.hop[chosen] = hop[best]
        self.parent[chosen] = parent[best]


def subtree_counts(
    memory: NeighbourMemory,
    leader: NDArray[np.int64],
    active: NDArray[np.bool_],
    now: float,
    recent: float,
) -> NDArray:
    """The convergecast: each working robot's subtree count, one plus the latest counts
    reported by the neighbours that named it as parent under the same leader and were
    heard within ``recent`` s (a child that moved out of range stops counting soon)."""
    count = len(leader)
    subtree = active.astype(float)
    if len(memory) == 0:
        return subtree
    receivers = memory.receivers
    child = (memory.values["parent"] == receivers) & (memory.values["leader"] == leader[receivers])
    child &= (leader[receivers] >= 0) & (memory.heard >= now - recent - 1e-9)
    np.add.at(subtree, receivers[child], memory.values["subtree"][child])
    return np.where(active, subtree, 0.0)[:count]
