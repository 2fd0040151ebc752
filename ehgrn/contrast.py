"""The paper's Fig. 5 contrast: obstacles in the upper layer versus the lower layer alone,
measured during the obstacle's passage."""

from __future__ import annotations

import dataclasses

import numpy as np

from ehgrn.geometry import pairwise_distances
from ehgrn.metrics import window_metrics
from ehgrn.observers.metrics_observer import MetricsObserver
from ehgrn.scene import Scene
from ehgrn.sim.simulation import Simulation


def passage_window(scene: Scene, reach: float | None = None) -> tuple[float, float]:
    """First and last time (s) an obstacle is within ``reach`` (default d_obs_min + d_max / 2,
    where it starts to bend the band) of a target; the whole run when it never is."""
    requirement = scene.requirement
    reach = reach if reach is not None else requirement.d_obs_min + requirement.d_max / 2
    times = np.linspace(0.0, scene.duration, int(scene.duration * 10) + 1)
    if not scene.obstacles:
        return 0.0, scene.duration
    close = [
        t
        for t in times
        if pairwise_distances(scene.obstacle_positions(t), scene.target_positions(t)).min() < reach
    ]
    return (float(close[0]), float(close[-1])) if close else (0.0, scene.duration)


def fig5_contrast(scene: Scene) -> dict[str, dict]:
    """Run the scene with obstacles in the upper layer and without; metrics in the passage.
    Both arms run without the safety layer (``[swarm] safety``), as the paper's method."""
    start, end = passage_window(scene)
    table = {}
    for label, in_upper in (
        ("adaptive (upper + lower layer)", True),
        ("lower layer only (H-GRN)", False),
    ):
        variant = dataclasses.replace(scene, obstacles_in_upper_layer=in_upper, safety=False)
        metrics = MetricsObserver()
        Simulation(variant, observers=[metrics]).run()
        requirement = scene.requirement
        table[label] = window_metrics(
            metrics.rows, start, end, requirement.d_min, requirement.d_max, requirement.d_obs_min
        )
    return table
