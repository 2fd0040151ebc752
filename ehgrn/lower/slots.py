"""The paper's slot rule (Eq. 20): each robot's nearest slot."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def nearest_slots(positions: NDArray, slots: NDArray) -> NDArray[np.int64]:
    """Index of each robot's nearest slot; ``positions`` (N, 2), ``slots`` (S, 2) in m."""
    distances = np.linalg.norm(positions[:, None, :] - slots[None], axis=2)
    return np.argmin(distances, axis=1)
