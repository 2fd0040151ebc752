"""Check that a code change left the simulation's behaviour unchanged (for speed work).

    python tools/equality_harness.py record DIR [--seconds 10] [SCENE ...]
    python tools/equality_harness.py check DIR [--seconds 10] [SCENE ...]

``record`` runs each scene for ``--seconds`` of simulated time and stores, per scene, every
control step's actuator commands, the final joint positions, each robot's claim, pattern
and steering point, the number of pattern generations and the radio counts. ``check`` runs
them again and compares: ``IDENTICAL`` (bit for bit) or the largest difference per array.
Record with the old code (e.g. ``PYTHONPATH=/work/main``), check with the new.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np

from ehgrn.scene import load_scene
from ehgrn.sim.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]
SCENES = (
    "fig4_two_targets_moving_obstacle",
    "robot_failures",
    "single_target",
    "fleeing_target",
    "epuck_single_target",
)


def fingerprint(name: str, seconds: float) -> tuple[dict[str, np.ndarray], float]:
    """What one run did (see the module docstring), and its wall time (s)."""
    scene = dataclasses.replace(load_scene(ROOT / "scenes" / f"{name}.toml"), duration=seconds)
    simulation = Simulation(scene)
    commands = []
    step = simulation.control_step

    def recorded(index: int) -> None:
        step(index)
        commands.append(simulation.data.ctrl.copy())

    simulation.control_step = recorded
    started = time.perf_counter()
    simulation.run()
    wall = time.perf_counter() - started
    controller, radio = simulation.controller, simulation.radio.statistics
    return {
        "commands": np.array(commands),
        "qpos": simulation.data.qpos.copy(),
        "claim": controller.claim.copy(),
        "pattern_of": controller.pattern_of.copy(),
        "steering_to": controller.steering_to.copy(),
        "generations": np.array([controller.generations]),
        "radio": np.array([radio.sent, radio.lost, radio.delayed]),
    }, wall


def compare(reference: dict[str, np.ndarray], now: dict[str, np.ndarray]) -> list[str]:
    """One line per array that differs (empty: bit-identical)."""
    problems = []
    for key, value in now.items():
        old = reference[key]
        if old.shape != value.shape:
            problems.append(f"{key}: shape {old.shape} -> {value.shape}")
        elif not np.array_equal(old, value, equal_nan=True):
            gap = np.nanmax(np.abs(old.astype(float) - value.astype(float)))
            problems.append(f"{key}: largest difference {gap:.3g}")
    return problems


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("mode", choices=("record", "check"))
    parser.add_argument("directory", type=Path)
    parser.add_argument("scenes", nargs="*", default=SCENES)
    parser.add_argument("--seconds", type=float, default=10.0, help="sim seconds per scene")
    arguments = parser.parse_args()
    arguments.directory.mkdir(parents=True, exist_ok=True)
    failed = False
    for name in arguments.scenes:
        now, wall = fingerprint(name, arguments.seconds)
        path = arguments.directory / f"{name}.npz"
        if arguments.mode == "record":
            np.savez(path, **now)
            print(f"{name}: recorded ({wall:.2f} s wall)")
            continue
        with np.load(path) as stored:
            problems = compare(dict(stored), now)
        failed |= bool(problems)
        print(f"{name}: {'; '.join(problems) or 'IDENTICAL'} ({wall:.2f} s wall)")
    raise SystemExit(1 if failed else 0)


if __name__ == "__main__":
    main()
