"""From a commanded planar velocity to differential-drive wheel speeds (a unicycle conversion).

The robot turns toward the commanded direction and moves forward by the part of the command
along its heading; both wheel rims stay within the speed cap, so the body does too.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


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
    speed = np.hypot(velocity[:, 0], velocity[:, 1])
    error = np.arctan2(velocity[:, 1], velocity[:, 0]) - headings
    error = (error + np.pi) % (2 * np.pi) - np.pi
    holding = np.ones_like(speed)
    if slot_distance is not None and hold_distance > 0:
        holding = np.clip(np.nan_to_num(slot_distance, nan=np.inf) / hold_distance, 0.0, 1.0)
    along = np.cos(error)
    forward = np.minimum(speed, max_speed) * (
        np.maximum(along, 0.0) + (1.0 - holding) * np.minimum(along, 0.0)
    )
    stopped = (speed < arrival_speed) | ((holding < 1) & (np.abs(forward) < arrival_speed))
    held = np.zeros_like(stopped)
    if forward_limits is not None:
        low, high = forward_limits
        nominal = np.where(stopped, 0.0, forward)
        held = (nominal < low - 1e-12) | (nominal > high + 1e-12)
        forward = np.where(held, np.clip(nominal, low, high), forward)
        backwards = held & (high < 0) | held & (low <= 0) & (np.abs(error) > np.pi / 2)
        error = np.where(backwards, error - np.pi * np.sign(error), error)
        stopped &= ~held
    yaw_rate = turn_gain * error * holding
    turn_room = np.maximum(max_speed - np.abs(forward), 0.0) / (0.5 * axle_length)
    kept = held & (np.abs(forward) < max_speed * (1 - 1e-9))  # at the cap: turning comes first
    yaw_rate = np.where(kept, np.clip(yaw_rate, -turn_room, turn_room), yaw_rate)
    left = forward - 0.5 * axle_length * yaw_rate
    right = forward + 0.5 * axle_length * yaw_rate
    scale = np.maximum(1.0, np.maximum(np.abs(left), np.abs(right)) / max_speed)
    left = np.where(stopped, 0.0, left / scale)
    right = np.where(stopped, 0.0, right / scale)
    return left / wheel_radius, right / wheel_radius
