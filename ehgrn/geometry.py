"""Planar geometry shared by both layers, the simulator and the metrics."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree


def pairwise_distances(first: NDArray, second: NDArray) -> NDArray:
    """Distances (m) between every point of ``first`` (A, 2) and every point of ``second``
    (B, 2), shape (A, B)."""
    first, second = np.asarray(first, dtype=float), np.asarray(second, dtype=float)
    return np.hypot(first[:, None, 0] - second[None, :, 0], first[:, None, 1] - second[None, :, 1])


#: Below this many point pairs a full table is cheaper than building KD-trees (same result).
SMALL_TABLE = 4096


def pairs_within(points: NDArray, radius: float) -> tuple[NDArray[np.int64], NDArray]:
    """Every ordered pair (i, j), i != j, of ``points`` (N, 2) at most ``radius`` (m) apart,
    sorted by i then j, shape (E, 2), and their distances (E,) in m.

    A KD-tree (``scipy.spatial.cKDTree``) finds the pairs in O(N log N + E) (a full table
    below ``SMALL_TABLE`` pairs); distances are computed with ``np.hypot`` either way, so that
    they equal ``pairwise_distances`` to the bit.
    """
    points = np.asarray(points, dtype=float)
    if len(points) < 2:
        return np.zeros((0, 2), dtype=np.int64), np.zeros(0)
    if len(points) ** 2 <= SMALL_TABLE:
        gaps = pairwise_distances(points, points)
        np.fill_diagonal(gaps, np.inf)
        pairs = np.argwhere(gaps <= radius)
        return pairs, gaps[pairs[:, 0], pairs[:, 1]]
    found = cKDTree(points).query_pairs(radius * (1 + 1e-9), output_type="ndarray")
    both = np.concatenate([found, found[:, ::-1]]).astype(np.int64)
    both = both[np.argsort(both[:, 0] * len(points) + both[:, 1])]
    distances = _distances(points[both[:, 0]], points[both[:, 1]])
    keep = distances <= radius
    return both[keep], distances[keep]


def pairs_between(
    first: NDArray, second: NDArray, radius: float
) -> tuple[NDArray[np.int64], NDArray]:
    """Every pair (i, j) with ``first[i]`` and ``second[j]`` at most ``radius`` (m) apart,
    sorted by i then j, shape (E, 2), and their distances (E,) in m (KD-trees on both)."""
    first, second = np.asarray(first, dtype=float), np.asarray(second, dtype=float)
    if len(first) == 0 or len(second) == 0:
        return np.zeros((0, 2), dtype=np.int64), np.zeros(0)
    if len(first) * len(second) <= SMALL_TABLE:
        gaps = pairwise_distances(first, second)
        pairs = np.argwhere(gaps <= radius)
        return pairs, gaps[pairs[:, 0], pairs[:, 1]]
    found = cKDTree(first).sparse_distance_matrix(
        cKDTree(second), radius * (1 + 1e-9), output_type="ndarray"
    )
    pairs = np.column_stack([found["i"], found["j"]]).astype(np.int64)
    pairs = pairs[np.argsort(pairs[:, 0] * len(second) + pairs[:, 1])]
    distances = _distances(first[pairs[:, 0]], second[pairs[:, 1]])
    keep = distances <= radius
    return pairs[keep], distances[keep]


def _distances(first: NDArray, second: NDArray) -> NDArray:
    return np.hypot(first[:, 0] - second[:, 0], first[:, 1] - second[:, 1])
