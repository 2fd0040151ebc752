"""The sampled state of a run: what the simulator hands its observers at the log rate.

Quantities that a sample instant could miss (contacts, peak speed, closest obstacle
approach) are accumulated at the control rate since the previous sample and carried here,
so that metrics from a log equal metrics from the run.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ehgrn.upper.pattern import Pattern, PatternField


@dataclass(frozen=True)
class Sample:
    time: float  # s
    positions: NDArray  # (N, 2) m
    headings: NDArray  # (N,) rad
    speeds: NDArray  # (N,) m/s, planar
    steering_to: NDArray  # (N, 2) m, the slot each robot steers to (NaN: none)
    internal_state: NDArray  # (N, 2), P of Eq. 14
    organising: NDArray[np.bool_]  # (N,)
    has_pattern: NDArray[np.bool_]  # (N,)
    active: NDArray[np.bool_]  # (N,)
    target_positions: NDArray  # (T, 2) m
    obstacle_positions: NDArray  # (O, 2) m
    obstacle_radii: NDArray  # (O,) m
    pattern_count: int  # distinct patterns the swarm holds
    pattern: PatternField | None  # the leading pattern field, when regenerated since last sample
    curves: list[Pattern] | None  # every distinct pattern held, when regenerated since then
    new_robot_contacts: int
    max_speed_since_last: float  # m/s
    min_clearance_since_last: float | None  # m, robot surface to obstacle surface
    # What the robots believed (issue 10), beside the truth above
    estimated_positions: NDArray | None = None  # (N, 2) m, own position estimates
    estimated_headings: NDArray | None = None  # (N,) rad
    radio: dict[str, int] | None = None  # messages sent, lost, delayed since the start
    new_obstacle_contacts: int = 0  # robot-obstacle touches begun, checked every physics step
