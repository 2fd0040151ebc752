"""Pattern generation, the whole upper layer: proteins -> morphogen -> candidates -> clusters
-> NURBS curves -> slots (paper Section III.A, Figs. 1-2).

The targets are first clustered by distance (``ehgrn.upper.grid``); each cluster gets its
own grid, scaled to the scene's d_min, d_max and d_obs_min, and its own morphogen field. A
degenerate field (``ehgrn.upper.candidates``) gives the scene-only ring of
``ehgrn.upper.degenerate`` instead of candidates. A cluster's result depends only on its
targets and the obstacles near its grid, so a ``ClusterCache`` reuses it while they stand.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

from ehgrn.geometry import pairwise_distances
from ehgrn.upper.candidates import above_threshold, degenerate
from ehgrn.upper.clustering import band_components, cluster_candidates
from ehgrn.upper.degenerate import degenerate_ring
from ehgrn.upper.fitness import fitness
from ehgrn.upper.genome import Genome
from ehgrn.upper.grid import SceneScale, cluster_grid, nearby_obstacles, target_clusters
from ehgrn.upper.morphogen import TargetTerms, morphogen_settled, morphogen_steady
from ehgrn.upper.motifs import Logic
from ehgrn.upper.nurbs import PatternCurve, fit_curve, ordered_band
from ehgrn.upper.options import PatternRequirement, UpperLayerOptions
from ehgrn.upper.proteins import Grid, protein_on_grid
from ehgrn.upper.slots import min_spacing, ring_slots, share_slots


@dataclass(frozen=True)
class Pattern:
    """One entrapping pattern: its curve, the slots on it (m), and any outer rings that hold
    the slots its curve had no room for."""

    curve: PatternCurve
    slots: NDArray
    targets: NDArray[np.int64]  # indices of the targets it surrounds
    rings: tuple[PatternCurve, ...] = ()

    @property
    def closed(self) -> bool:
        return self.curve.closed

    @property
    def min_slot_spacing(self) -> float | None:
        """Smallest distance (m) between two of its slots (None for fewer than two)."""
        return min_spacing(self.slots)

    def to_dict(self) -> dict:
        return {
            "points": np.round(self.curve.samples, 4).tolist(),
            "closed": self.closed,
            "slots": np.round(self.slots, 4).tolist(),
            "targets": self.targets.tolist(),
            "length": round(self.curve.length, 4),
            "rings": [np.round(ring.samples, 4).tolist() for ring in self.rings],
            "min_slot_spacing": self.min_slot_spacing,
        }


@dataclass(frozen=True)
class ClusterField:
    """One cluster's grid and morphogen field, and whether the field was degenerate."""

    grid: Grid
    morphogen: NDArray  # (ny, nx)
    targets: NDArray[np.int64]
    degenerate: bool

    def to_dict(self) -> dict:
        grid = self.grid
        return {
            "x0": grid.x0,
            "y0": grid.y0,
            "resolution": grid.resolution,
            "nx": grid.nx,
            "ny": grid.ny,
            "targets": self.targets.tolist(),
            "degenerate": self.degenerate,
        }


@dataclass(frozen=True)
class PatternField:
    """Everything one regeneration computed, kept for plotting, logging and tests.

    ``grid`` and ``morphogen`` are those of the first cluster; ``clusters`` holds them all.
    """

    grid: Grid
    morphogen: NDArray  # (ny, nx)
    candidate_points: NDArray  # (N_p, 2), m
    cluster_labels: NDArray[np.int64]  # (N_p,)
    patterns: list[Pattern] = field(default_factory=list)
    fitness: float = float("nan")
    elapsed_ms: float = 0.0
    clusters: list[ClusterField] = field(default_factory=list)

    @property
    def slots(self) -> NDArray:
        """All slots of all patterns, (swarm_size, 2) when there is a pattern."""
        if not self.patterns:
            return np.zeros((0, 2))
        return np.vstack([pattern.slots for pattern in self.patterns])

    @property
    def min_slot_spacing(self) -> float | None:
        """Smallest distance (m) between two slots of the same pattern (None: no such pair)."""
        spacings = [p.min_slot_spacing for p in self.patterns]
        spacings = [s for s in spacings if s is not None]
        return min(spacings) if spacings else None

    def to_dict(self) -> dict:
        return {
            "patterns": [pattern.to_dict() for pattern in self.patterns],
            "candidate_points": int(len(self.candidate_points)),
            "fitness": float(self.fitness),
            "elapsed_ms": float(self.elapsed_ms),
            "min_slot_spacing": self.min_slot_spacing,
            "grid": self.clusters[0].to_dict() if self.clusters else None,
            "clusters": [cluster.to_dict() for cluster in self.clusters],
        }


@dataclass(frozen=True)
class _ClusterResult:
    """What one cluster gives, before the swarm is shared: curves with their centres and the
    (global) indices of the targets each encloses."""

    field: ClusterField
    candidate_points: NDArray
    labels: NDArray[np.int64]
    curves: tuple[tuple[PatternCurve, NDArray, NDArray[np.int64]], ...]


