"""Which slot each robot steers to (Eq. 20), with claims exchanged between neighbours.

Eq. 20 sends every robot to its nearest slot, so several robots can share one. Here a robot
keeps the slot it claimed; when two neighbours claim the same slot, the farther one gives
it up and claims the nearest slot none of its neighbours holds. Claims persist across
regenerations that keep the slot count, so robots do not reshuffle every update.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def nearest_slots(positions: NDArray, slots: NDArray) -> NDArray[np.int64]:
    """Eq. 20: index of each robot's nearest slot."""
    distances = np.linalg.norm(positions[:, None, :] - slots[None], axis=2)
    return np.argmin(distances, axis=1)


def resolve_claims(
    positions: NDArray,
    slots: NDArray,
    claims: NDArray[np.int64],
    neighbours: NDArray[np.bool_],
    rounds: int = 3,
) -> NDArray[np.int64]:
    """Settle conflicts between neighbours' claims (-1: no claim yet).

    ``positions`` (N, 2), ``slots`` (S, 2), ``neighbours`` (N, N) who hears whom.
    """
    claims = claims.copy()
    distances = np.linalg.norm(positions[:, None, :] - slots[None], axis=2)
    unclaimed = claims < 0
    claims[unclaimed] = np.argmin(distances[unclaimed], axis=1) if np.any(unclaimed) else []
    count = len(positions)
    for _ in range(rounds):
        own = distances[np.arange(count), claims]
        same = neighbours & (claims[:, None] == claims[None, :])
        farther = same & (
            (own[:, None] > own[None, :])
            | (
                (own[:, None] == own[None, :])
                & (np.arange(count)[:, None] > np.arange(count)[None])
            )
        )
        losers = np.flatnonzero(farther.any(axis=1))
        if len(losers) == 0:
            break
        held = np.zeros((len(losers), len(slots)), dtype=bool)
        rows, columns = np.nonzero(neighbours[losers])
        held[rows, claims[columns]] = True
        free = np.where(held, np.inf, distances[losers])
        has_free = np.isfinite(free).any(axis=1)
        claims[losers[has_free]] = np.argmin(free[has_free], axis=1)
    return claims
