"""The paper's slot rule (Eq. 20): each robot's nearest slot."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree


def nearest_slots(positions: NDArray, slots: NDArray) -> NDArray[np.int64]:
    """Index of each robot's nearest slot; ``positions`` (N, 2), ``slots`` (S, 2) in m.
    A KD-tree over the slots: O((N + S) log S)."""
    _, nearest = cKDTree(slots).query(positions)
    return np.asarray(nearest, dtype=np.int64)
