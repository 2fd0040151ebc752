"""Bare physics of one recorded command stream, awake against asleep (``[physics] sleep``).

    python tools/bench_sleep.py [--robots 1000] [--seconds 20] [--rounds 3]

Runs ``tools/bench_sim.py``'s sub-swarms once to record every control step's wheel
commands, then replays them on the same model with sleeping off and on, alternately, and
prints the CPU time of each half of the run and how far apart the robots end (m).
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np
from bench_sim import replay, restart, swarms_scene

from ehgrn.sim.simulation import Simulation

SLEEP = int(mujoco.mjtEnableBit.mjENBL_SLEEP)


def halves(
    simulation: Simulation, commands: list[np.ndarray], sleep: bool
) -> tuple[list[float], np.ndarray]:
    """CPU seconds of each half of a bare replay, and the final joint positions."""
    model = simulation.model
    model.opt.enableflags = (
        (model.opt.enableflags | SLEEP) if sleep else (model.opt.enableflags & ~SLEEP)
    )
    restart(simulation)
    times, half = [], len(commands) // 2
    for part in (commands[:half], commands[half:]):
        started = time.process_time()
        replay(simulation, part)
        times.append(time.process_time() - started)
    return times, simulation.data.qpos.copy()


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=1000)
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--rounds", type=int, default=3)
    arguments = parser.parse_args()
    simulation = Simulation(swarms_scene(arguments.robots, arguments.seconds))
    commands, step = [], simulation.control_step

    def recorded(index: int) -> None:
        step(index)
        commands.append(simulation.data.ctrl.copy())

    simulation.control_step = recorded
    simulation.run()
    print(
        "| round | awake, first half s | awake, second half s | asleep, first half s | "
        "asleep, second half s | end apart m |"
    )
    print("|---|---|---|---|---|---|")
    for round_index in range(arguments.rounds):
        awake, awake_end = halves(simulation, commands, sleep=False)
        asleep, asleep_end = halves(simulation, commands, sleep=True)
        apart = float(np.abs(asleep_end - awake_end).max())
        print(
            f"| {round_index + 1} | {awake[0]:.2f} | {awake[1]:.2f} | {asleep[0]:.2f} | "
            f"{asleep[1]:.2f} | {apart:.1e} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
