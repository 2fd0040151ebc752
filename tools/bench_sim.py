"""Benchmark the full simulation loop against bare ``mj_step`` on the same model, in one run.

    python tools/bench_sim.py [--seconds S] [--robots 20,100,500,1000]

For each swarm size: one static target, robots spawned in a disc; the full loop (sensing,
upper layer at its rate, lower layer, drive, physics, contact bookkeeping) and bare
``mj_step`` replaying the wheel commands the full loop gave, control step by control step.
Also times the paper's Fig. 4 scene end to end, with the obstacle safety layer
(``[swarm] safety``, the default) and without it, interleaved in the same run.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import mujoco
import numpy as np

from ehgrn.scene import load_scene, parse_scene
from ehgrn.sim.simulation import Simulation
from ehgrn.upper.genome import preset
from ehgrn.upper.pattern import generate_patterns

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


def warm_up() -> float:
    """Pay the process's one-off costs (scikit-learn's first KMeans fit loads threadpoolctl and
    counts cores in a subprocess) before timing; returns what they cost (s)."""
    started = time.perf_counter()
    generate_patterns([[0.0, 0.0]], [], preset("default"), 20)
    return time.perf_counter() - started


def measure(count: int, seconds: float) -> tuple[float, float]:
    """Wall time (s) of the full loop, and of bare ``mj_step`` replaying the same wheel
    commands into the same model (so both move the robots alike)."""
    simulation = Simulation(swarm_scene(count, seconds))
    commands = []
    step = simulation.control_step

    def recorded(index: int) -> None:
        step(index)
        commands.append(simulation.data.ctrl.copy())

    simulation.control_step = recorded
    started = time.perf_counter()
    simulation.run()
    full = time.perf_counter() - started
    model, data = simulation.model, simulation.data
    mujoco.mj_resetDataKeyframe(model, data, simulation.arena.spawn_key)
    mujoco.mj_forward(model, data)
    substeps = simulation.physics_per_control
    started = time.perf_counter()
    for ctrl in commands:
        data.ctrl[:] = ctrl
        mujoco.mj_step(model, data, substeps)
    bare = time.perf_counter() - started
    return full, bare


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--seconds",
        type=float,
        default=36.0,
        help="sim seconds per size (default 36, a paper scene's length)",
    )
    parser.add_argument("--robots", default="20,100,500,1000")
    parser.add_argument("--repeats", type=int, default=3, help="interleaved repeats (median)")
    arguments = parser.parse_args()
    print(f"one-off start-up of the first upper-layer run (excluded below): {warm_up():.3f} s\n")
    print("| robots | sim s | full loop s | bare mj_step s | RTF full | RTF bare | full / bare |")
    print("|---|---|---|---|---|---|---|")
    for count in [int(item) for item in arguments.robots.split(",")]:
        seconds = arguments.seconds if count <= 100 else min(arguments.seconds, 2.0)
        repeats = arguments.repeats if count <= 100 else 1
        runs = [measure(count, seconds) for _ in range(repeats)]
        full = float(np.median([run[0] for run in runs]))
        bare = float(np.median([run[1] for run in runs]))
        print(
            f"| {count} | {seconds:g} | {full:.2f} | {bare:.2f} | {seconds / full:.2f} | "
            f"{seconds / bare:.2f} | {full / bare:.2f} |",
            flush=True,
        )
    scene = load_scene(ROOT / "scenes" / "fig4_two_targets_moving_obstacle.toml")
    variants = {"with safety layer": scene, "without": dataclasses.replace(scene, safety=False)}
    walls = {label: [] for label in variants}
    for _ in range(arguments.repeats):
        for label, variant in variants.items():
            walls[label].append(Simulation(variant).run().wall_time)
    for label, times in walls.items():
        wall = float(np.median(times))
        print(
            f"\nFig. 4 scene {label}, {scene.robot_count} robots, {scene.duration:g} s: wall "
            f"{wall:.2f} s, real-time factor {scene.duration / wall:.1f} "
            f"(median of {arguments.repeats})"
        )


if __name__ == "__main__":
    main()
