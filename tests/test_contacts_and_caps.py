"""What only the physics can show: the wheels' ctrlrange holds the speed cap whatever the
controller asks, and a lasting contact between two robots is counted once."""

import numpy as np
import pytest

from ehgrn.observers.metrics_observer import MetricsObserver
from ehgrn.scene import parse_scene
from ehgrn.sim.arena import BODY_RADIUS, WHEEL_RADIUS
from ehgrn.sim.simulation import Simulation
from ehgrn.upper.genome import preset


def _scene(positions: str, duration: float, speed: float = 0.8):
    return parse_scene(f"""
name = "physics"
duration = {duration}
[swarm]
count = {positions.count("[") - 1}
positions = {positions}
max_speed = {speed}
[[targets]]
position = [30.0, 30.0]
""")


def _run_with_wheels(scene, left, right):
    """Run ``scene`` with the controllers replaced by constant wheel commands (rad/s)."""
    metrics = MetricsObserver()
    simulation = Simulation(scene, preset("paper"), observers=[metrics])
    count = scene.robot_count
    commands = (np.full(count, left, float), np.full(count, right, float))
    simulation.controller.control_step = lambda sensing: (commands[0].copy(), commands[1].copy())
    simulation.run()
    return simulation, metrics.metrics


def test_the_actuators_range_is_the_speed_cap():
    simulation = Simulation(_scene("[[0.0, 0.0, 0.0]]", 1.0, speed=0.5), preset("paper"))
    limits = simulation.model.actuator_ctrlrange
    assert limits == pytest.approx(np.tile([-0.5 / WHEEL_RADIUS, 0.5 / WHEEL_RADIUS], (2, 1)))


def test_wheels_asked_past_the_cap_while_turning_still_hold_the_body_at_the_cap():
    """A controller asking 3 x and 1.5 x the cap (a fast left turn) is clipped by ctrlrange
    to the cap on both wheels: the body runs straight at the cap, not at 2.25 x."""
    cap = 0.5
    scene = _scene("[[0.0, 0.0, 0.0]]", 3.0, speed=cap)
    _, metrics = _run_with_wheels(scene, 1.5 * cap / WHEEL_RADIUS, 3.0 * cap / WHEEL_RADIUS)
    # Contact dynamics carry the body a little past its rims (2.8 % measured on the merged
    # physics; the controller keeps a 2 % margin for it, docs/model.md): far from 2.25 x.
    assert 0.95 * cap < metrics["max_speed"] <= 1.05 * cap


def test_full_forward_speed_while_turning_stays_under_the_cap():
    """The real controller, the slot behind and to the side: the robot turns while it
    drives at full speed, and its body never passes the cap."""
    cap = 0.5
    scene = parse_scene(f"""
name = "turning"
duration = 8.0
[swarm]
count = 1
positions = [[-6.0, -3.0, 2.5]]
max_speed = {cap}
[[targets]]
position = [0.0, 0.0]
""")
    metrics = MetricsObserver()
    simulation = Simulation(scene, preset("paper"), observers=[metrics])
    turning_fast = []

    def watch(index, step=simulation.control_step):
        step(index)
        yaw_rate = abs(simulation.data.qvel[simulation.arena.robot_qvel[0] + 5])
        turning_fast.append((yaw_rate > 0.5, float(simulation.planar_speeds()[0])))

    simulation.control_step = watch
    simulation.run()
    speeds_while_turning = [speed for turning, speed in turning_fast if turning]
    assert max(speeds_while_turning) > 0.8 * cap, "it turns while going fast"
    assert metrics.metrics["max_speed"] <= cap


def test_two_robots_pushed_together_and_held_are_one_collision():
    """Two robots 0.2 m apart drive head-on into each other at 0.1 m/s and keep pushing for
    3 s: one contact that lasts, counted once."""
    scene = _scene("[[-0.1, 0.0, 0.0], [0.1, 0.0, 3.14159265]]", 3.0)
    simulation, metrics = _run_with_wheels(scene, 0.1 / WHEEL_RADIUS, 0.1 / WHEEL_RADIUS)
    positions, _ = simulation.poses()
    assert np.linalg.norm(positions[0] - positions[1]) < 2 * BODY_RADIUS + 0.002, "still touching"
    assert metrics["robot_collisions"] == 1


def test_two_robots_that_touch_part_and_touch_again_are_two_collisions():
    """Bumping twice: into each other for 1.5 s, apart for 0.5 s (0.1 m each), together again."""
    scene = _scene("[[-0.1, 0.0, 0.0], [0.1, 0.0, 3.14159265]]", 3.5)
    metrics = MetricsObserver()
    simulation = Simulation(scene, preset("paper"), observers=[metrics])
    speed = 0.2 / WHEEL_RADIUS

    def bump(sensing):
        phase = -1.0 if 1.5 <= sensing.time < 2.0 else 1.0
        return np.full(2, phase * speed), np.full(2, phase * speed)

    simulation.controller.control_step = bump
    simulation.run()
    assert metrics.metrics["robot_collisions"] == 2
