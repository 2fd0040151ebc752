"""Sweep the lower layer's open choices over every shipped scene and print the metrics table
behind docs/model.md (r_n, the neighbourhood radius of Eqs. 15-16, and the saturation of z).

    python tools/sweep_lower.py [--radii 0.3,0.4,0.6] [--limits 0.12] [--scenes a,b]
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from ehgrn.lower.grn import LowerLayerOptions
from ehgrn.observers.metrics_observer import MetricsObserver
from ehgrn.scene import load_scene
from ehgrn.sim.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--radii", default="0.3,0.4,0.6")
    parser.add_argument("--limits", default="0.12")
    parser.add_argument("--scenes", default="")
    parser.add_argument("--alphas", default="2.0", help="slopes alpha of Eq. 17 (1/m)")
    parser.add_argument(
        "--slot-rules",
        default="assignment",
        help="assignment (organisers assign) and/or nearest (Eq. 20 alone)",
    )
    arguments = parser.parse_args()
    paths = sorted((ROOT / "scenes").glob("*.toml"))
    if arguments.scenes:
        paths = [p for p in paths if p.stem in arguments.scenes.split(",")]
    print(
        "| slots | alpha (1/m) | r_n (m) | z limit (m) | scene | entrapment | max gap (deg) | "
        "collisions | "
        "max speed (m/s) | convergence (s) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    grid = [
        (rule, float(alpha), float(radius), float(limit))
        for rule in arguments.slot_rules.split(",")
        for alpha in arguments.alphas.split(",")
        for radius in arguments.radii.split(",")
        for limit in arguments.limits.split(",")
    ]
    for rule, alpha, radius, limit in grid:
        for path in paths:
            scene = dataclasses.replace(load_scene(path), neighbourhood_radius=radius)
            metrics = MetricsObserver()
            simulation = Simulation(
                scene,
                lower_options=LowerLayerOptions(alpha=alpha, attraction_limit=limit),
                observers=[metrics],
            )
            simulation.controller.settings = dataclasses.replace(
                simulation.controller.settings, slot_rule=rule
            )
            simulation.run()
            m = metrics.metrics
            print(
                f"| {rule} | {alpha} | {radius} | {limit} | {path.stem} | "
                f"{m['entrapment_ratio']:.3f} | "
                f"{m['max_gap_deg']:.1f} | {m['robot_collisions']} | {m['max_speed']:.3f} | "
                f"{m['convergence_time']} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
