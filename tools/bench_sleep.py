"""Bare physics of one recorded command stream, awake against asleep (``[physics] sleep``).

    python tools/bench_sleep.py [--robots 1000] [--seconds 20] [--rounds 3]

Runs ``tools/bench_sim.py``'s sub-swarms once to record every control step's wheel
commands, then replays them on the same model awake, asleep without the sleep gate
(``arena.sleep_gate``) and asleep with it, in turn, and prints the CPU time of each half of
the run, the physics steps MuJoCo computed twice (a tree fell asleep in them) and how far
apart the robots end from the awake replay's (m).
"""

from __future__ import annotations

import argparse
import time

import mujoco
import numpy as np
from bench_sim import replay, restart, swarms_scene

from ehgrn.sim.simulation import Simulation

SLEEP = int(mujoco.mjtEnableBit.mjENBL_SLEEP)
FORWARD, STEP = mujoco.mjtTimer.mjTIMER_FORWARD, mujoco.mjtTimer.mjTIMER_STEP


def halves(
    simulation: Simulation, commands: list[np.ndarray], sleep: bool, gate: bool = True
) -> tuple[list[float], int, np.ndarray]:
    """CPU seconds of each half of a bare replay, the steps computed twice, and the final
    joint positions."""
    model = simulation.model
    model.opt.enableflags = (
        (model.opt.enableflags | SLEEP) if sleep else (model.opt.enableflags & ~SLEEP)
    )
    restart(simulation)
    times, half = [], len(commands) // 2
    for first, part in ((0, commands[:half]), (half, commands[half:])):
        started = time.process_time()
        replay(simulation, part, first, gate)
        times.append(time.process_time() - started)
    timers = simulation.data.timer
    twice = timers[FORWARD].number - timers[STEP].number - 1  # less restart's mj_forward
    return times, twice, simulation.data.qpos.copy()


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
        "| round | awake, first half s | second half s | asleep, no gate: first half s | "
        "second half s | computed twice | end apart m | asleep, gate: first half s | "
        "second half s | computed twice | end apart m |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for round_index in range(arguments.rounds):
        awake, _, awake_end = halves(simulation, commands, sleep=False)
        cells = [f"{round_index + 1}", f"{awake[0]:.2f}", f"{awake[1]:.2f}"]
        for gate in (False, True):
            asleep, twice, asleep_end = halves(simulation, commands, sleep=True, gate=gate)
            apart = float(np.abs(asleep_end - awake_end).max())
            cells += [f"{asleep[0]:.2f}", f"{asleep[1]:.2f}", f"{twice}", f"{apart:.1e}"]
        print("| " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main()
