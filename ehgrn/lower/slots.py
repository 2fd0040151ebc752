"""The paper's slot rule (Eq. 20): each robot's nearest slot."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ehgrn.geometry import pairwise_distances


def nearest_slots(positions: NDArray, slots: NDArray) -> NDArray[np.int64]:
    """Index of each robot's nearest slot; ``positions`` (N, 2), ``slots`` (S, 2) in m."""
    distances = pairwise_distances(positions, slots)
    return np.argmin(distances, axis=1)
