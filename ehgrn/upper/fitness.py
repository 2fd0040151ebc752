"""Fitness of a morphogen field, the paper's Eq. 7 with Eq. 8 (lower is better).

Eq. 7 is a mean over candidate points of a per-point cost that depends only on where the
point is, so the cost is computed once per grid cell and a candidate mask turns it into a
fitness; a population of masks is one matrix product.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ehgrn.geometry import pairwise_distances
from ehgrn.upper.motifs import sigmoid
from ehgrn.upper.options import PatternRequirement

#: Fitness when there is no candidate point: the bound of Eq. 7 (2 for targets, 1 for obstacles).
NO_CANDIDATE_FITNESS = 3.0


def point_costs(
    points: NDArray, targets: NDArray, obstacles: NDArray, requirement: PatternRequirement
) -> tuple[NDArray, NDArray]:
    """Per-point terms of Eq. 7: the target term averaged over targets, and the obstacle term
    averaged over obstacles (zeros without obstacles). ``points`` is (C, 2), all in m."""
    targets = np.asarray(targets, dtype=float).reshape(-1, 2)
    obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 2)
    to_targets = pairwise_distances(points, targets)
    in_band = (to_targets >= requirement.d_min) & (to_targets <= requirement.d_max)
    target_term = (
        sigmoid(to_targets, requirement.d_max, requirement.k1)
        + sigmoid(requirement.d_min, to_targets, requirement.k2)
        - in_band
    ).mean(axis=1)
    if len(obstacles) == 0:
        return target_term, np.zeros(len(points))
    to_obstacles = pairwise_distances(points, obstacles)
    obstacle_term = sigmoid(requirement.d_obs_min, to_obstacles, requirement.k3).mean(axis=1)
    return target_term, obstacle_term


def fitness_of_masks(masks: NDArray[np.bool_], target_term: NDArray, obstacle_term: NDArray):
    """Eq. 7 for candidate masks (..., C) over cells whose terms come from ``point_costs``."""
    masks = np.asarray(masks)
    counts = masks.sum(axis=-1)
    total = masks.astype(float) @ (target_term + obstacle_term)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(counts > 0, total / np.maximum(counts, 1), NO_CANDIDATE_FITNESS)


def fitness(
    candidate_points: NDArray, targets: NDArray, obstacles: NDArray, requirement: PatternRequirement
) -> float:
    """Eq. 7 for one set of candidate points (N_p, 2)."""
    candidate_points = np.asarray(candidate_points, dtype=float).reshape(-1, 2)
    if len(candidate_points) == 0:
        return NO_CANDIDATE_FITNESS
    target_term, obstacle_term = point_costs(candidate_points, targets, obstacles, requirement)
    return float(np.mean(target_term + obstacle_term))
