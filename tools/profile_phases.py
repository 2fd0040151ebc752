"""Wall time of each phase of the control loop over a ``tools/bench_sim.py`` case.

    cd tools && python profile_phases.py [--case swarms:1000:20] [--from-step 0]

Wraps the loop's phases (sensing, the radio, the controller's message round, claims, drive,
the upper layer, physics, checks) with a clock, so that the loop runs at nearly its own speed
(cProfile's per-call cost distorts a loop of many small calls; ``profile_sim.py``). Each
phase's time includes the phases it calls. Times are counted from control step
``--from-step`` on, e.g. the steady phase of a converged swarm.
"""

from __future__ import annotations

import argparse
import time
from collections import Counter, defaultdict
from collections.abc import Callable
from dataclasses import replace

from bench_sim import _case, warm_up

import ehgrn.lower.controller as controller_module
from ehgrn.sim.simulation import Simulation

#: the methods timed, by owner (named as in the table)
PHASES = {
    "simulation": (
        "control_step",
        "_sense",
        "_step_physics",
        "_check_physics",
        "_move_mocap",
        "poses",
    ),
    "controller": (
        "control_step",
        "update_patterns",
        "_regenerate",
        "_listen",
        "_adopt_patterns",
        "_assign_slots",
        "_claim_all",
        "_brake_for_neighbours",
        "outbox",
    ),
    "memory": ("update",),
    "election": ("step",),
    "radio": ("broadcast",),
    "sensors": ("detect_groups", "neighbours", "own_pose"),
    "swarm_index": ("update",),
    "safety": ("filter",),
}
#: functions the controller module calls by name
FUNCTIONS = ("grn_step", "wheel_speeds", "merge_sightings", "subtree_counts")


class PhaseClock:
    """Accumulated wall time (s) and calls of wrapped callables, from step ``first`` on."""

    def __init__(self, first: int) -> None:
        self.first, self.step = first, -1  # -1: before the loop (not counted)
        self.seconds: defaultdict[str, float] = defaultdict(float)
        self.calls: Counter[str] = Counter()

    def wrap(self, function: Callable, label: str) -> Callable:
        def timed(*arguments: object, **keywords: object) -> object:
            started = time.perf_counter()
            try:
                return function(*arguments, **keywords)
            finally:
                if self.step >= self.first:
                    self.seconds[label] += time.perf_counter() - started
                    self.calls[label] += 1

        return timed


def instrument(simulation: Simulation, clock: PhaseClock) -> Callable[[], None]:
    """Wrap ``simulation``'s phases with ``clock`` (its control step sets the clock's step);
    returns what puts the controller module's functions back."""
    owners = {
        "simulation": simulation,
        "controller": simulation.controller,
        "memory": simulation.controller.memory,
        "election": simulation.controller.election,
        "radio": simulation.radio,
        "sensors": simulation.sensors,
        "swarm_index": simulation._swarm_index,
        "safety": simulation.controller.safety,
    }
    for owner_name, methods in PHASES.items():
        owner = owners[owner_name]
        if owner is None:
            continue
        for method in methods:
            label = f"{owner_name}.{method}"
            setattr(owner, method, clock.wrap(getattr(owner, method), label))
    originals = {name: getattr(controller_module, name) for name in FUNCTIONS}
    for name, function in originals.items():
        setattr(controller_module, name, clock.wrap(function, name))
    step = simulation.control_step

    def counted(index: int) -> None:
        clock.step = index
        step(index)

    simulation.control_step = counted

    def restore() -> None:
        for name, function in originals.items():
            setattr(controller_module, name, function)

    return restore


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", default="swarms:1000:20", help="kind:robots:seconds")
    parser.add_argument("--from-step", type=int, default=0, help="first control step counted")
    arguments = parser.parse_args()
    kind, count, seconds = arguments.case.split(":")
    warm_up()
    simulation = Simulation(
        replace(_case(kind, int(count), float(seconds)), duration=float(seconds))
    )
    clock = PhaseClock(arguments.from_step)
    restore = instrument(simulation, clock)
    try:
        simulation.run()
    finally:
        restore()
    steps = clock.calls["simulation.control_step"]
    if steps == 0:
        parser.error(f"--from-step {arguments.from_step}: the case has fewer control steps")
    total = clock.seconds["simulation.control_step"]
    print(
        f"{arguments.case}: {steps} control steps from step {arguments.from_step}, "
        f"{1e6 * total / steps:.0f} us a step"
    )
    print("| phase | us per control step | share of the loop | calls per step |")
    print("|---|---|---|---|")
    for label, spent in sorted(clock.seconds.items(), key=lambda item: -item[1]):
        print(
            f"| {label} | {1e6 * spent / steps:.1f} | {100 * spent / total:.1f} % | "
            f"{clock.calls[label] / steps:.2f} |"
        )


if __name__ == "__main__":
    main()
