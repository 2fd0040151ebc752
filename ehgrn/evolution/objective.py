"""Eq. 7 averaged over environments, for a whole population at once.

Per environment (and per cluster of its targets, as ``generate_patterns`` does) the grid, the
protein fields and the per-cell terms of Eq. 7 do not depend on the genome, so they are
computed once; a generation is then one morphogen evaluation of shape (population, cells) per
cluster, in float32, and a masked matrix product.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ehgrn.evolution.environments import Environment
from ehgrn.upper.candidates import candidate_mask
from ehgrn.upper.fitness import NO_CANDIDATE_FITNESS, point_costs
from ehgrn.upper.genome import decode
from ehgrn.upper.grid import SceneScale, cluster_grid, nearby_obstacles, target_clusters
from ehgrn.upper.morphogen import morphogen_steady
from ehgrn.upper.options import PatternRequirement, UpperLayerOptions
from ehgrn.upper.proteins import protein_on_grid

MEMBERS_PER_PASS = 8


@dataclass(frozen=True)
class PreparedCluster:
    target_protein: NDArray
    obstacle_protein: NDArray
    target_term: NDArray
    obstacle_term: NDArray


def prepare(
    environment: Environment, options: UpperLayerOptions, requirement: PatternRequirement
) -> list[PreparedCluster]:
    """Per cluster of targets, the same grid and fields as ``generate_patterns`` uses; Eq. 7's
    terms still average over every target and obstacle of the environment."""
    targets, obstacles = environment.target_array, environment.obstacle_array
    scale = SceneScale.of(requirement, options)
    prepared = []
    for members in target_clusters(targets, scale.linkage(requirement)):
        grid = cluster_grid(targets[members], scale)
        cells = grid.cell_centres()
        near = obstacles[nearby_obstacles(obstacles, grid, scale)]
        target_term, obstacle_term = point_costs(cells, targets, obstacles, requirement)
        prepared.append(
            PreparedCluster(
                protein_on_grid(grid, targets[members], scale.target_sigma).astype(np.float32),
                protein_on_grid(grid, near, scale.obstacle_sigma).astype(np.float32),
                target_term,
                obstacle_term,
            )
        )
    return prepared


class Objective:
    """Mean Eq. 7 fitness over environments of continuous 26-vectors (lower is better)."""

    def __init__(
        self,
        environments: Sequence[Environment],
        options: UpperLayerOptions,
        requirement: PatternRequirement,
    ) -> None:
        self.options = options
        self.prepared = [prepare(env, options, requirement) for env in environments]

    def per_environment(self, vectors: NDArray) -> NDArray:
        """Fitness (P, E) of each member in each environment, ``MEMBERS_PER_PASS`` members at a
        time so that the temporaries stay in cache."""
        theta, regulation, logic = decode(np.atleast_2d(vectors))
        theta = theta.astype(np.float32)
        result = np.empty((len(theta), len(self.prepared)))
        for start in range(0, len(theta), MEMBERS_PER_PASS):
            part = slice(start, start + MEMBERS_PER_PASS)
            for column, clusters in enumerate(self.prepared):
                totals, counts = 0.0, 0
                for cluster in clusters:
                    morphogen = morphogen_steady(
                        cluster.target_protein,
                        cluster.obstacle_protein,
                        theta[part],
                        regulation[part],
                        logic[part],
                        self.options.slope,
                    )
                    masks = candidate_mask(morphogen, self.options.candidate_fraction)
                    totals = totals + masks @ (cluster.target_term + cluster.obstacle_term)
                    counts = counts + masks.sum(axis=-1)
                with np.errstate(invalid="ignore", divide="ignore"):
                    result[part, column] = np.where(
                        counts > 0, totals / np.maximum(counts, 1), NO_CANDIDATE_FITNESS
                    )
        return result

    def __call__(self, vectors: NDArray) -> NDArray:
        return self.per_environment(vectors).mean(axis=1)


_WORKER_OBJECTIVE: Objective | None = None


def _start_worker(environments, options, requirement) -> None:
    """Workers ignore Ctrl-C: the main process alone handles it (no worker tracebacks)."""
    import signal

    global _WORKER_OBJECTIVE
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    _WORKER_OBJECTIVE = Objective(environments, options, requirement)


def _evaluate_in_worker(vectors: NDArray) -> NDArray:
    return _WORKER_OBJECTIVE.per_environment(vectors)


class ParallelObjective:
    """The same objective with the population split over worker processes (a context
    manager: the workers stop on exit)."""

    def __init__(
        self,
        environments: Sequence[Environment],
        options: UpperLayerOptions,
        requirement: PatternRequirement,
        workers: int,
    ) -> None:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        self.workers = max(1, workers)
        self.local = Objective(environments, options, requirement) if self.workers == 1 else None
        self.pool = None
        if self.workers > 1:
            self.pool = ProcessPoolExecutor(
                self.workers,
                mp_context=multiprocessing.get_context("fork"),
                initializer=_start_worker,
                initargs=(environments, options, requirement),
            )

    def per_environment(self, vectors: NDArray) -> NDArray:
        vectors = np.atleast_2d(vectors)
        if self.pool is None:
            return self.local.per_environment(vectors)
        chunks = np.array_split(vectors, self.workers)
        return np.vstack(list(self.pool.map(_evaluate_in_worker, chunks)))

    def __call__(self, vectors: NDArray) -> NDArray:
        return self.per_environment(vectors).mean(axis=1)

    def __enter__(self) -> ParallelObjective:
        return self

    def __exit__(self, *_) -> None:
        if self.pool is not None:
            self.pool.shutdown(cancel_futures=True)
