"""Compiled per-step bookkeeping of ``sim.simulation.Simulation`` (numba): the physics
checks after each control step and the robot-obstacle reach test before it.

Only IEEE ``+ - * /``, ``hypot``, comparisons and selections, with NaN propagating through
minima and maxima as in numpy's reductions: the results are bit-identical to the array
version.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from ehgrn.lower.drive_kernels import maximum, minimum


@njit(cache=True)
def diverged(warning_counts: NDArray, instability_indices: NDArray, qpos: NDArray) -> bool:
    """Whether MuJoCo warned of instability (a count at ``instability_indices`` of
    ``warning_counts`` is nonzero) or ``qpos`` holds a NaN or an infinity."""
    for index in instability_indices:
        if warning_counts[index] != 0:
            return True
    for value in qpos:  # noqa: SIM110 (numba compiles no generator passed to any)
        if not np.isfinite(value):
            return True
    return False


@njit(cache=True)
def largest_speed(velocity: NDArray) -> float:
    """The largest planar speed of ``velocity`` (N, 2, m/s), 0 for none, NaN if any is."""
    largest = 0.0
    for i in range(len(velocity)):
        largest = maximum(largest, np.hypot(velocity[i, 0], velocity[i, 1]))
    return largest


@njit(cache=True)
def robot_contacts(
    first_geoms: NDArray, second_geoms: NDArray, distances: NDArray, shell_to_robot: NDArray
) -> tuple[NDArray, NDArray, NDArray, float]:
    """The contacts between two robots' shells: each one's robots and distance (m,
    negative: overlap), in contact order; and the deepest overlap (m, 0 if none)."""
    count = 0
    for c in range(len(first_geoms)):
        if shell_to_robot[first_geoms[c]] >= 0 and shell_to_robot[second_geoms[c]] >= 0:
            count += 1
    first = np.empty(count, dtype=np.int64)
    second = np.empty(count, dtype=np.int64)
    distance = np.empty(count)
    deepest = 0.0
    k = 0
    for c in range(len(first_geoms)):
        robot, other = shell_to_robot[first_geoms[c]], shell_to_robot[second_geoms[c]]
        if robot >= 0 and other >= 0:
            first[k], second[k], distance[k] = robot, other, distances[c]
            deepest = minimum(deepest, distances[c])
            k += 1
    return first, second, distance, -deepest


@njit(cache=True)
def nearest_gap(
    positions: NDArray, obstacles: NDArray, radii: NDArray, body_radius: float
) -> float:
    """The smallest surface gap (m) between a robot's body and an obstacle (NaN if any)."""
    nearest = np.inf
    for i in range(len(positions)):
        for o in range(len(obstacles)):
            distance = np.hypot(
                positions[i, 0] - obstacles[o, 0], positions[i, 1] - obstacles[o, 1]
            )
            nearest = minimum(nearest, distance - radii[o] - body_radius)
    return nearest


@njit(cache=True)
def physics_checks(
    warning_counts: NDArray,
    instability_indices: NDArray,
    qpos: NDArray,
    velocity: NDArray,
    first_geoms: NDArray,
    second_geoms: NDArray,
    distances: NDArray,
    shell_to_robot: NDArray,
) -> tuple[bool, float, NDArray, NDArray, NDArray, float]:
    """``diverged``, ``largest_speed`` and ``robot_contacts`` in one call, for
    ``Simulation._check_physics``."""
    first, second, distance, depth = robot_contacts(
        first_geoms, second_geoms, distances, shell_to_robot
    )
    return (
        diverged(warning_counts, instability_indices, qpos),
        largest_speed(velocity),
        first,
        second,
        distance,
        depth,
    )


@njit(cache=True)
def closest_approach(
    positions: NDArray, obstacles: NDArray, radii: NDArray, body_radius: float, velocity: NDArray
) -> tuple[float, float]:
    """``nearest_gap`` and ``largest_speed`` in one call, for
    ``Simulation._obstacle_within_reach``."""
    return nearest_gap(positions, obstacles, radii, body_radius), largest_speed(velocity)
