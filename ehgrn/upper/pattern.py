"""Pattern generation, the whole upper layer: proteins -> morphogen -> candidates -> clusters
-> NURBS curves -> slots (paper Section III.A, Figs. 1-2)."""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ehgrn.geometry import pairwise_distances
from ehgrn.upper.candidates import candidate_mask
from ehgrn.upper.clustering import band_components, cluster_candidates
from ehgrn.upper.fitness import fitness
from ehgrn.upper.genome import Genome
from ehgrn.upper.morphogen import morphogen_steady
from ehgrn.upper.nurbs import PatternCurve, fit_curve, ordered_band
from ehgrn.upper.options import PatternRequirement, UpperLayerOptions
from ehgrn.upper.proteins import Grid, protein_field
from ehgrn.upper.slots import curve_slots, share_slots


@dataclass(frozen=True)
class Pattern:
    """One entrapping pattern: its curve and the slots on it (m)."""

    curve: PatternCurve
    slots: NDArray
    targets: NDArray[np.int64]  # indices of the targets it surrounds

    @property
    def closed(self) -> bool:
        return self.curve.closed

    def to_dict(self) -> dict:
        return {
            "points": np.round(self.curve.samples, 4).tolist(),
            "closed": self.closed,
            "slots": np.round(self.slots, 4).tolist(),
            "targets": self.targets.tolist(),
            "length": round(self.curve.length, 4),
        }


@dataclass(frozen=True)
class PatternField:
    """Everything one regeneration computed, kept for plotting, logging and tests."""

    grid: Grid
    morphogen: NDArray  # (ny, nx)
    candidate_points: NDArray  # (N_p, 2), m
    cluster_labels: NDArray[np.int64]  # (N_p,)
    patterns: list[Pattern] = field(default_factory=list)
    fitness: float = float("nan")
    elapsed_ms: float = 0.0

    @property
    def slots(self) -> NDArray:
        """All slots of all patterns, (swarm_size, 2) when there is a pattern."""
        if not self.patterns:
            return np.zeros((0, 2))
        return np.vstack([pattern.slots for pattern in self.patterns])

    def to_dict(self) -> dict:
        return {
            "patterns": [pattern.to_dict() for pattern in self.patterns],
            "candidate_points": int(len(self.candidate_points)),
            "fitness": float(self.fitness),
            "elapsed_ms": float(self.elapsed_ms),
            "grid": {
                "x0": self.grid.x0,
                "y0": self.grid.y0,
                "resolution": self.grid.resolution,
                "nx": self.grid.nx,
                "ny": self.grid.ny,
            },
        }


def morphogen_field(
    targets: NDArray,
    obstacles: NDArray,
    genome: Genome,
    options: UpperLayerOptions,
    grid: Grid | None = None,
) -> tuple[Grid, NDArray]:
    """The grid and M on it (flattened cells). The grid covers targets and obstacles."""
    targets = np.asarray(targets, dtype=float).reshape(-1, 2)
    obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 2)
    if len(targets) == 0:
        raise ValueError("the upper layer needs at least one target")
    if not np.all(np.isfinite(targets)) or not np.all(np.isfinite(obstacles)):
        raise ValueError("target and obstacle positions must be finite")
    if grid is None:
        grid = Grid.covering(np.vstack([targets, obstacles]), options.margin, options.resolution)
    elif not np.all(grid.contains(targets)):
        raise ValueError("a target lies outside the given grid")
    cells = grid.cell_centres()
    target_protein = protein_field(cells, targets, options.protein_sigma)
    obstacle_protein = protein_field(cells, obstacles, options.protein_sigma)
    morphogen = morphogen_steady(
        target_protein,
        obstacle_protein,
        genome.theta,
        genome.regulation,
        genome.logic,
        options.slope,
    )
    return grid, morphogen


def generate_patterns(
    targets: NDArray,
    obstacles: NDArray,
    genome: Genome,
    swarm_size: int,
    options: UpperLayerOptions | None = None,
    requirement: PatternRequirement | None = None,
    grid: Grid | None = None,
    fitness_obstacles: NDArray | None = None,
) -> PatternField:
    """Run the upper layer on target and obstacle positions (m) for a swarm of ``swarm_size``.

    ``fitness_obstacles`` (default: ``obstacles``) are the obstacles Eq. 7 scores against,
    so a pattern generated blind to obstacles can still be judged by them.
    """
    started = time.perf_counter()
    options = options or UpperLayerOptions()
    requirement = requirement or PatternRequirement()
    targets = np.asarray(targets, dtype=float).reshape(-1, 2)
    obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 2)
    grid, morphogen = morphogen_field(targets, obstacles, genome, options, grid)
    mask = candidate_mask(morphogen, options.candidate_fraction)
    points = grid.cell_centres()[mask]
    labels = cluster_candidates(
        points,
        band_components(mask, grid),
        max_clusters=len(targets) + 1,
        split_ratio=options.split_ratio,
        sample_size=options.clustering_sample,
    )
    patterns = _fit_patterns(points, labels, targets, swarm_size, options)
    scored = obstacles if fitness_obstacles is None else fitness_obstacles
    return PatternField(
        grid=grid,
        morphogen=morphogen.reshape(grid.shape),
        candidate_points=points,
        cluster_labels=labels,
        patterns=patterns,
        fitness=fitness(points, targets, scored, requirement),
        elapsed_ms=1000.0 * (time.perf_counter() - started),
    )


def _fit_patterns(
    points: NDArray,
    labels: NDArray,
    targets: NDArray,
    swarm_size: int,
    options: UpperLayerOptions,
) -> list[Pattern]:
    if len(points) == 0:
        return []
    cluster_count = int(labels.max()) + 1
    centroids = np.array([points[labels == k].mean(axis=0) for k in range(cluster_count)])
    nearest_cluster = np.argmin(pairwise_distances(targets, centroids), axis=1)
    curves, owned = [], []
    for k in range(cluster_count):
        enclosed = np.flatnonzero(nearest_cluster == k)
        centre = targets[enclosed].mean(axis=0) if len(enclosed) else centroids[k]
        ordered, closed = ordered_band(points[labels == k], centre, options)
        curve = fit_curve(ordered, closed, options)
        if curve is not None:
            curves.append(curve)
            owned.append(enclosed)
    shares = share_slots(np.array([curve.length for curve in curves]), swarm_size)
    return [
        Pattern(curve, curve_slots(curve, int(share)), enclosed.astype(np.int64))
        for curve, share, enclosed in zip(curves, shares, owned, strict=True)
    ]
