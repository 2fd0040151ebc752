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

from ehgrn.lower.message_kernels import (
    count_known,
    election_round,
    gather_known,
    memory_plan,
    merge_column,
    merge_dense_sightings,
    merge_known_sightings,
    merge_rows,
    same_words,
    subtree_sums,
)

NOBODY = -1
_NO_ROWS = np.zeros(0, dtype=np.int64)
_NO_STAMPS = np.zeros(0)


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


#: bytes from which ``same_bits_arrays`` compares in place; below, comparing copies of both
#: arrays' bytes is cheaper than the compiled call (``tools/bench_same_bits.py``)
COMPARE_IN_PLACE_FROM = 64 * 1024


def same_bits_arrays(first: NDArray, second: NDArray) -> bool:
    """Whether two arrays have one shape, one dtype and the same bytes (NaN equal to the
    same NaN, -0.0 unequal to 0.0): contiguous ones from ``COMPARE_IN_PLACE_FROM`` bytes on
    in place (``message_kernels.same_words``), the others through copies of their bytes."""
    if first.shape != second.shape or first.dtype != second.dtype:
        return False
    in_place = (
        first.nbytes >= COMPARE_IN_PLACE_FROM
        and not first.dtype.hasobject
        and first.flags.c_contiguous
        and second.flags.c_contiguous
    )
    if not in_place:
        return first.tobytes() == second.tobytes()
    return bool(same_words(_words(first), _words(second)))


def _words(array: NDArray) -> NDArray:
    """A C-contiguous array's bytes as a 1-D view of words: 8-byte words where its items
    are 8 bytes, else single bytes."""
    flat = array.reshape(-1)
    return flat.view(np.uint64) if array.dtype.itemsize == 8 else flat.view(np.uint8)


def rows_of(fields: Mapping[str, NDArray], name: str) -> tuple[NDArray, NDArray[np.int64]]:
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
        starts = np.empty(len(stamps) + 1, dtype=np.int64)
        known = count_known(stamps, starts)
        items, heard, where = np.empty(known, dtype=np.int64), np.empty(known), np.empty((known, 2))
        gather_known(stamps, positions, items, heard, where)
        return cls(starts, items, heard, where)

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
    table, rows = rows_of(inbox.fields, stamp_key)  # (M, K) or KnownSightings, (E,)
    if isinstance(table, KnownSightings):
        merge_known_sightings(
            stamps,
            positions,
            inbox.receivers,
            rows,
            table.starts,
            table.items,
            table.stamps,
            table.positions,
        )
        return
    where, position_rows = rows_of(inbox.fields, position_key)
    merge_dense_sightings(stamps, positions, inbox.receivers, rows, table, position_rows, where)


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
        # the last inbox's links and fields, while every entry came from it (see _repeats)
        self._last: tuple[NDArray, NDArray, list[tuple[NDArray, NDArray]]] | None = None

    def __len__(self) -> int:
        return len(self.receivers)

    def update(self, inbox: Inbox, now: float) -> None:
        """Take the inbox in, then forget what is older than the memory: per (receiver,
        sender) key the inbox's first message replaces what was remembered; entries stay
        sorted by key (``message_kernels.memory_plan``)."""
        oldest = now - self.memory - 1e-9
        if len(inbox) == 0:
            self._last = None
            fresh = self.heard >= oldest
            if not fresh.all():
                self.receivers, self.senders, self.heard = (
                    self.receivers[fresh],
                    self.senders[fresh],
                    self.heard[fresh],
                )
                self.values = {name: value[fresh] for name, value in self.values.items()}
            return
        fields = [rows_of(inbox.fields, name) for name in self.names]
        if self._repeats(inbox, fields):
            self.heard = np.full(len(self.heard), now)
            return
        size = len(inbox) + len(self)
        receivers, senders = np.empty(size, dtype=np.int64), np.empty(size, dtype=np.int64)
        heard, source = np.empty(size), np.empty(size, dtype=np.int64)
        kept = memory_plan(
            inbox.receivers,
            inbox.senders,
            self.robot_count,
            self.receivers,
            self.senders,
            self.heard,
            now,
            oldest,
            receivers,
            senders,
            heard,
            source,
        )
        self.receivers, self.senders, self.heard = receivers[:kept], senders[:kept], heard[:kept]
        source = source[:kept]
        values = {}
        for name, (table, rows) in zip(self.names, fields, strict=True):
            old = self.values.get(name)
            if old is None:
                old = np.zeros((0,) + table.shape[1:], table.dtype)
            dtype = table.dtype if old.dtype == table.dtype else np.result_type(table, old)
            merged = np.empty((kept,) + table.shape[1:], dtype)
            if table.ndim == 1:
                merge_column(merged, table, rows, old, source)
            else:
                merge_rows(merged, table, rows, old, source)
            values[name] = merged
        self.values = values
        every_entry_heard = kept == 0 or source.min() >= 0
        self._last = (inbox.receivers, inbox.senders, fields) if every_entry_heard else None

    def _repeats(self, inbox: Inbox, fields: list[tuple[NDArray, NDArray]]) -> bool:
        """Whether ``inbox`` is the last one again (the same links in the same order, every
        field's broadcast table and rows bit for bit) while every entry came from that one:
        the update would then give every entry again, heard now (a swarm at rest; the
        radio's arrays are fresh each round and never changed after)."""
        if self._last is None:
            return False
        receivers, senders, last_fields = self._last
        if not (
            same_bits_arrays(inbox.receivers, receivers)
            and same_bits_arrays(inbox.senders, senders)
        ):
            return False
        rows_found_equal: set[tuple[int, int]] = set()  # the fields share one rows array
        for (table, rows), (last_table, last_rows) in zip(fields, last_fields, strict=True):
            if not same_bits_arrays(table, last_table):
                return False
            pair = (id(rows), id(last_rows))
            if pair not in rows_found_equal:
                if not same_bits_arrays(rows, last_rows):
                    return False
                rows_found_equal.add(pair)
        return True

    def forget(self, robots: NDArray[np.bool_]) -> None:
        """Drop what stopped robots remember and what was heard from them."""
        self._last = None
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
        if len(inbox):
            heard_leader, rows = rows_of(inbox.fields, "leader")
            heard_stamp = rows_of(inbox.fields, "leader_stamp")[0]
            heard_hop = rows_of(inbox.fields, "hop")[0]
        else:
            heard_leader, rows, heard_stamp, heard_hop = _NO_ROWS, _NO_ROWS, _NO_STAMPS, _NO_ROWS
        election_round(
            self.leader,
            self.stamp,
            self.hop,
            self.parent,
            inbox.receivers,
            inbox.senders,
            rows,
            heard_leader,
            heard_stamp,
            heard_hop,
            organising,
            active,
            now,
            now - memory,
            latency,
        )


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
    if len(memory) == 0:
        return active.astype(float)
    subtree = np.empty(len(active))
    subtree_sums(
        memory.receivers,
        memory.heard,
        memory.values["parent"],
        memory.values["leader"],
        memory.values["subtree"],
        leader,
        active,
        now - recent - 1e-9,
        subtree,
    )
    return subtree
