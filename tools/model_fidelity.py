"""Fidelity and cost of the robot base and physics rate, side by side in one run.

    python tools/model_fidelity.py [--robots 400]

For each base (free, planar) and rate (200, 100 Hz; planar also 80 Hz): the five probes of
``ehgrn.sim.fidelity`` (straight drive, turn in place, head-on crash, push by an obstacle)
and the bare ``mj_step`` cost of a grid of robots under random wheel commands
(microseconds per robot per simulated second), with MuJoCo's sleeping off and on.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import mujoco
import numpy as np

from ehgrn.scene import Physics, Rates, parse_scene
from ehgrn.sim.arena import build_arena
from ehgrn.sim.fidelity import PROBES

VARIANTS = [
    ("free", 200.0),
    ("free", 100.0),
    ("planar", 200.0),
    ("planar", 100.0),
    ("planar", 80.0),
]


def cost(base: str, physics_hz: float, robots: int, sleep: bool, seconds: float = 2.0) -> float:
    """Microseconds of bare mj_step per robot per simulated second."""
    side = int(np.ceil(np.sqrt(robots)))
    rows = ", ".join(f"[{0.5 * (i % side)}, {0.5 * (i // side)}, {0.1 * i}]" for i in range(robots))
    scene = parse_scene(f"""
name = "cost"
duration = 1.0
[swarm]
count = {robots}
positions = [{rows}]
[[targets]]
position = [0.0, -30.0]
""")
    scene = dataclasses.replace(
        scene,
        physics=Physics(base=base, sleep=sleep),
        rates=dataclasses.replace(Rates(), physics=physics_hz),
    )
    arena = build_arena(scene, np.asarray(scene.positions))
    model = arena.model
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, arena.spawn_key)
    rng = np.random.default_rng(0)
    low, high = model.actuator_ctrlrange.T
    substeps = int(physics_hz / 20)
    started = time.perf_counter()
    for index in range(int(seconds * 20)):
        # half the swarm stands still in the second half: what sleeping can save
        data.ctrl[:] = rng.uniform(low, high) * (0.3 if index < seconds * 10 else 0.0)
        arena.keep_commanded_awake(data)
        mujoco.mj_step(model, data, substeps)
    return (time.perf_counter() - started) / (robots * seconds) * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=400, help="robots in the cost grid")
    arguments = parser.parse_args()
    results = {
        variant: {name: probe(*variant) for name, probe in PROBES.items()} for variant in VARIANTS
    }
    for name in PROBES:
        keys = list(results[VARIANTS[0]][name])
        print(f"\n{name}\n| base | Hz | " + " | ".join(keys) + " |")
        print("|---|---|" + "---|" * len(keys))
        for variant in VARIANTS:
            values = results[variant][name]
            cells = " | ".join(f"{values[key]:.4g}" for key in keys)
            print(f"| {variant[0]} | {variant[1]:g} | {cells} |")
    print(f"\nbare mj_step cost, {arguments.robots} robots (us per robot per sim second)")
    print("| base | Hz | sleep off | sleep on | vs free 200 Hz (off) |\n|---|---|---|---|---|")
    reference = None
    for base, hz in VARIANTS:
        off = cost(base, hz, arguments.robots, sleep=False)
        on = cost(base, hz, arguments.robots, sleep=True)
        reference = reference or off
        print(f"| {base} | {hz:g} | {off:.1f} | {on:.1f} | {reference / off:.2f}x |", flush=True)


if __name__ == "__main__":
    main()
