"""The obstacle safety layer (``ehgrn.lower.safety``): filter, drive limits, scenes."""

from __future__ import annotations

import numpy as np
import pytest

from ehgrn.errors import InputError
from ehgrn.jobs import scene_pattern
from ehgrn.lower.drive import wheel_speeds
from ehgrn.lower.messages import Detections
from ehgrn.lower.safety import (
    ObstacleVelocityEstimator,
    SafetyLayer,
    SafetyOptions,
    barrier_constraints,
    filter_velocity,
    forward_limits,
)
from ehgrn.observers.metrics_observer import MetricsObserver
from ehgrn.scene import parse_scene
from ehgrn.sim.simulation import Simulation

from .conftest import MINIMAL_SCENE

AXLE, WHEEL, CAP = 0.053, 0.0205, 0.784


def _unit(angle):
    return np.stack([np.cos(angle), np.sin(angle)], axis=-1)


def test_a_command_into_an_obstacle_is_projected_onto_its_barrier():
    normals = np.array([[[1.0, 0.0]]])
    bounds = np.array([[0.3]])
    safe = filter_velocity(np.array([[-0.5, 0.2]]), normals, bounds, np.array([[True]]), CAP)
    assert safe[0] == pytest.approx([0.3, 0.2])
    free = filter_velocity(np.array([[0.5, 0.2]]), normals, bounds, np.array([[True]]), CAP)
    assert free[0] == pytest.approx([0.5, 0.2])


def test_the_filter_keeps_every_half_plane_and_the_cap_when_it_can():
    rng = np.random.default_rng(3)
    count, constraints = 400, 3
    desired = rng.uniform(-1.2, 1.2, (count, 2))
    normals = _unit(rng.uniform(-np.pi, np.pi, (count, constraints)))
    bounds = rng.uniform(-0.8, 0.5, (count, constraints))
    active = rng.random((count, constraints)) < 0.8
    safe = filter_velocity(desired, normals, bounds, active, CAP)
    slack = np.einsum("nd,nkd->nk", safe, normals) - bounds
    # A feasible point exists wherever a brute-force grid finds one.
    grid = _unit(np.linspace(-np.pi, np.pi, 73))[None] * np.linspace(0, CAP, 25)[:, None, None]
    grid = grid.reshape(-1, 2)
    grid_slack = np.einsum("gd,nkd->ngk", grid, normals) - bounds[:, None]
    feasible = np.all(np.where(active[:, None], grid_slack, 1.0) >= 0, axis=2)
    best_cost = np.where(feasible, np.sum((grid[None] - desired[:, None]) ** 2, axis=2), np.inf)
    can = feasible.any(axis=1)
    assert can.sum() > 100
    assert np.all(np.where(active, slack, 1.0)[can] >= -1e-7)
    assert np.all(np.hypot(*safe.T) <= CAP + 1e-9)
    cost = np.sum((safe - desired) ** 2, axis=1)
    assert np.all(cost[can] <= best_cost.min(axis=1)[can] + 1e-9), "not the closest safe velocity"


def test_wheels_keep_the_barrier_for_the_velocity_they_produce():
    """The drive cannot move sideways: the filter's forward limits hold after the wheels."""
    rng = np.random.default_rng(4)
    count = 500
    headings = rng.uniform(-np.pi, np.pi, count)
    desired = rng.uniform(-0.8, 0.8, (count, 2))
    normals = _unit(rng.uniform(-np.pi, np.pi, (count, 1)))
    bounds = rng.uniform(-0.5, 0.7, (count, 1))
    active = np.ones((count, 1), bool)
    safe = filter_velocity(desired, normals, bounds, active, CAP)
    limits = forward_limits(headings, normals, bounds, active, CAP)
    left, right = wheel_speeds(safe, headings, CAP, AXLE, WHEEL, forward_limits=limits)
    forward = 0.5 * (left + right) * WHEEL
    realised = forward[:, None] * _unit(headings)
    slack = np.einsum("nd,nd->n", realised, normals[:, 0]) - bounds[:, 0]
    facing = np.abs(np.einsum("nd,nd->n", _unit(headings), normals[:, 0]))
    reachable = facing * CAP >= bounds[:, 0] + 1e-6
    assert np.all(slack[reachable] >= -1e-9)
    rims = np.maximum(np.abs(left), np.abs(right)) * WHEEL
    assert np.all(rims <= CAP + 1e-9)
    # Without the limits the same commands break the barrier for many robots.
    left, right = wheel_speeds(safe, headings, CAP, AXLE, WHEEL)
    plain = 0.5 * (left + right) * WHEEL
    plain_slack = plain * np.einsum("nd,nd->n", _unit(headings), normals[:, 0]) - bounds[:, 0]
    assert np.sum(plain_slack[reachable] < -1e-3) > 50


