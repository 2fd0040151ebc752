"""Benchmark the full simulation loop against bare ``mj_step`` on the same model, in one run.

    python tools/bench_sim.py [--seconds S] [--robots 20,100,500,1000]

For each swarm size: one static target, robots spawned in a disc; the full loop (sensing,
upper layer at its rate, lower layer, drive, physics, contact bookkeeping) and bare
``mj_step`` with the wheel commands the full loop ended on. Also times the paper's Fig. 4
scene end to end.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import mujoco
import numpy as np

from ehgrn.scene import load_scene, parse_scene
from ehgrn.sim.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]


def swarm_scene(count: int, seconds: float):
    radius = max(3.0, 0.25 * np.sqrt(count) * 1.3)
    return parse_scene(f"""
name = "bench-{count}"
duration = {seconds}
seed = 1
[swarm]
count = {count}
spawn = {{ center = [0.0, -{radius + 6.0}], radius = {radius} }}
sensing_range = {2 * radius + 12.0}
comm_range = 5.0
[[targets]]
position = [0.0, 0.0]
""")


def measure(count: int, seconds: float) -> tuple[float, float]:
    simulation = Simulation(swarm_scene(count, seconds))
    started = time.perf_counter()
    simulation.run()
    full = time.perf_counter() - started
    model, data = simulation.model, simulation.data
    steps = int(round(seconds / model.opt.timestep))
    mujoco.mj_resetData(model, data)
    ctrl = simulation.data.ctrl.copy()
    data.ctrl[:] = ctrl
    started = time.perf_counter()
    mujoco.mj_step(model, data, steps)
    bare = time.perf_counter() - started
    return full, bare


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=10.0, help="sim seconds per size")
    parser.add_argument("--robots", default="20,100,500,1000")
    arguments = parser.parse_args()
    print(
        f"{'robots':>6} | {'full s':>7} | {'bare s':>7} | {'RTF full':>8} | {'RTF bare':>8} | ratio"
    )
    for count in [int(item) for item in arguments.robots.split(",")]:
        seconds = arguments.seconds if count <= 100 else min(arguments.seconds, 2.0)
        full, bare = measure(count, seconds)
        print(
            f"{count:6d} | {full:7.2f} | {bare:7.2f} | {seconds / full:8.2f} | "
            f"{seconds / bare:8.2f} | {full / bare:5.2f}",
            flush=True,
        )
    scene = load_scene(ROOT / "scenes" / "fig4_two_targets_moving_obstacle.toml")
    simulation = Simulation(scene)
    summary = simulation.run()
    print(
        f"\nFig. 4 scene, {scene.robot_count} robots, {scene.duration:g} s: wall "
        f"{summary.wall_time:.2f} s, real-time factor {scene.duration / summary.wall_time:.1f}"
    )


if __name__ == "__main__":
    main()
