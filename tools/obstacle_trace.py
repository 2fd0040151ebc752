"""Trace a run's robot-obstacle contacts on the simulator's truth (issue 10's pinch study).

    python tools/obstacle_trace.py SCENE [--set FIELD=VALUE ...]
                                   [--pinch-horizon S] [--pinch-share X]

Runs the scene headless and, after every control step, prints one line per control step in
which some robot's true body gap to an obstacle is negative: the robot, the obstacle, the
robot's gaps to every obstacle (m) and its speed. It ends with the worst true gap over the
run and the contacts the simulator counted. ``--pinch-horizon`` and ``--pinch-share`` set the
safety layer's pinch options for this run only (docs/model.md, "Safety layer": the horizon
0, 1.5, 2, 3 and 4 s were compared this way). A physics error ends the run and is printed.
"""

from __future__ import annotations

import argparse
import dataclasses

import numpy as np

from ehgrn.errors import SimulationError
from ehgrn.lower import safety
from ehgrn.overrides import overridden_scene, parse_assignment
from ehgrn.scene import load_scene
from ehgrn.sim.arena import BODY_RADIUS
from ehgrn.sim.simulation import Simulation


def _with_pinch(horizon: float | None, share: float | None) -> None:
    """Make every safety layer built from now on use these pinch options."""
    changes = {
        name: value
        for name, value in (("pinch_horizon", horizon), ("pinch_share", share))
        if value is not None
    }
    if not changes:
        return
    widened = safety.SafetyOptions.for_sensing_noise.__func__
    safety.SafetyOptions.for_sensing_noise = classmethod(
        lambda cls, sensing: dataclasses.replace(widened(cls, sensing), **changes)
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene")
    parser.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE")
    parser.add_argument("--pinch-horizon", type=float, help="s (0: no pinch constraint)")
    parser.add_argument("--pinch-share", type=float, help="share of the speed cap")
    args = parser.parse_args()
    _with_pinch(args.pinch_horizon, args.pinch_share)
    scene = load_scene(args.scene)
    if args.set:
        values = dict(parse_assignment(item) for item in args.set)
        scene = overridden_scene(scene.text, values, args.scene)
    simulation = Simulation(scene)
    radii = scene.obstacle_radii
    worst = np.inf
    try:
        for index in range(int(round(scene.duration * scene.rates.control))):
            simulation.control_step(index)
            if not len(radii):
                continue
            positions, _ = simulation.poses()
            centres = scene.obstacle_positions(simulation.time)
            gaps = np.linalg.norm(positions[:, None] - centres[None], axis=2) - radii - BODY_RADIUS
            worst = min(worst, float(gaps.min()))
            if gaps.min() < 0:
                robot, obstacle = np.unravel_index(np.argmin(gaps), gaps.shape)
                speed = simulation.planar_speeds()[robot]
                print(
                    f"t = {simulation.time:6.2f} s  robot {robot} obstacle {obstacle}  "
                    f"gaps {np.round(gaps[robot], 3).tolist()} m  speed {speed:.3f} m/s"
                )
    except SimulationError as error:
        print(f"stopped: {error}")
    print(
        f"worst true gap {worst:.4f} m, obstacle contacts counted "
        f"{simulation._new_obstacle_contacts}"
    )


if __name__ == "__main__":
    main()
