"""Observer that saves PNG snapshots at chosen sim times during a run."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ehgrn.observers.framing import Framer
from ehgrn.observers.overlay import SNAPSHOT_SIZE, Overlay
from ehgrn.observers.render import SnapshotRenderer, snapshot_name
from ehgrn.samples import Sample
from ehgrn.upper.pattern import Pattern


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
        scene = simulation.scene
        self.renderer = SnapshotRenderer(
            simulation.render_view()[0], self.width, self.height, scene.obstacle_radii
        )
        self.framer = Framer(scene, simulation.start_poses, self.width / self.height)
        self.pending = list(self.times)
        self.curves = None

    def sample(self, sample: Sample) -> None:
        """Every sample moves the frame (a following frame is smoothed over them all)."""
        if sample.curves is not None:
            self.curves = sample.curves
        if not self.pending:
            return
        overlay = overlay_from_sample(sample, self.curves)
        frame = self.framer.update(overlay)
        while self.pending and sample.time >= self.pending[0] - 1e-6:
            requested = self.pending.pop(0)
            path = self.directory / snapshot_name(requested)
            _, data = self.simulation.render_view()
            self.renderer.save(data, overlay, frame, path)
            self.written.append(path)

    def finish(self, simulation) -> None:
        self.renderer.close()
