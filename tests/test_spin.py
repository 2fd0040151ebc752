"""A robot on its slot with internal state P left over does not spin (issue 9, item 5)."""

from __future__ import annotations

import numpy as np

from ehgrn.jobs import scene_pattern
from ehgrn.lower.drive import wheel_speeds
from ehgrn.lower.grn import LowerLayerOptions
from ehgrn.scene import parse_scene
from ehgrn.sim.simulation import Simulation

AXLE, WHEEL, CAP = 0.053, 0.0205, 0.784


def test_on_its_slot_a_robot_does_not_turn_and_far_from_it_it_does():
    velocity = np.array([[0.0, 0.5], [0.0, 0.5], [-0.5, 0.0]])
    headings = np.zeros(3)
    left, right = wheel_speeds(
        velocity,
        headings,
        CAP,
        AXLE,
        WHEEL,
        arrival_speed=0.02,
        slot_distance=np.array([0.0, 1.0, 0.01]),
        hold_distance=0.05,
    )
    assert left[0] == right[0] == 0.0, "on the slot, a sideways command neither turns nor moves"
    assert right[1] - left[1] > 1.0, "away from the slot the robot turns toward the command"
    assert left[2] < 0 and right[2] < 0, "near the slot a command behind it backs it up"
    assert abs(right[2] - left[2]) < 0.3 * abs(right[2] + left[2])


SPIN = """
name = "spin"
duration = 6.0
[swarm]
count = 1
positions = [[{x}, {y}, 0.3]]
[[targets]]
position = [0.0, 0.0]
"""


def _turn_with_leftover_state(lower_options: LowerLayerOptions) -> tuple[float, float]:
    """Total turn (rad) and final distance to the slot (m) of a lone robot that holds its
    slot when P is set at right angles to its heading."""
    slot = scene_pattern(parse_scene(SPIN.format(x=0, y=-3))).slots[0]
    simulation = Simulation(
        parse_scene(SPIN.format(x=slot[0], y=slot[1])), lower_options=lower_options
    )
    for index in range(20):  # the pattern reaches the robot
        simulation.control_step(index)
    assert np.isfinite(simulation.controller.steering_to[0]).all()
    simulation.controller.internal_state[:] = [[0.0, 0.15]]
    turned, previous = 0.0, simulation.poses()[1][0]
    for index in range(20, 120):
        simulation.control_step(index)
        heading = simulation.poses()[1][0]
        turned += abs((heading - previous + np.pi) % (2 * np.pi) - np.pi)
        previous = heading
    return turned, float(np.linalg.norm(simulation.poses()[0][0] - slot))


def test_a_robot_on_its_slot_with_leftover_state_stays_put():
    turned, off_slot = _turn_with_leftover_state(LowerLayerOptions())
    unheld, _ = _turn_with_leftover_state(LowerLayerOptions(hold_distance=0.0))
    assert unheld > 2.0, "without the hold zone the robot chases the decaying command"
    assert turned < 0.5 * unheld
    assert off_slot < 0.02
