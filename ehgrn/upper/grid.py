"""The upper layer's grids: their scale, one grid per cluster of nearby targets, a size limit.

Every length of the upper layer (cell size, margin, protein widths, band depth) is set at the
reference band of the paper (d_min = 2, d_max = 4, d_obs_min = 4 m) and scaled to the scene:
target lengths by ``(d_min + d_max) / 6``, the obstacle protein by ``d_obs_min / 4``. The
regulation thresholds act on protein levels, which depend on distance only through
``d / sigma``, so a genome makes the same band, scaled, at any scale (docs/model.md).

Targets are clustered by single linkage: two targets closer than ``2 (d_max + sigma)`` share a
cluster (their bands or protein fields could touch); each cluster gets its own grid covering
its targets with the margin. Far-apart targets never make one giant grid. A cluster that
would still need more than ``MAX_CELLS`` cells is refused before anything is allocated.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from ehgrn.errors import InputError
from ehgrn.upper.options import PatternRequirement, UpperLayerOptions
from ehgrn.upper.proteins import Grid

#: The paper's band, at which every length of ``UpperLayerOptions`` is given.
REFERENCE = PatternRequirement()
#: Most cells one cluster's grid may have (about 16 MB per float64 field).
MAX_CELLS = 2_000_000
#: Obstacles further than this many obstacle-protein widths from a grid leave it untouched.
OBSTACLE_REACH = 4.0


class GridTooLarge(ValueError):
    """One cluster of targets would need more grid cells than ``MAX_CELLS``."""


@dataclass(frozen=True)
class SceneScale:
    """The upper layer's lengths (m) for one scene's requirement."""

    length: float  # scale of target lengths: (d_min + d_max) / (reference d_min + d_max)
    resolution: float
    margin: float
    target_sigma: float
    obstacle_sigma: float
    band_width: float

    @classmethod
    def of(cls, requirement: PatternRequirement, options: UpperLayerOptions) -> SceneScale:
        length = (requirement.d_min + requirement.d_max) / (REFERENCE.d_min + REFERENCE.d_max)
        obstacle = requirement.d_obs_min / REFERENCE.d_obs_min
        return cls(
            length=length,
            resolution=options.resolution * length,
            margin=options.margin * length,
            target_sigma=options.protein_sigma * length,
            obstacle_sigma=options.protein_sigma * obstacle,
            band_width=options.band_width * length,
        )

    def linkage(self, requirement: PatternRequirement) -> float:
        """Targets closer than this (m) share a grid: 2 (d_max + sigma)."""
        return 2.0 * (requirement.d_max + self.target_sigma)


def target_clusters(targets: NDArray, linkage: float) -> list[NDArray[np.int64]]:
    """Single-linkage clusters of targets (T, 2) at ``linkage`` (m): index arrays, each sorted,
    ordered by their first target. A KD-tree finds the close pairs (no T x T table)."""
    targets = np.ascontiguousarray(targets, dtype=float).reshape(-1, 2)
    clusters = _target_clusters(targets.tobytes(), float(linkage))
    return [np.array(members, dtype=np.intp) for members in clusters]


@lru_cache(maxsize=256)
def _target_clusters(positions: bytes, linkage: float) -> tuple[tuple[int, ...], ...]:
    """``target_clusters`` on targets given as their bytes, kept for the targets of the
    last regenerations (each regeneration asks again for the same ones)."""
    targets = np.frombuffer(positions, dtype=float).reshape(-1, 2)
    count = len(targets)
    pairs = cKDTree(targets).query_pairs(linkage, output_type="ndarray")
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(count, count))
    _, labels = connected_components(graph, directed=False)
    _, first = np.unique(labels, return_index=True)
    return tuple(tuple(np.flatnonzero(labels == labels[i]).tolist()) for i in np.sort(first))


def cluster_cells(targets: NDArray, scale: SceneScale) -> int:
    """Cells of the grid covering ``targets`` (m) with the margin, computed, not allocated."""
    targets = np.asarray(targets, dtype=float).reshape(-1, 2)
    extent = targets.max(axis=0) - targets.min(axis=0) + 2.0 * scale.margin
    return int(np.prod(np.ceil(extent / scale.resolution) + 1))


def cluster_grid(targets: NDArray, scale: SceneScale) -> Grid:
    """The grid of one cluster; ``GridTooLarge`` rather than allocating more than the limit."""
    cells = cluster_cells(targets, scale)
    if cells > MAX_CELLS:
        raise GridTooLarge(
            f"a cluster of {len(targets)} targets needs {cells} grid cells, more than the "
            f"limit of {MAX_CELLS}"
        )
    return Grid.covering(targets, scale.margin, scale.resolution)


def nearby_obstacles(obstacles: NDArray, grid: Grid, scale: SceneScale) -> NDArray[np.bool_]:
    """Obstacles (O, 2) whose protein reaches the grid (within ``OBSTACLE_REACH`` widths)."""
    obstacles = np.asarray(obstacles, dtype=float).reshape(-1, 2)
    low = np.array([grid.x0, grid.y0])
    high = low + grid.resolution * (np.array([grid.nx, grid.ny]) - 1)
    outside = np.maximum(np.maximum(low - obstacles, obstacles - high), 0.0)
    return np.hypot(outside[:, 0], outside[:, 1]) <= OBSTACLE_REACH * scale.obstacle_sigma


def check_grid(
    targets_over_time: NDArray,
    requirement: PatternRequirement,
    options: UpperLayerOptions | None = None,
    source: str = "<scene>",
) -> int:
    """Refuse, before a run, target layouts whose grid would exceed ``MAX_CELLS``.

    ``targets_over_time`` is (S, T, 2): the targets (m) at S sampled times. Returns the
    largest cluster's cell count; raises ``InputError`` naming the limit. A robot group that
    knows only some targets clusters a subset of them, so it never needs more.
    """
    options = options or UpperLayerOptions()
    scale = SceneScale.of(requirement, options)
    layouts = np.asarray(targets_over_time, dtype=float).reshape(
        -1, *np.shape(targets_over_time)[-2:]
    )
    largest = 0
    for targets in layouts:
        for members in target_clusters(targets, scale.linkage(requirement)):
            largest = max(largest, cluster_cells(targets[members], scale))
    if largest > MAX_CELLS:
        raise InputError(
            source,
            "targets",
            f"the upper layer would need {largest} grid cells for one cluster of targets "
            f"(targets closer than {scale.linkage(requirement):g} m share a grid); the limit "
            f"is {MAX_CELLS}",
        )
    return largest
