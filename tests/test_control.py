import dataclasses

import numpy as np
import pytest

from ehgrn.errors import SimulationError
from ehgrn.lower.controller import SwarmController
from ehgrn.lower.drive import wheel_speeds
from ehgrn.lower.grn import LowerLayerOptions, diffusion, grn_step
from ehgrn.observers.metrics_observer import MetricsObserver
from ehgrn.scene import parse_scene
from ehgrn.sim.radio import Radio
from ehgrn.sim.simulation import Simulation
from ehgrn.upper.genome import preset

from .realism_helpers import SETTINGS, Bench


def _scene(robots: str, extra: str = "", duration: float = 20.0, speed: float = 0.8):
    return parse_scene(f"""
name = "test"
duration = {duration}
[swarm]
count = {robots.count("[") - 1}
positions = {robots}
max_speed = {speed}
[[targets]]
position = [0.0, 0.0]
{extra}
""")


def _run(scene):
    metrics = MetricsObserver()
    simulation = Simulation(scene, preset("paper"), observers=[metrics])
    simulation.run()
    return simulation, metrics.metrics


def test_one_robot_reaches_its_slot_and_never_exceeds_the_cap():
    # on its slot (within 0.05 m) from 7.9 s on
    simulation, metrics = _run(_scene("[[-6.0, -3.0, 0.0]]", duration=12.0, speed=0.5))
    positions, _ = simulation.poses()
    slot = simulation.controller.steering_to[0]
    assert np.linalg.norm(positions[0] - slot) < 0.05
    assert 0.4 < metrics["max_speed"] <= 0.5


@pytest.mark.slow  # a scenario: 8 robots for 25 s (they settle at about 22 s)
def test_robots_converge_onto_the_ring_and_keep_apart():
    starts = "[" + ", ".join(f"[{-7 + 0.6 * i}, -6.0, 1.57]" for i in range(8)) + "]"
    simulation, metrics = _run(_scene(starts, duration=25.0))
    positions, _ = simulation.poses()
    errors = np.linalg.norm(positions - simulation.controller.steering_to, axis=1)
    assert errors.max() < 0.1
    gaps = np.linalg.norm(positions[:, None] - positions[None], axis=2)
    np.fill_diagonal(gaps, np.inf)
    assert gaps.min() > 1.0
    assert metrics["robot_collisions"] == 0 and metrics["entrapment_ratio"] == 1.0
    steering = simulation.controller.steering_to
    assert len(np.unique(np.round(steering, 6), axis=0)) == 8, "every robot has a slot of its own"


def test_diffusion_points_away_from_neighbours_within_reach():
    positions = np.array([[0.0, 0.0], [9.0, 9.0]])
    sources = np.array([[0.3, 0.0], [0.0, -0.2]])
    pushed = diffusion(positions, np.array([0, 0]), sources)
    assert np.allclose(pushed, [[-1.0, 1.0], [0.0, 0.0]])


def test_an_obstacle_inside_r_n_pushes_a_robot_off_its_slot():
    options = LowerLayerOptions()
    at_slot = np.zeros((1, 2))
    state = np.zeros((1, 2))
    quiet, _ = grn_step(at_slot, state, at_slot, np.zeros((1, 2)), options, 0.05)
    for _ in range(10):
        velocity, state = grn_step(at_slot, state, at_slot, np.array([[-1.0, 0.0]]), options, 0.05)
    assert np.allclose(quiet, 0.0)
    assert velocity[0, 0] < -0.5 and abs(velocity[0, 1]) < 1e-9


def test_obstacle_near_a_robot_moves_it_in_the_simulation():
    obstacle = "[[obstacles]]\nradius = 0.3\npath = [[0.0, 0.0, 3.9], [1.0, 0.0, 3.9]]\n"
    far = _scene("[[0.0, 3.0, 1.57]]", duration=3.0)  # 3 s: pushed 1.1 m already (10 s: 4 m)
    near = _scene("[[0.0, 3.0, 1.57]]", obstacle, duration=3.0)
    at_rest, _ = _run(far)
    pushed, metrics = _run(near)
    moved = np.linalg.norm(pushed.poses()[0][0] - at_rest.poses()[0][0])
    assert moved > 0.05
    assert metrics["min_obstacle_clearance"] > 0


