"""Compiled per-robot loops of the lower-layer GRN (``lower.grn``, Eqs. 13-16; numba).

The hyperbolic tangent of Eq. 17 stays in numpy between ``saturated_error`` and
``euler_step``; every other operation is an IEEE ``+ - * /``, ``sqrt``, ``hypot``,
comparison or selection in the order of the array version, so the results are
bit-identical to it.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ehgrn.lower.drive_kernels import maximum, minimum


@njit(cache=True)
def saturated_error(
    positions: NDArray, slots: NDArray, attraction_limit: float
) -> tuple[NDArray, NDArray]:
    """z = G - C(u_i) of Eq. 13 (N, 2), zero without a slot (NaN) and scaled down to length
    ``attraction_limit`` beyond it; and whether each robot has a slot (N,)."""
    count = len(positions)
    error = np.zeros((count, 2))
    has_slot = np.zeros(count, dtype=np.bool_)
    for i in range(count):
        z_x = positions[i, 0] - slots[i, 0]
        z_y = positions[i, 1] - slots[i, 1]
        if not (np.isfinite(z_x) and np.isfinite(z_y)):
            z_x, z_y = 0.0, 0.0
        else:
            has_slot[i] = True
        scale = minimum(1.0, attraction_limit / maximum(np.hypot(z_x, z_y), 1e-12))
        error[i, 0] = z_x * scale
        error[i, 1] = z_y * scale
    return error, has_slot


@njit(cache=True)
def euler_step(
    error: NDArray,
    tangent: NDArray,
    has_slot: NDArray,
    internal_state: NDArray,
    diffused: NDArray,
    a: float,
    m: float,
    c: float,
    r: float,
    b: float,
    time_step: float,
) -> tuple[NDArray, NDArray]:
    """Eqs. 13-14 from z (``error``) and ``tangent`` = tanh(alpha z / 2) (so f(z) of Eq. 17
    is its negative): the velocity dG/dt and P after one explicit Euler step (N, 2)."""
    count = len(error)
    velocity = np.empty((count, 2))
    following = np.empty((count, 2))
    for i in range(count):
        for d in range(2):
            shaped = -tangent[i, d] if has_slot[i] else 0.0
            state = internal_state[i, d]
            velocity[i, d] = -a * error[i, d] + m * state
            rate = -c * state + r * shaped + b * diffused[i, d]
            following[i, d] = state + time_step * rate
    return velocity, following


@njit(cache=True)
def pushes(
    positions: NDArray,
    robot_observers: NDArray,
    robot_sources: NDArray,
    obstacle_observers: NDArray,
    obstacle_items: NDArray,
    obstacle_sources: NDArray,
    obstacle_radii: NDArray,
    reach: float,
) -> NDArray:
    """D of Eqs. 15-16 (N, 2): per robot the sum of unit vectors away from each robot it
    senses (``robot_observers[k]`` at ``robot_sources[k]``), then from each obstacle it
    senses whose surface is nearer than ``reach`` (m), summed in that order."""
    pushed = np.zeros((len(positions), 2))
    for k in range(len(robot_observers)):
        _push(pushed, positions, robot_observers[k], robot_sources[k, 0], robot_sources[k, 1])
    for k in range(len(obstacle_observers)):
        observer = obstacle_observers[k]
        gap_x = obstacle_sources[k, 0] - positions[observer, 0]
        gap_y = obstacle_sources[k, 1] - positions[observer, 1]
        gap = np.sqrt(gap_x * gap_x + gap_y * gap_y)  # np.linalg.norm's sum of squares
        if gap - obstacle_radii[obstacle_items[k]] < reach:
            _push(pushed, positions, observer, obstacle_sources[k, 0], obstacle_sources[k, 1])
    return pushed


@njit(cache=True)
def _push(pushed: NDArray, positions: NDArray, observer: int, x: float, y: float) -> None:
    offset_x = positions[observer, 0] - x
    offset_y = positions[observer, 1] - y
    distance = np.hypot(offset_x, offset_y)
    if distance > 1e-9:
        pushed[observer, 0] += offset_x / distance
        pushed[observer, 1] += offset_y / distance


@njit(cache=True)
def organisers_heard(
    receivers: NDArray,
    organising: NDArray,
    positions: NDArray,
    lost: NDArray,
    steering_to: NDArray,
) -> None:
    """Each ``lost`` robot that heard of organising robots (edge k: ``receivers[k]`` heard
    a robot at ``positions[k]``, ``organising[k]``) steers to their mean position: its row
    of ``steering_to`` (N, 2) is set; the sums run in edge order."""
    count = len(lost)
    heard = np.zeros(count, dtype=np.int64)
    total = np.zeros((count, 2))
    for k in range(len(receivers)):
        receiver = receivers[k]
        if organising[k] and lost[receiver]:
            heard[receiver] += 1
            total[receiver, 0] += positions[k, 0]
            total[receiver, 1] += positions[k, 1]
    for i in range(count):
        if heard[i] > 0:
            steering_to[i, 0] = total[i, 0] / heard[i]
            steering_to[i, 1] = total[i, 1] / heard[i]
