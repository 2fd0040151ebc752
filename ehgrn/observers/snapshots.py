"""Observer that saves PNG snapshots at chosen sim times during a run."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ehgrn.observers.overlay import SNAPSHOT_SIZE, Overlay
from ehgrn.observers.render import SnapshotRenderer, snapshot_name
from ehgrn.samples import Sample
from ehgrn.upper.pattern import Pattern


def framing_points(scene, start_poses: np.ndarray) -> np.ndarray:
    """Everything a picture must hold: spawn, targets and obstacles over the whole run."""
    times = np.linspace(0.0, scene.duration, 13)
    parts = [start_poses[:, :2]]
    parts += [scene.target_positions(t) for t in times]
    parts += [scene.obstacle_positions(t) for t in times]
    parts += [
        scene.target_positions(t) + offset
        for t in (0.0, scene.duration)
        for offset in (
            [scene.requirement.d_max, 0],
            [-scene.requirement.d_max, 0],
            [0, scene.requirement.d_max],
            [0, -scene.requirement.d_max],
        )
    ]
    return np.vstack([p.reshape(-1, 2) for p in parts])


def overlay_from_sample(sample: Sample, curves: list[Pattern] | None) -> Overlay:
    return Overlay(
        time=sample.time,
        positions=sample.positions,
        headings=sample.headings,
        organising=sample.organising,
        active=sample.active,
        target_positions=sample.target_positions,
        obstacle_positions=sample.obstacle_positions,
        curves=[p.curve.samples for p in curves or []],
        slots=np.vstack([p.slots for p in curves]) if curves else np.zeros((0, 2)),
    )


class SnapshotObserver:
    def __init__(
        self,
        times: list[float],
        directory: str | Path,
        width: int = SNAPSHOT_SIZE[0],
        height: int = SNAPSHOT_SIZE[1],
    ) -> None:
        self.times = sorted(times)
        self.directory = Path(directory)
        self.width, self.height = width, height
        self.written: list[Path] = []

    def start(self, simulation) -> None:
        self.simulation = simulation
        self.renderer = SnapshotRenderer(
            simulation.render_view()[0],
            framing_points(simulation.scene, simulation.start_poses),
            self.width,
            self.height,
        )
        self.pending = list(self.times)
        self.curves = None

    def sample(self, sample: Sample) -> None:
        if sample.curves is not None:
            self.curves = sample.curves
        while self.pending and sample.time >= self.pending[0] - 1e-6:
            requested = self.pending.pop(0)
            path = self.directory / snapshot_name(requested)
            _, data = self.simulation.render_view()
            self.renderer.save(data, overlay_from_sample(sample, self.curves), path)
            self.written.append(path)

    def finish(self, simulation) -> None:
        self.renderer.close()
