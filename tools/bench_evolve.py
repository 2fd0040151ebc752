"""Benchmark the full paper budget of the evolution: 50 generations of 200, 100 parents.

    python tools/bench_evolve.py [--workers 2] [--generations 50]

Prints the wall time of the whole run and per generation, and the fitness reached.
"""

from __future__ import annotations

import argparse
import time

from ehgrn.evolution.cmaes import EvolutionOptions, evolve


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--generations", type=int, default=50)
    arguments = parser.parse_args()
    options = EvolutionOptions(generations=arguments.generations, workers=arguments.workers)
    started = time.perf_counter()
    state = evolve(options)
    wall = time.perf_counter() - started
    print(
        f"{options.popsize} x {options.generations} (mu {options.parents}), "
        f"{options.workers} workers: {wall:.1f} s in all, "
        f"{state.elapsed / state.generation:.3f} s per generation; "
        f"best fitness {state.best_fitness:.4f}"
    )


if __name__ == "__main__":
    main()
