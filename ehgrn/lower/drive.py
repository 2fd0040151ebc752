"""From a commanded planar velocity to differential-drive wheel speeds (a unicycle conversion).

The robot turns toward the commanded direction and moves forward by the part of the command
along its heading; both wheel rims stay within the speed cap, so the body does too.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ehgrn.lower.drive_kernels import wheel_rims

_NONE = np.zeros(0)


def wheel_speeds(
    velocity: NDArray,
    headings: NDArray,
    max_speed: float,
    axle_length: float,
    wheel_radius: float,
    turn_gain: float = 6.0,
    arrival_speed: float = 0.0,
    forward_limits: tuple[NDArray, NDArray] | None = None,
    slot_distance: NDArray | None = None,
    hold_distance: float = 0.0,
) -> tuple[NDArray, NDArray]:
    """Left and right wheel angular speeds (rad/s) for commanded velocities (N, 2, m/s).

    ``headings`` (N,) rad; ``turn_gain`` (1/s) turns heading error into yaw rate; commands
    slower than ``arrival_speed`` (m/s) stop the wheels, turning included. A robot nearer
    than ``hold_distance`` (m) to its slot (``slot_distance`` (N,), m; NaN: no slot) turns
    in proportion to that distance, down to not at all on the slot, may back up, and stops
    once the command along its heading is below ``arrival_speed``: what is left of its
    internal state P there moves it along its heading, never spins it.
    ``forward_limits`` (low, high), each (N,) m/s, come from the safety layer
    (``lower.safety``): a robot whose forward speed would leave them is held at the nearest
    limit (backwards if the limit is negative, then turning toward the command's reverse,
    as when the command lies behind it and going forward is not required), and its turn is
    cut so that its rims stay within the cap without slowing that speed (unless the limit
    is the cap itself: the heading is then too far from the obstacle's normal for driving to
    help, and the turn comes first).
    """
    error = np.arctan2(velocity[:, 1], velocity[:, 0]) - headings
    error = (error + np.pi) % (2 * np.pi) - np.pi
    use_hold = slot_distance is not None and hold_distance > 0
    low, high = forward_limits if forward_limits is not None else (_NONE, _NONE)
    return wheel_rims(
        np.asarray(velocity, dtype=float),
        error,
        np.cos(error),
        np.asarray(slot_distance, dtype=float) if use_hold else _NONE,
        float(hold_distance),
        use_hold,
        np.asarray(low, dtype=float),
        np.asarray(high, dtype=float),
        forward_limits is not None,
        float(max_speed),
        float(axle_length),
        float(wheel_radius),
        float(turn_gain),
        float(arrival_speed),
    )
