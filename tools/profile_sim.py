"""cProfile of a ``tools/bench_sim.py`` case over a range of its control steps.

    cd tools && python profile_sim.py [--case swarms:1000:20] [--steps 0:200]
                                      [--sort tottime] [--lines 30]

Warms up as the benchmark does, then profiles only the control steps in ``--steps``
(``first:last``, last excluded), e.g. the moving phase of a converging swarm or its steady
phase once every robot sleeps.
"""

from __future__ import annotations

import argparse
import cProfile
import pstats
from dataclasses import replace

from bench_sim import _case, warm_up

from ehgrn.sim.simulation import Simulation


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--case", default="swarms:1000:20", help="kind:robots:seconds")
    parser.add_argument("--steps", default="0:200", help="control steps first:last")
    parser.add_argument("--sort", default="tottime", help="pstats sort key")
    parser.add_argument("--lines", type=int, default=30)
    arguments = parser.parse_args()
    kind, count, seconds = arguments.case.split(":")
    first, last = (int(value) for value in arguments.steps.split(":"))
    warm_up()
    simulation = Simulation(
        replace(_case(kind, int(count), float(seconds)), duration=float(seconds))
    )
    profiler, step = cProfile.Profile(), simulation.control_step

    def profiled(index: int) -> None:
        if first <= index < last:
            profiler.enable()
            step(index)
            profiler.disable()
        else:
            step(index)

    simulation.control_step = profiled
    simulation.run()
    pstats.Stats(profiler).sort_stats(arguments.sort).print_stats(arguments.lines)


if __name__ == "__main__":
    main()