def test_open_limits_change_nothing():
    rng = np.random.default_rng(5)
    velocity, headings = rng.uniform(-1, 1, (50, 2)), rng.uniform(-np.pi, np.pi, 50)
    open_limits = (np.full(50, -np.inf), np.full(50, np.inf))
    plain = wheel_speeds(velocity, headings, CAP, AXLE, WHEEL, arrival_speed=0.02)
    limited = wheel_speeds(
        velocity, headings, CAP, AXLE, WHEEL, arrival_speed=0.02, forward_limits=open_limits
    )
    assert np.array_equal(plain[0], limited[0]) and np.array_equal(plain[1], limited[1])


def test_obstacle_velocity_is_estimated_from_the_robots_own_sightings():
    estimator = ObstacleVelocityEstimator(2, 1, window=4)
    velocity = np.array([0.3, -0.2])
    visible = np.array([[True], [False]])
    for step in range(6):
        sensed = np.broadcast_to(np.array([1.0, 2.0]) + step * 0.05 * velocity, (2, 1, 2))
        estimate = estimator.update(sensed, visible, 0.05)
    assert estimate[0, 0] == pytest.approx(velocity)
    assert estimate[1, 0] == pytest.approx([0.0, 0.0]), "never seen: no estimate"


def test_barrier_bound_uses_the_obstacle_velocity():
    options = SafetyOptions()
    positions = np.array([[0.0, 0.0]])
    obstacle = np.array([[[1.0, 0.0]]])
    coming = barrier_constraints(
        positions,
        obstacle,
        np.array([0.5]),
        np.array([[True]]),
        np.array([[[-0.6, 0.0]]]),
        0.037,
        options,
    )
    still = barrier_constraints(
        positions,
        obstacle,
        np.array([0.5]),
        np.array([[True]]),
        np.zeros((1, 1, 2)),
        0.037,
        options,
    )
    assert coming[0][0, 0] == pytest.approx([-1.0, 0.0])
    assert coming[1][0, 0] == pytest.approx(still[1][0, 0] + 0.6)


ON_SLOT = """
name = "on-slot"
duration = 40.0
[swarm]
count = 1
positions = [[{x}, {y}, 1.0]]
safety = {safety}
[[targets]]
position = [0.0, 0.0]
[[obstacles]]
radius = 0.5
path = [[0.0, {ox}, {oy}], [40.0, {ex}, {ey}]]
[pattern]
obstacles_in_upper_layer = false
"""


def _run(text: str) -> dict:
    observer = MetricsObserver()
    Simulation(parse_scene(text), observers=[observer]).run()
    return observer.metrics


@pytest.mark.slow
def test_an_obstacle_driving_at_a_robot_on_its_slot_never_touches_it():
    """0.7 m/s (under the 0.784 m/s rim cap) straight at a robot holding its slot: the lower
    layer alone is hit; with the safety layer the robot steps aside and keeps its margin."""
    probe = parse_scene(ON_SLOT.format(x=0, y=-3, safety="true", ox=50, oy=50, ex=50, ey=51))
    slot = scene_pattern(probe).slots[0]
    direction = slot / np.linalg.norm(slot)
    start, end = slot + direction * 0.7 * 25.0, slot - direction * 0.7 * 15.0
    runs = {
        safety: _run(
            ON_SLOT.format(
                x=slot[0], y=slot[1], safety=safety, ox=start[0], oy=start[1], ex=end[0], ey=end[1]
            )
        )
        for safety in ("true", "false")
    }
    assert runs["false"]["obstacle_contacts"] > 0
    assert runs["true"]["obstacle_contacts"] == 0
    assert runs["true"]["min_obstacle_clearance"] > 0.03
    assert runs["true"]["max_speed"] <= 0.8 * 1.025


CROSSING = """
name = "crossing"
duration = 50.0
seed = 2
[swarm]
count = 12
spawn = {{ center = [-8.0, 0.0], radius = 1.5 }}
safety = {safety}
[[targets]]
position = [0.0, 0.0]
[[obstacles]]
radius = 1.0
path = [[0.0, 0.0, -14.0], [40.0, 0.0, 13.0]]
"""


