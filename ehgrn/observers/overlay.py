"""What a picture shows beyond the bodies: robots' roles, the pattern curves and slots.

Built from a sample during a run and from the log during a replay, so both draw the same.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

#: Snapshot width and height (pixels) unless asked otherwise.
SNAPSHOT_SIZE = (960, 720)


@dataclass
class Overlay:
    time: float
    positions: NDArray  # (N, 2) m
    headings: NDArray  # (N,)
    organising: NDArray[np.bool_]
    active: NDArray[np.bool_]
    target_positions: NDArray
    obstacle_positions: NDArray
    curves: list[NDArray] = field(default_factory=list)  # (S, 2) each
    slots: NDArray = field(default_factory=lambda: np.zeros((0, 2)))
