"""Collects the metric rows of a run beside the loop (never inside the controller)."""

from __future__ import annotations

import numpy as np

from ehgrn.metrics import MetricSample, compute_metrics
from ehgrn.samples import Sample


def metric_row(sample: Sample) -> MetricSample:
    return MetricSample(
        time=sample.time,
        positions=sample.positions,
        steering_to=sample.steering_to,
        active=sample.active,
        target_positions=sample.target_positions,
        obstacle_positions=sample.obstacle_positions,
        pattern_count=sample.pattern_count,
        new_robot_contacts=sample.new_robot_contacts,
        max_speed_since_last=sample.max_speed_since_last,
        min_clearance_since_last=sample.min_clearance_since_last,
        new_obstacle_contacts=sample.new_obstacle_contacts,
        pattern_slots=(
            # rounded as the log keeps them, so that log and run metrics agree
            tuple(np.round(p.slots, 4) for p in sample.curves)
            if sample.curves is not None
            else None
        ),
    )


class MetricsObserver:
    def __init__(self) -> None:
        self.rows: list[MetricSample] = []
        self.metrics: dict | None = None

    def start(self, simulation) -> None:
        self.rows.clear()

    def sample(self, sample: Sample) -> None:
        self.rows.append(metric_row(sample))

    def finish(self, simulation) -> None:
        scene = simulation.scene
        if not self.rows:
            return
        complete = simulation.time >= scene.duration - 0.5 / scene.rates.control
        self.metrics = compute_metrics(
            self.rows,
            scene.name,
            scene.duration if complete else self.rows[-1].time,
            scene.requirement.d_min,
            scene.requirement.d_max,
            bool(scene.obstacles),
            getattr(simulation, "wall_time", None),
            complete=complete,
        )
