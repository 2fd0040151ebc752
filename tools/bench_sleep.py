"""Bare physics of one recorded command stream, awake against asleep (``[physics] sleep``).

    python tools/bench_sleep.py [--robots 1000] [--seconds 20] [--rounds 3]
                                [--gate-periods 0.5]

Runs ``tools/bench_sim.py``'s sub-swarms once to record every control step's wheel
commands, then replays them on the same model awake, asleep without the sleep gate
(``arena.sleep_gate``) and asleep with it at each of ``--gate-periods`` (s), in turn. Per
replay it prints the CPU time of each half of the run, counts that this machine's drift (up
to 1.8x between runs of the same work) does not touch (``bench_sim.Work``: robot-steps
computed, awake robots per physics step; robot-steps recomputed, the same over the steps in
which a tree fell asleep, which ``mj_sleep`` recomputes from velocities on; such steps) and
how far the robots end from the awake replay's (m).
"""

from __future__ import annotations

import argparse
import time
from dataclasses import dataclass

import mujoco
import numpy as np
from bench_sim import Work, replay, restart, swarms_scene

from ehgrn.sim import arena as arena_module
from ehgrn.sim.simulation import Simulation

SLEEP = int(mujoco.mjtEnableBit.mjENBL_SLEEP)


@dataclass
class Halves:
    cpu: list[float]  # s, per half of the run
    work: Work
    qpos: np.ndarray  # at the end


def halves(simulation: Simulation, commands: list[np.ndarray], sleep: bool, gate: bool) -> Halves:
    """A counted bare replay of ``commands`` from the start, timed per half."""
    model = simulation.model
    model.opt.enableflags = (
        (model.opt.enableflags | SLEEP) if sleep else (model.opt.enableflags & ~SLEEP)
    )
    restart(simulation)
    cpu, work, half = [], Work(), len(commands) // 2
    for first, part in ((0, commands[:half]), (half, commands[half:])):
        started = time.process_time()
        replay(simulation, part, first, gate, work)
        cpu.append(time.process_time() - started)
    return Halves(cpu, work, simulation.data.qpos.copy())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, default=1000)
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument(
        "--gate-periods",
        default=str(arena_module.SLEEP_GATE_PERIOD),
        help="comma-separated sleep gate periods (s) to replay",
    )
    arguments = parser.parse_args()
    periods = [float(value) for value in arguments.gate_periods.split(",")]
    simulation = Simulation(swarms_scene(arguments.robots, arguments.seconds))
    commands, step = [], simulation.control_step

    def recorded(index: int) -> None:
        step(index)
        commands.append(simulation.data.ctrl.copy())

    simulation.control_step = recorded
    simulation.run()
    rates = simulation.scene.rates
    print(
        "| round | replay | first half CPU s | second half CPU s | robot-steps | "
        "robot-steps recomputed | steps recomputed | end apart m |"
    )
    print("|---|---|---|---|---|---|---|---|")
    gate = simulation.sleep_gate
    for round_index in range(arguments.rounds):
        awake = halves(simulation, commands, sleep=False, gate=False)
        rows = [("awake", awake), ("asleep, no gate", None)]
        rows += [(f"asleep, gate {period:g} s", period) for period in periods]
        for label, variant in rows:
            if isinstance(variant, Halves):
                result = variant
            else:
                if variant is not None:
                    simulation.sleep_gate = arena_module.sleep_gate(
                        simulation.physics_per_control, rates.control, variant
                    )
                result = halves(simulation, commands, sleep=True, gate=variant is not None)
            apart = float(np.abs(result.qpos - awake.qpos).max())
            print(
                f"| {round_index + 1} | {label} | {result.cpu[0]:.2f} | {result.cpu[1]:.2f} | "
                f"{result.work.robot_steps} | {result.work.recomputed_robot_steps} | "
                f"{result.work.twice} | {apart:.1e} |",
                flush=True,
            )
            simulation.sleep_gate = gate


if __name__ == "__main__":
    main()
