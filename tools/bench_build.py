"""How long building a world of N robots takes, and how much of it is MuJoCo's compiler.

    python tools/bench_build.py [--robots 1000,2000,5000]

For each size, ``tools/bench_sim.py``'s sub-swarms of 20 (``swarms_scene``) are built with
``build_arena`` in a fresh process, so that no size inherits another's heap. Prints, per
size: the bodies of the world, the wall time of ``build_arena`` and of the
``MjSpec.compile`` inside it (s), and the peak resident memory of the process (MB).
The compile's share grows with bodies x degrees of freedom: MuJoCo's ``set0`` solves for
each body's inverse inertia over every degree of freedom (docs/model.md, tenth pass).
"""

from __future__ import annotations

import argparse
import json
import resource
import time

import mujoco
import numpy as np
from bench_sim import case_in_process, swarms_scene

from ehgrn.sim.arena import build_arena


def measure(count: int) -> dict:
    """Build ``count`` robots' world once, timing the compile inside the build."""
    scene = swarms_scene(count, 1.0)
    compile_spec, compiled = mujoco.MjSpec.compile, [0.0]

    def timed_compile(spec: mujoco.MjSpec) -> mujoco.MjModel:
        started = time.perf_counter()
        model = compile_spec(spec)
        compiled[0] += time.perf_counter() - started
        return model

    mujoco.MjSpec.compile = timed_compile
    try:
        started = time.perf_counter()
        arena = build_arena(scene, np.asarray(scene.positions))
        build = time.perf_counter() - started
    finally:
        mujoco.MjSpec.compile = compile_spec
    return {
        "robots": count,
        "bodies": arena.model.nbody,
        "build": build,
        "compile": compiled[0],
        "peak_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", default="1000,2000,5000", help="swarm sizes, commas")
    parser.add_argument("--case", type=int, help=argparse.SUPPRESS)  # one size, one process
    arguments = parser.parse_args()
    if arguments.case is not None:
        print(json.dumps(measure(arguments.case)))
        return
    print("| robots | bodies | build s | of which compile s | peak memory MB |")
    print("|---|---|---|---|---|")
    for count in (int(size) for size in arguments.robots.split(",")):
        row = case_in_process(__file__, "--case", str(count))
        print(
            f"| {row['robots']} | {row['bodies']} | {row['build']:.2f} | "
            f"{row['compile']:.2f} | {row['peak_mb']:.0f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
