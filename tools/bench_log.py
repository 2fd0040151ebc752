"""Benchmark the cost of logging, in one run: the Fig. 4 scene with and without ``--log``.

    python tools/bench_log.py [--repeats N]

Both runs carry the metrics observer, as every ``ehgrn run`` does. Prints wall time with and
without the log (median of N alternating runs), their ratio, and the log's size per
robot-second.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import numpy as np

from ehgrn.observers.mcap_log import McapLogger
from ehgrn.observers.metrics_observer import MetricsObserver
from ehgrn.scene import load_scene
from ehgrn.sim.simulation import Simulation

SCENE = Path(__file__).resolve().parents[1] / "scenes" / "fig4_two_targets_moving_obstacle.toml"


def timed(with_log: bool, folder: Path) -> tuple[float, int]:
    scene = load_scene(SCENE)
    simulation = Simulation(scene, observers=[MetricsObserver()])
    path = folder / "bench.mcap"
    if with_log:
        simulation.observers.append(McapLogger.of(path, simulation))
    summary = simulation.run()
    return summary.wall_time, path.stat().st_size if with_log else 0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    repeats = parser.parse_args().repeats
    scene = load_scene(SCENE)
    with tempfile.TemporaryDirectory() as folder:
        bare, logged, size = [], [], 0
        for _ in range(repeats):
            bare.append(timed(False, Path(folder))[0])
            wall, size = timed(True, Path(folder))
            logged.append(wall)
    without, with_log = float(np.median(bare)), float(np.median(logged))
    robot_seconds = scene.robot_count * scene.duration
    print(
        f"Fig. 4 scene, {scene.robot_count} robots, {scene.duration:g} s, log at "
        f"{scene.rates.log:g} Hz"
    )
    print(
        f"wall time without log: {without:.2f} s; with log: {with_log:.2f} s; "
        f"ratio {with_log / without:.3f}"
    )
    print(f"log size: {size / 1e6:.2f} MB = {size / robot_seconds / 1e3:.1f} kB per robot-second")


if __name__ == "__main__":
    main()
