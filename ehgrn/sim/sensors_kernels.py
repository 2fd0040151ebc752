"""Compiled per-sighting loops of ``sim.sensors`` (numba): the KD-tree's hits turned into
the sightings of working robots, and their noiseless world-frame estimates.

Only selections, ``+`` and ``-`` in the order of the array version: the results are
bit-identical to it.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray


@njit(cache=True)
def working_hits(hits: NDArray, counts: NDArray, active: NDArray) -> tuple[NDArray, NDArray]:
    """Observers and items of the hits of working robots: ``hits`` holds the robots within
    reach of item 0 (``counts[0]`` of them), then of item 1, and so on."""
    kept = 0
    for k in range(len(hits)):
        if active[hits[k]]:
            kept += 1
    observers = np.empty(kept, dtype=np.int64)
    items = np.empty(kept, dtype=np.int64)
    k = kept = 0
    for item in range(len(counts)):
        for _ in range(counts[item]):
            if active[hits[k]]:
                observers[kept], items[kept] = hits[k], item
                kept += 1
            k += 1
    return observers, items


@njit(cache=True)
def working_pairs(pairs: NDArray, active: NDArray) -> tuple[NDArray, NDArray]:
    """Both directions of every pair (P, 2) as observers and items, first every pair's
    first robot observing its second, then the reverse; working observers only."""
    kept = 0
    for k in range(len(pairs)):
        kept += np.int64(active[pairs[k, 0]]) + np.int64(active[pairs[k, 1]])
    observers = np.empty(kept, dtype=np.int64)
    items = np.empty(kept, dtype=np.int64)
    kept = 0
    for direction in range(2):
        for k in range(len(pairs)):
            observer, item = pairs[k, direction], pairs[k, 1 - direction]
            if active[observer]:
                observers[kept], items[kept] = observer, item
                kept += 1
    return observers, items


@njit(cache=True)
def noiseless_estimates(
    positions: NDArray,
    estimated: NDArray,
    observers: NDArray,
    items: NDArray,
    objects: NDArray,
) -> NDArray:
    """Where each observer, at ``positions`` and estimating itself at ``estimated`` (N, 2,
    m), places item ``items[k]`` of ``objects`` without sensing noise (E, 2, m)."""
    measured = np.empty((len(observers), 2))
    for k in range(len(observers)):
        observer, item = observers[k], items[k]
        for d in range(2):
            offset = objects[item, d] - positions[observer, d]
            measured[k, d] = estimated[observer, d] + offset
    return measured


@njit(cache=True)
def hit_sightings(
    hits: NDArray,
    counts: NDArray,
    active: NDArray,
    noiseless: bool,
    positions: NDArray,
    estimated: NDArray,
    objects: NDArray,
) -> tuple[NDArray, NDArray, NDArray]:
    """``working_hits`` and, ``noiseless``, their ``noiseless_estimates`` (else none, (0,
    2)) in one call."""
    observers, items = working_hits(hits, counts, active)
    if noiseless:
        return (
            observers,
            items,
            noiseless_estimates(positions, estimated, observers, items, objects),
        )
    return observers, items, np.empty((0, 2))


@njit(cache=True)
def pair_sightings(
    pairs: NDArray, active: NDArray, noiseless: bool, positions: NDArray, estimated: NDArray
) -> tuple[NDArray, NDArray, NDArray]:
    """``working_pairs`` and, ``noiseless``, their ``noiseless_estimates`` (else none, (0,
    2)) in one call."""
    observers, items = working_pairs(pairs, active)
    if noiseless:
        measured = noiseless_estimates(positions, estimated, observers, items, positions)
        return observers, items, measured
    return observers, items, np.empty((0, 2))
