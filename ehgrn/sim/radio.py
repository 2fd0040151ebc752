"""The radio: who hears whom, which messages are lost, and when the rest arrive.

A robot's broadcast reaches every working robot within ``comm_range`` (a disc, found with a
KD-tree: an edge list, no N x N array). Each message on each link is lost independently with
probability ``packet_loss``; the survivors arrive ``latency_rounds`` control periods late
(the scene's latency rounded to whole periods) through a delay queue. A message sent in
round k is read in round k + 1 + latency_rounds: with no latency, information moves one
hop per round. Draws come from ``rng`` (seeded by the scene's seed).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from ehgrn.lower.messages import GatheredFields, Inbox, KnownSightings
from ehgrn.sim.swarm_index import SwarmIndex


@dataclass
class RadioStatistics:
    """Counts since the start of the run (one message = one sender-receiver link)."""

    sent: int = 0
    lost: int = 0
    delayed: int = 0  # delivered later than the next round

    def as_dict(self) -> dict[str, int]:
        return {"sent": self.sent, "lost": self.lost, "delayed": self.delayed}


def latency_rounds(latency: float, control_period: float) -> int:
    """The latency (s) in whole control periods (rounded to the nearest)."""
    return int(round(latency / control_period))


class Radio:
    def __init__(
        self,
        comm_range: float,
        packet_loss: float,
        latency_rounds: int,
        rng: np.random.Generator,
    ) -> None:
        self.comm_range, self.packet_loss, self.latency_rounds = (
            comm_range,
            packet_loss,
            latency_rounds,
        )
        self.rng = rng
        self.statistics = RadioStatistics()
        self._queue: deque[tuple[int, Inbox]] = deque()

    def links(
        self,
        positions: NDArray,
        active: NDArray[np.bool_],
        all_robots: cKDTree | SwarmIndex | None = None,
    ) -> tuple[NDArray, NDArray]:
        """Directed links (senders, receivers) between working robots within range.

        ``all_robots``: a KD-tree already built over ``positions`` (all robots), used when
        every robot works (the same tree, so the same links in the same order)."""
        if all_robots is not None and active.all():
            pairs = all_robots.query_pairs(self.comm_range, output_type="ndarray")
            return np.concatenate([pairs[:, 0], pairs[:, 1]]), np.concatenate(
                [pairs[:, 1], pairs[:, 0]]
            )
        working = np.flatnonzero(active)
        pairs = cKDTree(positions[working]).query_pairs(self.comm_range, output_type="ndarray")
        first, second = working[pairs[:, 0]], working[pairs[:, 1]]
        return np.concatenate([first, second]), np.concatenate([second, first])

    def broadcast(
        self,
        round_index: int,
        positions: NDArray,
        active: NDArray[np.bool_],
        outbox: dict[str, NDArray],
        all_robots: cKDTree | SwarmIndex | None = None,
    ) -> None:
        """Every working robot sends its outbox row in round ``round_index``; ``positions``
        are the true ones (the physics decides who hears whom); ``all_robots`` as in
        ``links``."""
        senders, receivers = self.links(positions, active, all_robots)
        sent = len(senders)
        if self.packet_loss > 0:
            kept = self.rng.random(sent) >= self.packet_loss
            senders, receivers = senders[kept], receivers[kept]
        self.statistics.sent += sent
        self.statistics.lost += sent - len(senders)
        if self.latency_rounds > 0:
            self.statistics.delayed += len(senders)
        fields = GatheredFields(outbox, senders)  # the outbox holds this round's copies
        self._queue.append(
            (round_index + 1 + self.latency_rounds, Inbox(senders, receivers, fields))
        )

    def receive(self, round_index: int) -> Inbox:
        """The messages due in round ``round_index``."""
        due = []
        while self._queue and self._queue[0][0] <= round_index:
            due.append(self._queue.popleft()[1])
        if not due:
            return Inbox.empty()
        if len(due) == 1:
            return due[0]
        # several rounds' broadcasts stacked, each edge pointing at its own round's rows
        names = list(due[0].fields)
        outbox = {name: _stack([d.fields.outbox[name] for d in due]) for name in names}
        sizes = [len(d.fields.outbox[names[0]]) for d in due]
        offsets = np.cumsum([0, *sizes[:-1]])
        rows = np.concatenate(
            [d.fields.rows + offset for d, offset in zip(due, offsets, strict=True)]
        )
        return Inbox(
            np.concatenate([d.senders for d in due]),
            np.concatenate([d.receivers for d in due]),
            GatheredFields(outbox, rows),
        )


def _stack(parts: list) -> NDArray | KnownSightings:
    """Several rounds' broadcasts of one field, one after the other."""
    if isinstance(parts[0], KnownSightings):
        return KnownSightings.stack(parts)
    return np.concatenate(parts)
