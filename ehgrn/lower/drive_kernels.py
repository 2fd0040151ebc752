"""Compiled per-robot loop of ``lower.drive.wheel_speeds`` (numba, pure arithmetic).

The transcendental parts (heading error, its cosine) are computed by numpy in the caller,
so the result is bit-identical to the array version: every other operation is an IEEE
``+ - * /``, ``hypot``, comparison or selection done in the same order.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray


@njit(cache=True)
def maximum(a: float, b: float) -> float:
    """``np.maximum`` on two floats (NaN propagates)."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a >= b else b


@njit(cache=True)
def minimum(a: float, b: float) -> float:
    """``np.minimum`` on two floats (NaN propagates)."""
    if a != a:
        return a
    if b != b:
        return b
    return a if a <= b else b


@njit(cache=True)
def clip(value: float, low: float, high: float) -> float:
    """``np.clip`` on floats: ``minimum(maximum(value, low), high)``."""
    return minimum(maximum(value, low), high)


@njit(cache=True)
def sign(value: float) -> float:
    """``np.sign`` on a float."""
    if value > 0.0:
        return 1.0
    if value < 0.0:
        return -1.0
    if value == 0.0:
        return 0.0
    return value


@njit(cache=True)
def wheel_rims(
    velocity: NDArray,
    error: NDArray,
    along: NDArray,
    slot_distance: NDArray,
    hold_distance: float,
    use_hold: bool,
    low: NDArray,
    high: NDArray,
    limited: bool,
    max_speed: float,
    axle_length: float,
    wheel_radius: float,
    turn_gain: float,
    arrival_speed: float,
) -> tuple[NDArray, NDArray]:
    """Left and right wheel angular speeds (rad/s) per robot; ``error`` is the wrapped
    heading error (rad) and ``along`` its cosine (see ``wheel_speeds``)."""
    count = len(error)
    left = np.empty(count)
    right = np.empty(count)
    half_axle = 0.5 * axle_length
    turn_cap = max_speed * (1 - 1e-9)
    for i in range(count):
        speed = np.hypot(velocity[i, 0], velocity[i, 1])
        heading_error = error[i]
        cosine = along[i]
        holding = 1.0
        if use_hold:
            distance = slot_distance[i]
            if distance != distance:
                distance = np.inf
            holding = clip(distance / hold_distance, 0.0, 1.0)
        forward = minimum(speed, max_speed) * (
            maximum(cosine, 0.0) + (1.0 - holding) * minimum(cosine, 0.0)
        )
        stopped = (speed < arrival_speed) or (holding < 1 and abs(forward) < arrival_speed)
        held = False
        if limited:
            nominal = 0.0 if stopped else forward
            lo, hi = low[i], high[i]
            held = (nominal < lo - 1e-12) or (nominal > hi + 1e-12)
            if held:
                forward = clip(nominal, lo, hi)
                if hi < 0 or (lo <= 0 and abs(heading_error) > np.pi / 2):
                    heading_error = heading_error - np.pi * sign(heading_error)
                stopped = False
        yaw_rate = turn_gain * heading_error * holding
        if held and abs(forward) < turn_cap:  # at the cap: turning comes first
            turn_room = maximum(max_speed - abs(forward), 0.0) / half_axle
            yaw_rate = clip(yaw_rate, -turn_room, turn_room)
        rim_left = forward - half_axle * yaw_rate
        rim_right = forward + half_axle * yaw_rate
        scale = maximum(1.0, maximum(abs(rim_left), abs(rim_right)) / max_speed)
        if stopped:
            left[i] = 0.0 / wheel_radius
            right[i] = 0.0 / wheel_radius
        else:
            left[i] = rim_left / scale / wheel_radius
            right[i] = rim_right / scale / wheel_radius
    return left, right


@njit(cache=True)
def slot_distances(positions: NDArray, slots: NDArray) -> NDArray:
    """Each robot's distance (m) to the slot it steers to, NaN without one (N,)."""
    distances = np.empty(len(positions))
    for i in range(len(positions)):
        distances[i] = np.hypot(positions[i, 0] - slots[i, 0], positions[i, 1] - slots[i, 1])
    return distances


@njit(cache=True)
def hold_stopped(active: NDArray, internal_state: NDArray, left: NDArray, right: NDArray) -> None:
    """A stopped robot (not ``active``) keeps no internal state P and turns no wheel: its
    rows of ``internal_state`` (N, 2) and its ``left`` and ``right`` (N,) set to zero."""
    for i in range(len(active)):
        if not active[i]:
            internal_state[i, 0] = internal_state[i, 1] = 0.0
            left[i] = right[i] = 0.0