class ClusterCache:
    """The last ``size`` cluster results, by their inputs (targets, nearby obstacles, genome,
    options): a regeneration recomputes only the clusters whose inputs changed."""

    def __init__(self, size: int = 128) -> None:
        self.size = size
        self._results: OrderedDict[bytes, _ClusterResult] = OrderedDict()
        self.hits = 0
        self.misses = 0

    def get(self, key: bytes) -> _ClusterResult | None:
        result = self._results.get(key)
        if result is not None:
            self._results.move_to_end(key)
            self.hits += 1
        return result

    def put(self, key: bytes, result: _ClusterResult) -> None:
        self.misses += 1
        self._results[key] = result
        while len(self._results) > self.size:
            self._results.popitem(last=False)


def morphogen_field(
    targets: NDArray,
    obstacles: NDArray,
    genome: Genome,
    options: UpperLayerOptions,
    grid: Grid | None = None,
    requirement: PatternRequirement | None = None,
) -> tuple[Grid, NDArray]:
    """The grid and M on it (flattened cells) for one cluster of targets; the grid covers
    the targets with the scaled margin unless given."""
    targets = np.asarray(targets, dtype=float).reshape(-1, 2)
    obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 2)
    if len(targets) == 0:
        raise ValueError("the upper layer needs at least one target")
    if not np.all(np.isfinite(targets)) or not np.all(np.isfinite(obstacles)):
        raise ValueError("target and obstacle positions must be finite")
    scale = SceneScale.of(requirement or PatternRequirement(), options)
    if grid is None:
        grid = cluster_grid(targets, scale)
    elif not np.all(grid.contains(targets)):
        raise ValueError("a target lies outside the given grid")
    obstacle_protein = protein_on_grid(grid, obstacles, scale.obstacle_sigma)
    if np.any(genome.logic == Logic.XOR):
        morphogen = morphogen_steady(
            _target_protein(grid, targets.tobytes(), scale.target_sigma),
            obstacle_protein,
            genome.theta,
            genome.regulation,
            genome.logic,
            options.slope,
        )
    else:
        terms = _target_terms(grid, targets, scale.target_sigma, genome, options.slope)
        morphogen = morphogen_settled(obstacle_protein, terms)
    return grid, morphogen


@lru_cache(maxsize=32)
def _target_protein(grid: Grid, targets: bytes, sigma: float) -> NDArray:
    """p1 on ``grid`` for targets given as their bytes, shared read-only by the
    regenerations whose targets did not move (an obstacle's move changes only p2)."""
    protein = protein_on_grid(grid, np.frombuffer(targets, dtype=float).reshape(-1, 2), sigma)
    protein.flags.writeable = False
    return protein


#: Cells the kept ``TargetTerms`` may hold in all (four float64 values per cell, 32 MB).
TARGET_TERMS_CELLS = 1_000_000
_TARGET_TERMS: OrderedDict[tuple, TargetTerms] = OrderedDict()


def _target_terms(
    grid: Grid, targets: NDArray, sigma: float, genome: Genome, slope: float
) -> TargetTerms:
    """The ``TargetTerms`` of p1 on ``grid`` and ``genome``, shared by the regenerations
    whose targets did not move; the least recently used go first beyond
    ``TARGET_TERMS_CELLS``."""
    key = (
        grid,
        targets.tobytes(),
        sigma,
        genome.theta.tobytes(),
        genome.regulation.tobytes(),
        genome.logic.tobytes(),
        slope,
    )
    terms = _TARGET_TERMS.get(key)
    if terms is not None:
        _TARGET_TERMS.move_to_end(key)
        return terms
    protein = _target_protein(grid, key[1], sigma)
    terms = TargetTerms(protein, genome.theta, genome.regulation, genome.logic, slope)
    _TARGET_TERMS[key] = terms
    held = sum(kept.cells for kept in _TARGET_TERMS.values())
    while len(_TARGET_TERMS) > 1 and held > TARGET_TERMS_CELLS:
        held -= _TARGET_TERMS.popitem(last=False)[1].cells
    return terms


