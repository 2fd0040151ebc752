"""Planar geometry shared by both layers, the simulator and the metrics."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def pairwise_distances(first: NDArray, second: NDArray) -> NDArray:
    """Distances (m) between every point of ``first`` (A, 2) and every point of ``second``
    (B, 2), shape (A, B)."""
    first, second = np.asarray(first, dtype=float), np.asarray(second, dtype=float)
    return np.hypot(first[:, None, 0] - second[None, :, 0], first[:, None, 1] - second[None, :, 1])
