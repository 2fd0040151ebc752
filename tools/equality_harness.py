"""Check that a code change left the simulation's behaviour unchanged (for speed work).

    python tools/equality_harness.py record DIR [--seconds 10] [SCENE ...]
    python tools/equality_harness.py check DIR [--seconds 10] [SCENE ...]

``record`` runs each scene for ``--seconds`` of simulated time and stores, per scene, every
control step's actuator commands, claims, steering points and vouched vacancies, the final
joint positions and patterns held, the number of pattern generations and the radio counts.
A scene is a name in ``scenes/``, a path to a scene file, or ``swarms-N``:
``tools/bench_sim.py``'s N robots in sub-swarms of 20 around their own targets (many
pattern groups at once). ``check`` runs
them again and compares: ``IDENTICAL`` (bit for bit) or the largest difference per array.
Record with the old code (e.g. ``PYTHONPATH=/work/main``), check with the new. Runs use one
thread for OpenMP and BLAS: scikit-learn's k-means sums its threads' partial results in
whatever order they finish, so with two threads the same scene can cluster differently
from one run to the next (the Fig. 4 scene differed from a run of the same code).
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from pathlib import Path

import numpy as np
from bench_sim import swarms_scene
from threadpoolctl import threadpool_limits

from ehgrn.scene import Scene, load_scene
from ehgrn.sim.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]
SCENES = (
    "fig4_two_targets_moving_obstacle",
    "robot_failures",
    "single_target",
    "fleeing_target",
    "epuck_single_target",
)


def _scene(name: str, seconds: float) -> Scene:
    if name.startswith("swarms-"):
        return swarms_scene(int(name.removeprefix("swarms-")), seconds)
    if name.endswith(".toml"):  # a scene file anywhere (e.g. a family scene with noise)
        return dataclasses.replace(load_scene(name), duration=seconds)
    return dataclasses.replace(load_scene(ROOT / "scenes" / f"{name}.toml"), duration=seconds)


def fingerprint(name: str, seconds: float) -> tuple[dict[str, np.ndarray], float]:
    """What one run did (see the module docstring), and its wall time (s)."""
    simulation = Simulation(_scene(name, seconds))
    controller = simulation.controller
    commands, claims, steering, vacancies = [], [], [], []
    step = simulation.control_step

    def recorded(index: int) -> None:
        step(index)
        commands.append(simulation.data.ctrl.copy())
        claims.append(controller.claim.copy())
        steering.append(controller.steering_to.copy())
        vacancies.append(np.column_stack([controller.vacancy, controller.vacancy_hops]))

    simulation.control_step = recorded
    started = time.perf_counter()
    with threadpool_limits(1):
        simulation.run()
    wall = time.perf_counter() - started
    radio = simulation.radio.statistics
    return {
        "commands": np.array(commands),
        "qpos": simulation.data.qpos.copy(),
        "claims": np.array(claims),
        "pattern_of": controller.pattern_of.copy(),
        "steering": np.array(steering),
        "vacancies": np.array(vacancies),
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
    arguments = parser.parse_intermixed_args()
    arguments.directory.mkdir(parents=True, exist_ok=True)
    failed = False
    for name in arguments.scenes:
        now, wall = fingerprint(name, arguments.seconds)
        path = arguments.directory / f"{Path(name).stem}.npz"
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