@pytest.mark.slow
def test_an_obstacle_through_the_target_touches_no_robot():
    """The obstacle (1 m radius, 0.675 m/s: just under the guarantee's 0.684 m/s) crosses the
    target itself, through the ring: without the safety layer robots are hit (13 contacts),
    with it none is, and the ring still holds."""
    unsafe = _run(CROSSING.format(safety="false"))
    safe = _run(CROSSING.format(safety="true"))
    assert unsafe["obstacle_contacts"] > 0
    assert safe["obstacle_contacts"] == 0 and safe["min_obstacle_clearance"] > 0
    assert safe["entrapment_ratio"] >= 0.85


@pytest.mark.slow
def test_a_target_half_a_metre_from_an_obstacle():
    text = """
name = "target-by-obstacle"
duration = 40.0
seed = 3
[swarm]
count = 12
spawn = { center = [-7.0, 0.0], radius = 1.5 }
[[targets]]
position = [0.0, 0.0]
[[obstacles]]
radius = 0.6
position = [1.1, 0.0]
"""
    metrics = _run(text)
    assert metrics["obstacle_contacts"] == 0
    assert metrics["min_obstacle_clearance"] > 0


def test_safety_defaults_on_and_refuses_a_non_boolean():
    assert parse_scene(MINIMAL_SCENE).safety is True
    text = MINIMAL_SCENE.replace("[swarm]\n", "[swarm]\nsafety = false\n")
    assert parse_scene(text).safety is False
    with pytest.raises(InputError) as caught:
        parse_scene(MINIMAL_SCENE.replace("[swarm]\n", '[swarm]\nsafety = "yes"\n'), "bad.toml")
    assert caught.value.field == "swarm.safety"
    assert "true or false" in caught.value.problem


def test_off_it_is_absent_and_on_it_changes_nothing_far_from_obstacles():
    """``safety = false`` removes the layer; with it on, robots whose obstacles are far
    (beyond the filter's reach) and that sense no robot ahead (the neighbour brake) move
    exactly as without it. The four robots start 2 m apart."""
    rows = ", ".join(f"[{x}, -6.0, 1.57]" for x in (-3.0, -1.0, 1.0, 3.0))
    spread = f"positions = [{rows}]\n"
    text = MINIMAL_SCENE.replace("spawn = { center = [0.0, -6.0], radius = 1.0 }\n", spread)
    text += "[[obstacles]]\nradius = 0.5\nposition = [3.5, -9.0]\n"
    poses = {}
    for safety in ("true", "false"):
        scene = parse_scene(text.replace("[swarm]\n", f"[swarm]\nsafety = {safety}\n"))
        simulation = Simulation(scene)
        assert (simulation.controller.safety is None) == (safety == "false")
        for index in range(30):
            simulation.control_step(index)
        poses[safety] = simulation.poses()[0].copy()
    assert np.array_equal(poses["true"], poses["false"])


def _closest_approach(options: SafetyOptions, seed: int, sensing: float = 0.03) -> float:
    """A robot that wants to back toward an obstacle closing in at 0.38 m/s, the obstacle
    sensed with ``sensing`` (m) noise per axis: its smallest true clearance (m)."""
    rng = np.random.default_rng(seed)
    layer = SafetyLayer(1, 0.037, options)
    robot, obstacle, closest = np.zeros((1, 2)), np.array([-3.0, 0.0]), np.inf
    for _ in range(200):
        obstacle = obstacle + np.array([0.38 * 0.05, 0.0])
        sensed = obstacle + rng.normal(0.0, sensing, 2)
        seen = Detections(np.array([0]), np.array([0]), sensed[None], 1)
        velocity, _ = layer.filter(
            np.array([[-0.3, 0.0]]), robot, np.zeros(1), seen, np.array([1.0]), 0.77, 0.05
        )
        robot = robot + 0.05 * velocity
        closest = min(closest, float(np.linalg.norm(robot[0] - obstacle)) - 1.037)
    return closest


def test_sensing_noise_widens_the_safety_margin_by_three_standard_deviations():
    assert SafetyOptions.for_sensing_noise(0.0) == SafetyOptions()
    noisy = SafetyOptions.for_sensing_noise(0.03)
    assert noisy.margin == pytest.approx(SafetyOptions().margin + 0.09)
    assert noisy.velocity_window > SafetyOptions().velocity_window
    plain = [_closest_approach(SafetyOptions(), seed) for seed in range(6)]
    widened = [_closest_approach(noisy, seed) for seed in range(6)]
    assert min(widened) > 0.15 > max(plain)
