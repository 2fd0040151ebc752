"""Slot spacing and r_n chosen together: a crowded scene (40 robots, an obstacle 1 m from the
target) run at several r_n (Eqs. 15-16) and slot spacings (a multiple of r_n; 0 packs every
slot on the one curve, the earlier behaviour). Prints the metrics table behind docs/model.md.

    python tools/sweep_spacing.py [--radii 0.3,0.4,0.5] [--factors 0,0.75,1,1.25] [--robots 40]
"""

from __future__ import annotations

import argparse
import dataclasses

from ehgrn.observers.metrics_observer import MetricsObserver
from ehgrn.scene import parse_scene
from ehgrn.sim.simulation import Simulation

SCENE = """
name = "crowded-arc"
duration = 40.0
seed = 3
[swarm]
count = {robots}
spawn = {{ center = [-7.0, -7.0], radius = 3.0 }}
[[targets]]
position = [0.0, 0.0]
[[obstacles]]
radius = 0.3
position = [1.0, 0.0]
"""


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--radii", default="0.3,0.4,0.5")
    parser.add_argument("--factors", default="0,0.75,1,1.25")
    parser.add_argument("--robots", type=int, default=40)
    parser.add_argument("--params", default="default")
    arguments = parser.parse_args()
    text = SCENE.format(robots=arguments.robots)
    base = parse_scene(text + f'[pattern]\nparams = "{arguments.params}"\n', "crowded-arc")
    print(
        "| r_n (m) | spacing / r_n | slot spacing (m) | entrapment | max gap (deg) | "
        "collisions | min clearance (m) | max speed (m/s) | tracking (m) | converged (s) |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    for radius in (float(r) for r in arguments.radii.split(",")):
        for factor in (float(f) for f in arguments.factors.split(",")):
            scene = dataclasses.replace(base, neighbourhood_radius=radius)
            metrics = MetricsObserver()
            simulation = Simulation(scene, observers=[metrics])
            controller = simulation.controller
            controller.upper_options = dataclasses.replace(
                controller.upper_options, slot_spacing=factor * radius
            )
            simulation.run()
            m = metrics.metrics
            cells = [
                m["entrapment_ratio"],
                m["max_gap_deg"],
                m["robot_collisions"],
                m["min_obstacle_clearance"],
                m["max_speed"],
                m["tracking_error"],
                m["convergence_time"],
            ]
            shown = " | ".join("-" if v is None else f"{v:.3g}" for v in cells)
            spacing = m["min_slot_spacing"]
            print(f"| {radius:g} | {factor:g} | {spacing:.3f} | {shown} |", flush=True)


if __name__ == "__main__":
    main()
