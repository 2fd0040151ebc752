"""A KD-tree over the robots' true positions that remembers its answers while the swarm
stands still: a swarm at rest (its robots asleep, ``models/README.md``, "Sleeping") keeps
its positions bit for bit, and the same tree over the same positions gives the same
answers, so sensing and the radio do not query it again."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree


class SwarmIndex:
    """``cKDTree``'s ``query_pairs`` and ``query_ball_point`` over ``positions`` (N, 2) m,
    the tree rebuilt and the answers forgotten whenever a position changes."""

    def __init__(self) -> None:
        self._positions: bytes | None = None
        self.tree: cKDTree | None = None
        self._pairs: dict[float, NDArray] = {}  # by radius
        self._balls: dict[bytes, NDArray] = {}  # by points and radii
        self.recalled = 0  # queries answered from memory

    def update(self, positions: NDArray) -> SwarmIndex:
        """Index ``positions``; returns itself."""
        key = positions.tobytes()
        if key != self._positions:
            self._positions, self.tree = key, cKDTree(positions)
            self._pairs, self._balls = {}, {}
        return self

    def query_pairs(self, radius: float, output_type: str = "ndarray") -> NDArray:
        """The pairs (P, 2) closer than ``radius`` m, as ``cKDTree.query_pairs`` orders
        them (a fresh array)."""
        if output_type != "ndarray":
            raise ValueError("SwarmIndex.query_pairs answers ndarrays only")
        pairs = self._pairs.get(radius)
        if pairs is None:
            pairs = self._pairs[radius] = self.tree.query_pairs(radius, output_type="ndarray")
        else:
            self.recalled += 1
        return pairs.copy()

    def query_ball_point(self, points: NDArray, radii: NDArray) -> NDArray:
        """For each of ``points`` (P, 2) m, the list of robots within its radius (m) of
        ``radii`` (P,), as ``cKDTree.query_ball_point`` gives them (an object array the
        caller must not change)."""
        points, radii = np.asarray(points, dtype=float), np.asarray(radii, dtype=float)
        key = b"".join(
            [str((points.shape, radii.shape)).encode(), points.tobytes(), radii.tobytes()]
        )
        hits = self._balls.get(key)
        if hits is None:
            hits = self._balls[key] = self.tree.query_ball_point(points, radii)
            if len(self._balls) > 4:  # objects on the move: only the latest answers
                del self._balls[next(iter(self._balls))]
        else:
            self.recalled += 1
        return hits
