"""Time the motion path of one control step: what is left of ``Simulation.control_step``
once the physics, the messages, the slot claims and the upper layer are taken out.

    python tools/bench_step.py KIND COUNT SECONDS [--repeat R] [--against PATH ...]

KIND is ``fig4``, ``swarms`` or ``one`` (as in ``tools/bench_sim.py``). The motion path is
sensing, the safety layer, the GRN step, the wheel drive and the simulator's per-step
bookkeeping. With ``--against``, the same case runs in alternating subprocesses on each
PATH (a source tree put first on ``PYTHONPATH``, e.g. an older checkout) and on this tree,
so the ratio is taken in one run on the same machine. Prints CPU ms per control step
(``time.process_time``, best of the repeats) of the motion path and of the whole step
after the first, and of the first step alone (it loads the compiled kernels);
e.g. ``PYTHONPATH=$PWD OMP_NUM_THREADS=1 python tools/bench_step.py fig4 20 60 --repeat 3
--against /work/main``.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: Timed apart and subtracted: (owner, attribute). A nested call is counted once.
OTHERS = (
    ("ehgrn.lower.controller:SwarmController", "update_patterns"),
    ("ehgrn.lower.controller:SwarmController", "_listen"),
    ("ehgrn.lower.controller:SwarmController", "_regenerate"),
    ("ehgrn.lower.controller:SwarmController", "_claim_all"),
    ("ehgrn.lower.controller:SwarmController", "outbox"),
    ("ehgrn.sim.radio:Radio", "receive"),
    ("ehgrn.sim.radio:Radio", "broadcast"),
    ("mujoco", "mj_step"),
)


def _owner(name: str):
    import importlib

    module, _, attribute = name.partition(":")
    owner = importlib.import_module(module)
    return getattr(owner, attribute) if attribute else owner


def _measure(kind: str, count: int, seconds: float) -> dict:
    """Run the case once; ms per control step of the whole step and of the motion path."""
    sys.path.insert(0, str(ROOT / "tools"))
    import bench_sim
    from threadpoolctl import threadpool_limits

    from ehgrn.sim.simulation import Simulation
    from ehgrn.upper.genome import preset
    from ehgrn.upper.pattern import generate_patterns

    generate_patterns([[0.0, 0.0]], [], preset("default"), 20)  # warm caches and imports
    others = {"time": 0.0, "depth": 0}

    def timed(function):
        def wrapper(*args, **kwargs):
            if others["depth"]:
                return function(*args, **kwargs)
            others["depth"] += 1
            started = time.process_time()
            try:
                return function(*args, **kwargs)
            finally:
                others["time"] += time.process_time() - started
                others["depth"] -= 1

        return wrapper

    for owner, attribute in OTHERS:
        target = _owner(owner)
        setattr(target, attribute, timed(getattr(target, attribute)))
    simulation = Simulation(bench_sim._case(kind, count, seconds))
    step = simulation.control_step
    total = {"time": 0.0, "steps": 0}

    def recorded(index: int) -> None:
        if index == 1:  # the first step loads the compiled kernels: timed apart
            total["first"], total["time"], others["time"] = total["time"], 0.0, 0.0
        started = time.process_time()
        step(index)
        total["time"] += time.process_time() - started
        total["steps"] += index > 0

    simulation.control_step = recorded
    with threadpool_limits(1):
        simulation.run()
    steps = total["steps"]
    return {
        "step_ms": 1e3 * total["time"] / steps,
        "motion_ms": 1e3 * (total["time"] - others["time"]) / steps,
        "first_ms": 1e3 * total["first"],
        "steps": steps,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("kind", choices=("fig4", "swarms", "one"))
    parser.add_argument("count", type=int)
    parser.add_argument("seconds", type=float)
    parser.add_argument("--repeat", type=int, default=1)
    parser.add_argument("--against", nargs="*", default=[])
    parser.add_argument("--json", action="store_true", help="one run, printed as JSON")
    arguments = parser.parse_args()
    case = (arguments.kind, arguments.count, arguments.seconds)
    if arguments.json:
        print(json.dumps(_measure(*case)))
        return
    trees = [*arguments.against, str(ROOT)]
    results: dict[str, list[dict]] = {tree: [] for tree in trees}
    for _ in range(arguments.repeat):
        for tree in trees:
            environment = {**os.environ, "PYTHONPATH": tree, "OMP_NUM_THREADS": "1"}
            output = subprocess.run(
                [sys.executable, __file__, *map(str, case), "--json"],
                check=True,
                capture_output=True,
                text=True,
                env=environment,
            )
            results[tree].append(json.loads(output.stdout.splitlines()[-1]))
    print(f"{arguments.kind} {arguments.count} robots, {arguments.seconds} s (ms per step)")
    for tree, runs in results.items():
        motion = min(run["motion_ms"] for run in runs)
        step = min(run["step_ms"] for run in runs)
        first = min(run["first_ms"] for run in runs)
        print(
            f"  {tree}: motion path {motion:.3f}, whole step {step:.3f}, first step {first:.1f}"
            f" (best of {len(runs)})"
        )


if __name__ == "__main__":
    main()