def generate_patterns(
    targets: NDArray,
    obstacles: NDArray,
    genome: Genome,
    swarm_size: int,
    options: UpperLayerOptions | None = None,
    requirement: PatternRequirement | None = None,
    grid: Grid | None = None,
    fitness_obstacles: NDArray | None = None,
    cache: ClusterCache | None = None,
) -> PatternField:
    """Run the upper layer on target and obstacle positions (m) for a swarm of ``swarm_size``.

    ``fitness_obstacles`` (default: ``obstacles``) are the obstacles Eq. 7 scores against,
    so a pattern generated blind to obstacles can still be judged by them. A given ``grid``
    holds every target as one cluster. ``GridTooLarge`` (a ``ValueError``) if a cluster
    would need more cells than the limit.
    """
    started = time.perf_counter()
    options = options or UpperLayerOptions()
    requirement = requirement or PatternRequirement()
    targets = np.asarray(targets, dtype=float).reshape(-1, 2)
    obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 2)
    if len(targets) == 0:
        raise ValueError("the upper layer needs at least one target")
    if not np.all(np.isfinite(targets)) or not np.all(np.isfinite(obstacles)):
        raise ValueError("target and obstacle positions must be finite")
    scale = SceneScale.of(requirement, options)
    if grid is None:
        groups = target_clusters(targets, scale.linkage(requirement))
    else:
        groups = [np.arange(len(targets))]
    results = [
        _cluster(targets, members, obstacles, genome, options, requirement, scale, grid, cache)
        for members in groups
    ]
    curves = [curve for result in results for curve in result.curves]
    shares = share_slots(np.array([curve.length for curve, _, _ in curves]), swarm_size)
    patterns = []
    for (curve, centre, enclosed), share in zip(curves, shares, strict=True):
        slots, rings = ring_slots(
            curve,
            centre,
            int(share),
            options.slot_spacing,
            options,
            anchors=targets[enclosed],
            band=(requirement.d_min, requirement.d_max),
        )
        patterns.append(Pattern(curve, slots, enclosed, tuple(rings)))
    points = np.vstack([result.candidate_points for result in results])
    labels, offset = [], 0
    for result in results:
        labels.append(result.labels + offset)
        offset += int(result.labels.max()) + 1 if len(result.labels) else 0
    scored = obstacles if fitness_obstacles is None else fitness_obstacles
    first = results[0].field
    return PatternField(
        grid=first.grid,
        morphogen=first.morphogen,
        candidate_points=points,
        cluster_labels=np.concatenate(labels).astype(np.int64),
        patterns=patterns,
        fitness=fitness(points, targets, scored, requirement),
        elapsed_ms=1000.0 * (time.perf_counter() - started),
        clusters=[result.field for result in results],
    )


def _cluster(
    targets: NDArray,
    members: NDArray[np.int64],
    obstacles: NDArray,
    genome: Genome,
    options: UpperLayerOptions,
    requirement: PatternRequirement,
    scale: SceneScale,
    grid: Grid | None,
    cache: ClusterCache | None,
) -> _ClusterResult:
    own = targets[members]
    grid = grid or cluster_grid(own, scale)
    near = obstacles[nearby_obstacles(obstacles, grid, scale)]
    key = None
    if cache is not None:
        key = (
            b"|".join(
                np.ascontiguousarray(part, dtype=float).tobytes()
                for part in (own, near, members, genome.theta, genome.regulation, genome.logic)
            )
            + repr((grid, options, requirement)).encode()
        )
        cached = cache.get(key)
        if cached is not None:
            return cached
    grid, morphogen = morphogen_field(own, near, genome, options, grid, requirement)
    above = above_threshold(morphogen, options.candidate_fraction)
    flat = bool(degenerate(morphogen, above))
    field_ = ClusterField(grid, morphogen.reshape(grid.shape), members.astype(np.int64), flat)
    if flat:
        ring = degenerate_ring(own, near, requirement, options.curve_samples)
        curves = ((ring, own.mean(axis=0), members.astype(np.int64)),)
        result = _ClusterResult(field_, np.zeros((0, 2)), np.zeros(0, dtype=np.int64), curves)
    else:
        points = grid.cell_centres()[above]
        labels = cluster_candidates(
            points,
            band_components(above, grid),
            max_clusters=len(own) + 1,
            split_ratio=options.split_ratio,
            sample_size=options.clustering_sample,
        )
        curves = _fit_curves(points, labels, own, members, options, scale)
        if not curves and len(points):
            curves = (_whole_band_curve(points, own, near, members, options, requirement, scale),)
        result = _ClusterResult(field_, points, labels, curves)
    if cache is not None:
        cache.put(key, result)
    return result


def _whole_band_curve(points, own, near, members, options, requirement, scale) -> tuple:
    """When no k-means cluster of a band holds enough points for a curve (a few isolated
    peak cells), one curve through all of them, or the scene's ring if even that fails."""
    centre = own.mean(axis=0)
    ordered, closed = ordered_band(points, centre, options, scale.band_width)
    curve = fit_curve(ordered, closed, options)
    if curve is None:
        curve = degenerate_ring(own, near, requirement, options.curve_samples)
    return curve, centre, members.astype(np.int64)


def _fit_curves(
    points: NDArray,
    labels: NDArray,
    targets: NDArray,
    members: NDArray[np.int64],
    options: UpperLayerOptions,
    scale: SceneScale,
) -> tuple:
    if len(points) == 0:
        return ()
    cluster_count = int(labels.max()) + 1
    centroids = np.array([points[labels == k].mean(axis=0) for k in range(cluster_count)])
    nearest_cluster = np.argmin(pairwise_distances(targets, centroids), axis=1)
    curves = []
    for k in range(cluster_count):
        enclosed = np.flatnonzero(nearest_cluster == k)
        centre = targets[enclosed].mean(axis=0) if len(enclosed) else centroids[k]
        ordered, closed = ordered_band(points[labels == k], centre, options, scale.band_width)
        curve = fit_curve(ordered, closed, options)
        if curve is not None:
            curves.append((curve, centre, members[enclosed].astype(np.int64)))
    return tuple(curves)
