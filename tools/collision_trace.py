"""Trace a run's robot-robot contacts and slot-claim herds (issue 10's diagnosis tool).

    python tools/collision_trace.py SCENE [--set FIELD=VALUE ...] [--every 2.0]

Runs the scene headless and prints one line per new robot-robot contact (checked after every
control step, as the metrics count them): the two robots, each one's distance to the point
it steers to, their speeds and whether they claim the same slot. Every ``--every`` seconds it
prints the largest number of robots claiming one slot (a "herd") and how many robots are
more than 1 m from their steering point. Reads the simulator's truth and the controller's
state; an observer only, it steers nothing.
"""

from __future__ import annotations

import argparse

import numpy as np

from ehgrn.overrides import overridden_scene, parse_assignment
from ehgrn.scene import load_scene
from ehgrn.sim.simulation import Simulation


def _largest_herd(claimed: np.ndarray) -> int:
    """Most robots whose claimed slots (N, 2; NaN: none) lie in one 0.1 m cell."""
    known = claimed[np.all(np.isfinite(claimed), axis=1)]
    if len(known) == 0:
        return 0
    _, counts = np.unique(np.round(known / 0.1).astype(np.int64), axis=0, return_counts=True)
    return int(counts.max())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scene")
    parser.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE")
    parser.add_argument("--every", type=float, default=2.0, help="s between herd lines")
    args = parser.parse_args()
    scene = load_scene(args.scene)
    if args.set:
        values = dict(parse_assignment(item) for item in args.set)
        scene = overridden_scene(scene.text, values, args.scene)
    simulation = Simulation(scene)
    controller = simulation.controller
    controls = int(round(scene.duration * scene.rates.control))
    every = max(1, int(round(args.every * scene.rates.control)))
    touching: set[tuple[int, int]] = set()
    total = 0
    for index in range(controls):
        simulation.control_step(index)
        first, second, distance = simulation._robot_contacts()
        now = distance <= 0
        pairs = set(
            zip(
                np.minimum(first[now], second[now]).tolist(),
                np.maximum(first[now], second[now]).tolist(),
                strict=True,
            )
        )
        positions, _ = simulation.poses()
        steering = controller.steering_to
        claimed = controller._claimed_points(np.arange(controller.robot_count))
        speeds = simulation.planar_speeds()
        for a, b in sorted(pairs - touching):
            total += 1
            gaps = np.linalg.norm(positions[[a, b]] - steering[[a, b]], axis=1)
            same = bool(np.linalg.norm(claimed[a] - claimed[b]) < 0.05)
            print(
                f"t={simulation.time:6.2f} s contact {a}-{b}: to steering point "
                f"{gaps[0]:.2f} / {gaps[1]:.2f} m, speeds {speeds[a]:.2f} / {speeds[b]:.2f} "
                f"m/s, same slot {same}"
            )
        touching = pairs
        if (index + 1) % every == 0:
            far = np.linalg.norm(positions - steering, axis=1) > 1.0
            print(
                f"t={simulation.time:6.2f} s largest herd {_largest_herd(claimed)}, "
                f"{int(np.sum(far))} robots > 1 m from their steering point"
            )
    print(f"{total} robot contacts")


if __name__ == "__main__":
    main()
