"""Compiled per-robot loops of the safety layer's fixed cost per control step (numba).

``lower.safety.SafetyLayer.filter`` runs them every step for every robot: the sightings
scattered into per-robot tables, the obstacle-velocity estimates from each robot's own
successive sightings, and which robots are near enough an obstacle for the barriers.
Only IEEE ``+ - * /``, ``hypot``, comparisons and selections, in the order of the array
version: the results are bit-identical to it.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ehgrn.lower.drive_kernels import maximum, minimum


@njit(cache=True)
def scatter_sightings(
    observers: NDArray, items: NDArray, positions: NDArray, robot_count: int, obstacle_count: int
) -> tuple[NDArray, NDArray]:
    """Sighting k (robot ``observers[k]`` sees obstacle ``items[k]`` at ``positions[k]``)
    into tables: sensed positions (N, O, 2; zero where unseen) and visibility (N, O)."""
    sensed = np.zeros((robot_count, obstacle_count, 2))
    visible = np.zeros((robot_count, obstacle_count), dtype=np.bool_)
    for k in range(len(observers)):
        robot, item = observers[k], items[k]
        sensed[robot, item, 0] = positions[k, 0]
        sensed[robot, item, 1] = positions[k, 1]
        visible[robot, item] = True
    return sensed, visible


@njit(cache=True)
def update_velocities(
    history: NDArray, now: int, positions: NDArray, visible: NDArray, period: float
) -> NDArray:
    """``ObstacleVelocityEstimator.update`` once ``now`` (the history row of this step) is
    known: store the sightings, then per robot and obstacle the displacement over the
    unbroken run of sightings of the last ``window`` steps, per second (N, O, 2)."""
    slots, robots, obstacles = history.shape[0], history.shape[1], history.shape[2]
    velocity = np.zeros((robots, obstacles, 2))
    for n in range(robots):
        for o in range(obstacles):
            if visible[n, o]:
                history[now, n, o, 0] = positions[n, o, 0]
                history[now, n, o, 1] = positions[n, o, 1]
            else:
                history[now, n, o, 0] = np.nan
                history[now, n, o, 1] = np.nan
            lag = 0
            for back in range(1, slots):
                if not np.isfinite(history[(now - back) % slots, n, o, 0]):
                    break
                lag += 1
            if lag == 0 or not visible[n, o]:
                continue
            oldest = (now - lag) % slots
            span = lag * period
            for d in range(2):
                velocity[n, o, d] = (history[now, n, o, d] - history[oldest, n, o, d]) / span
    return velocity


@njit(cache=True)
def near_obstacles(
    positions: NDArray,
    sensed: NDArray,
    visible: NDArray,
    estimates: NDArray,
    radii: NDArray,
    body_radius: float,
    route_distance: float,
    cap: float,
    gamma: float,
    margin: float,
) -> NDArray:
    """Robots with a sensed obstacle whose surface gap is within the distance it could
    close before the barrier must act: ``max(route_distance, (|v| + cap) / gamma)`` plus
    ``margin`` (m). Returns their indices, ascending."""
    robots, obstacles = visible.shape
    near = np.zeros(robots, dtype=np.bool_)
    for n in range(robots):
        for o in range(obstacles):
            if not visible[n, o]:
                continue
            offset_x = positions[n, 0] - sensed[n, o, 0]
            offset_y = positions[n, 1] - sensed[n, o, 1]
            gap = np.hypot(offset_x, offset_y) - radii[o] - body_radius
            speed = np.hypot(estimates[n, o, 0], estimates[n, o, 1])
            reach = maximum(route_distance, (speed + cap) / gamma)
            if gap < reach + margin:
                near[n] = True
                break
    return np.flatnonzero(near)


@njit(cache=True)
def brake_bounds(
    positions: NDArray,
    cosines: NDArray,
    sines: NDArray,
    observers: NDArray,
    neighbour_positions: NDArray,
    body_radius: float,
    margin: float,
    gamma: float,
    low: NDArray,
    high: NDArray,
) -> NDArray:
    """``lower.safety.neighbour_brake``'s upper forward limits (N,) from the obstacle
    layer's ``low`` and ``high`` and the robots' heading cosines and sines: per sighting of
    a neighbour ahead ``max(gamma h, 0) / -(n . e)``, the least per robot (in sighting
    order, NaN propagating as ``np.minimum.at``), never below ``min(low, high)``."""
    braked = high.copy()
    for k in range(len(observers)):
        me = observers[k]
        offset_x = positions[me, 0] - neighbour_positions[k, 0]
        offset_y = positions[me, 1] - neighbour_positions[k, 1]
        distance = maximum(np.hypot(offset_x, offset_y), 1e-9)
        gap = distance - 2.0 * body_radius - margin
        along = (offset_x / distance) * cosines[me] + (offset_y / distance) * sines[me]
        if along < -1e-3:  # heading toward the neighbour
            braked[me] = minimum(braked[me], maximum(gamma * gap, 0.0) / -along)
    for i in range(len(braked)):
        braked[i] = maximum(braked[i], minimum(low[i], high[i]))
    return braked


@njit(cache=True)
def obstacle_tables(
    observers: NDArray,
    items: NDArray,
    sighted_at: NDArray,
    history: NDArray,
    now: int,
    period: float,
    positions: NDArray,
    radii: NDArray,
    body_radius: float,
    route_distance: float,
    cap: float,
    gamma: float,
    margin: float,
) -> tuple[NDArray, NDArray, NDArray, NDArray]:
    """``scatter_sightings``, ``update_velocities`` and ``near_obstacles`` in one call: the
    sensed positions (N, O, 2), visibility (N, O), velocity estimates (N, O, 2) and the
    robots near an obstacle, for ``SafetyLayer.filter``."""
    sensed, visible = scatter_sightings(
        observers, items, sighted_at, history.shape[1], history.shape[2]
    )
    estimates = update_velocities(history, now, sensed, visible, period)
    near = near_obstacles(
        positions,
        sensed,
        visible,
        estimates,
        radii,
        body_radius,
        route_distance,
        cap,
        gamma,
        margin,
    )
    return sensed, visible, estimates, near
