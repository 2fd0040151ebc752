"""Fitness (Eq. 7, lower is better) of the `paper` and `default` parameter sets on the held-out
environments the evolution never saw, at the simulator's 0.1 m grid; optional pictures.

    python tools/heldout_table.py [--pictures docs/evolution] [--other FILE.json]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ehgrn.evolution.environments import HELD_OUT_SET
from ehgrn.upper.genome import load_genome, preset
from ehgrn.upper.pattern import generate_patterns

PICTURED = (0, 3, 6, 7)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pictures", help="folder for Fig. 2-style panels of a few of them")
    parser.add_argument("--other", help="a parameter file to compare instead of `default`")
    arguments = parser.parse_args()
    genomes = {
        "paper": preset("paper"),
        "default": load_genome(arguments.other) if arguments.other else preset("default"),
    }
    print("| held-out environment | paper | default | patterns (paper / default) | better |")
    print("|---|---|---|---|---|")
    wins = 0
    for index, environment in enumerate(HELD_OUT_SET):
        results = {
            name: generate_patterns(
                environment.target_array, environment.obstacle_array, genome, 20
            )
            for name, genome in genomes.items()
        }
        paper, default = results["paper"].fitness, results["default"].fitness
        wins += default <= paper
        counts = " / ".join(str(len(r.patterns)) for r in results.values())
        better = "default" if default < paper else ("paper" if paper < default else "tie")
        print(f"| {environment.name} | {paper:.4f} | {default:.4f} | {counts} | {better} |")
        if arguments.pictures and index in PICTURED:
            from ehgrn.plotting import draw_pattern_panels

            for name, result in results.items():
                path = Path(arguments.pictures) / f"heldout{index}_{name}.png"
                draw_pattern_panels(
                    result,
                    environment.target_array,
                    environment.obstacle_array,
                    path,
                    title=f"{environment.name}: {name}",
                )
    print(
        f"\n`default` at least as fit as `paper` on {wins} of {len(HELD_OUT_SET)} held-out "
        "environments"
    )


if __name__ == "__main__":
    main()
