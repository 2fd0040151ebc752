"""The pattern of a degenerate field (a target on or next to an obstacle): a ring that
depends only on the scene, never on the grid.

Around the centre of the cluster's targets (spread s: the farthest target from it), the ring
takes the smallest radius r >= d_min + s whose circle stays at least d_obs_min from every
obstacle. If that radius lies beyond the band (d_max + s), the ring sits on the band's outer
edge instead and is opened where it comes within d_obs_min of an obstacle (its largest clear
arc); if no arc of it is clear, the full ring of the clearing radius is used.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ehgrn.upper.nurbs import PatternCurve, circular_arc
from ehgrn.upper.options import PatternRequirement

#: Directions tested for the clear arc (0.5 degree apart).
ARC_DIRECTIONS = 720


def clearing_radius(centre: NDArray, inner: float, obstacles: NDArray, clearance: float) -> float:
    """Smallest r >= ``inner`` (m) whose circle around ``centre`` keeps ``clearance`` (m)
    from every obstacle: a circle of radius r is |r - e| from an obstacle e away."""
    distances = np.sort(np.hypot(*(np.asarray(obstacles).reshape(-1, 2) - centre).T))
    radius = inner
    for distance in distances:
        if distance - clearance < radius < distance + clearance:
            radius = distance + clearance
    return float(radius)


def degenerate_ring(
    targets: NDArray,
    obstacles: NDArray,
    requirement: PatternRequirement,
    sample_count: int,
) -> PatternCurve:
    """The ring (or its clear arc) of a cluster of ``targets`` (m) among ``obstacles`` (m)."""
    targets = np.asarray(targets, dtype=float).reshape(-1, 2)
    obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 2)
    centre = targets.mean(axis=0)
    spread = float(np.max(np.hypot(*(targets - centre).T)))
    radius = clearing_radius(centre, requirement.d_min + spread, obstacles, requirement.d_obs_min)
    outer = requirement.d_max + spread
    if radius <= outer:
        return circular_arc(centre, radius, 0.0, 2 * np.pi, sample_count)
    angles = 2 * np.pi * np.arange(ARC_DIRECTIONS) / ARC_DIRECTIONS
    points = centre + outer * np.column_stack([np.cos(angles), np.sin(angles)])
    gaps = np.hypot(*(points[:, None, :] - obstacles[None]).transpose(2, 0, 1))
    clear = np.all(gaps >= requirement.d_obs_min, axis=1)
    if not clear.any():
        return circular_arc(centre, radius, 0.0, 2 * np.pi, sample_count)
    start, length = _longest_run(clear)
    step = 2 * np.pi / ARC_DIRECTIONS
    return circular_arc(centre, outer, angles[start], (length - 1) * step, sample_count)


def _longest_run(clear: NDArray[np.bool_]) -> tuple[int, int]:
    """Start index and length of the longest cyclic run of True (not all True)."""
    count = len(clear)
    shift = int(np.argmin(clear))  # a False: unroll the cycle after it
    rolled = np.roll(clear, -shift)
    edges = np.diff(np.concatenate([[0], rolled.astype(int), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    best = int(np.argmax(ends - starts))
    return (int(starts[best]) + shift) % count, int(ends[best] - starts[best])