def _chain(count: int, spacing: float, latency_rounds: int = 0):
    positions = np.column_stack([spacing * np.arange(count), np.zeros(count)])
    controller = SwarmController(count, preset("paper"), SETTINGS)
    radio = Radio(5.0, 0.0, latency_rounds, np.random.default_rng(0))
    return Bench(controller, positions, np.array([[-3.0, 0.0]]), radio=radio)


def _arrivals(bench: Bench, rounds: int) -> np.ndarray:
    """The first round at which each robot holds a pattern (-1: never)."""
    arrived = np.full(bench.controller.robot_count, -1)
    for _ in range(rounds):
        bench.step()
        new = (bench.controller.pattern_of >= 0) & (arrived < 0)
        arrived[new] = bench.round - 1
    return arrived


def test_the_pattern_travels_one_hop_per_control_step():
    bench = _chain(6, 4.5)
    arrived = _arrivals(bench, 60)
    assert bench.controller.organising.tolist() == [True] + [False] * 5
    assert arrived[0] >= 0
    assert (arrived - arrived[0]).tolist() == list(range(6))
    assert np.all(np.isfinite(bench.controller.steering_to))


@pytest.mark.parametrize("latency", [1, 3])
def test_latency_delays_the_pattern_by_exactly_its_control_periods(latency):
    ideal = _arrivals(_chain(4, 4.5), 80)
    delayed = _arrivals(_chain(4, 4.5, latency), 80)
    hop = np.arange(4)
    assert (delayed - delayed[0]).tolist() == ((1 + latency) * hop).tolist()
    assert (ideal - ideal[0]).tolist() == hop.tolist()


def test_wheel_speeds_respect_the_cap_and_turn_toward_the_command():
    velocity = np.array([[10.0, 0.0], [0.0, 10.0], [0.0, 0.001]])
    left, right = wheel_speeds(velocity, np.zeros(3), 0.8, 0.053, 0.0205, arrival_speed=0.02)
    rims = np.abs(np.column_stack([left, right])) * 0.0205
    assert np.all(rims <= 0.8 + 1e-12)
    assert left[0] == right[0] == pytest.approx(0.8 / 0.0205)
    assert right[1] > left[1]
    assert left[2] == right[2] == 0.0


def test_a_physics_blow_up_stops_the_run_with_a_clear_error(monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)  # MuJoCo writes MUJOCO_LOG.TXT where it runs
    scene = _scene("[[-6.0, -3.0, 0.0]]", duration=1.0)
    simulation = Simulation(scene, preset("paper"))

    def explode(*_):
        simulation.data.qpos[0] = np.nan

    monkeypatch.setattr(simulation, "_move_mocap", explode)
    with pytest.raises(SimulationError, match="diverged"):
        simulation.run()


def test_claims_and_the_central_solve_give_every_robot_its_own_slot_where_eq20_bunches():
    count = 6
    positions = np.column_stack([np.linspace(-1.0, 1.0, count), np.full(count, -5.0)])
    chosen = {}
    for rule in ("claims", "assignment", "nearest"):
        controller = SwarmController(
            count, preset("paper"), dataclasses.replace(SETTINGS, slot_rule=rule)
        )
        bench = Bench(controller, positions, np.zeros((1, 2)), comm_range=10.0, sensing_range=10.0)
        for _ in range(30):
            bench.step()
        chosen[rule] = len(np.unique(np.round(controller.steering_to, 6), axis=0))
    assert chosen["claims"] == chosen["assignment"] == count
    assert chosen["nearest"] < count


@pytest.mark.slow  # a scenario: 15 s of a drifting target, 30 pattern regenerations
def test_a_long_run_keeps_only_the_patterns_robots_hold():
    scene = parse_scene("""
name = "drifting"
duration = 15.0
[swarm]
count = 6
spawn = { center = [0.0, -4.0], radius = 1.0 }
[[targets]]
path = [[0.0, 0.0, 0.0], [15.0, 3.0, 0.0]]
""")
    simulation = Simulation(scene, preset("paper"))
    simulation.run()
    controller = simulation.controller
    assert controller.regenerations == 30
    assert 1 <= len(controller.patterns) <= 3
    assert set(controller.patterns) == set(controller.pattern_targets)
    assert set(controller.pattern_of[controller.pattern_of >= 0]) <= set(controller.patterns)
