"""Sleeping robots (``[physics] sleep``): a robot at rest whose wheels are told to stop drops
out of the physics, and wakes on a wheel command, a touch by a robot or a moving obstacle."""

import dataclasses

import mujoco
import numpy as np
import pytest

from ehgrn.observers.metrics_observer import MetricsObserver
from ehgrn.scene import Physics, parse_scene
from ehgrn.sim.arena import WHEEL_RADIUS
from ehgrn.sim.fidelity import probe_world
from ehgrn.sim.simulation import Simulation

from .conftest import MINIMAL_SCENE

SPEED = 0.3  # m/s rim speed of a driven robot


def _asleep(arena, data):
    return data.tree_asleep[arena.robot_trees] >= 0


def _drive(arena, data, robots, speed):
    data.ctrl[arena.left_actuators[robots]] = speed / WHEEL_RADIUS
    data.ctrl[arena.right_actuators[robots]] = speed / WHEEL_RADIUS
    arena.keep_commanded_awake(data)


@pytest.mark.parametrize("sleep", [True, False])
def test_a_robot_at_rest_with_stopped_wheels_sleeps_only_where_allowed(sleep):
    arena, data, _ = probe_world([[0.0, 0.0, 0.0]], sleep=sleep)
    mujoco.mj_step(arena.model, data, 80)
    assert _asleep(arena, data).tolist() == [sleep]


def test_a_wheel_command_wakes_a_sleeping_robot_and_it_drives_as_if_it_never_slept():
    travelled = {}
    for sleep in (True, False):
        arena, data, _ = probe_world([[0.0, 0.0, 0.0]], sleep=sleep)
        mujoco.mj_step(arena.model, data, 80)
        _drive(arena, data, [0], SPEED)
        mujoco.mj_step(arena.model, data, 80)
        assert not _asleep(arena, data).any()
        travelled[sleep] = arena.poses(data.qpos)[0][0, 0]
    assert travelled[True] > 0.25
    assert travelled[True] == pytest.approx(travelled[False], abs=1e-4)


def test_a_command_written_without_waking_leaves_the_sleeper_in_place():
    """Why ``Arena.keep_commanded_awake`` exists: MuJoCo does not wake a tree on a new ctrl."""
    arena, data, _ = probe_world([[0.0, 0.0, 0.0]])
    mujoco.mj_step(arena.model, data, 80)
    data.ctrl[:] = SPEED / WHEEL_RADIUS
    mujoco.mj_step(arena.model, data, 80)
    assert abs(arena.poses(data.qpos)[0][0, 0]) < 1e-6


def test_a_robot_driving_into_a_sleeper_wakes_and_shoves_it():
    arena, data, _ = probe_world([[-0.5, 0.0, 0.0], [0.0, 0.0, 0.0]])
    mujoco.mj_step(arena.model, data, 80)
    assert _asleep(arena, data).all()
    _drive(arena, data, [0], SPEED)
    mujoco.mj_step(arena.model, data, 240)
    positions, _ = arena.poses(data.qpos)
    assert positions[1, 0] > 0.1, "the parked robot was pushed along"
    assert positions[1, 0] - positions[0, 0] > 0.07, "and never passed through"


def test_a_moving_obstacle_wakes_and_pushes_a_sleeper():
    arena, data, scene = probe_world(
        [[0.0, 0.0, 0.3]], obstacle_path="[[0.0, -1.0, 0.0], [4.0, 1.4, 0.0]]"
    )
    mujoco.mj_step(arena.model, data, 20)
    assert _asleep(arena, data).all()
    for _ in range(160):
        data.mocap_pos[arena.obstacle_mocap, :2] = scene.obstacle_positions(data.time)
        mujoco.mj_step(arena.model, data)
    positions, _ = arena.poses(data.qpos)
    assert np.hypot(*positions[0]) > 0.2


def test_a_converged_swarm_sleeps_and_ends_where_it_would_awake():
    finals = {}
    for sleep in (True, False):
        scene = dataclasses.replace(
            parse_scene(MINIMAL_SCENE), duration=12.0, physics=Physics(sleep=sleep)
        )
        simulation = Simulation(scene)
        simulation.run()
        finals[sleep] = simulation.poses()[0]
        if sleep:
            asleep = _asleep(simulation.arena, simulation.data)
    assert asleep.mean() >= 0.5
    assert np.abs(finals[True] - finals[False]).max() < 0.01


def test_a_robot_commanded_to_creep_below_the_sleep_tolerance_stays_awake():
    """MuJoCo would put it to sleep (its velocity is under 1 mm/s): the command keeps it up."""
    for kept_awake in (True, False):
        arena, data, _ = probe_world([[0.0, 0.0, 0.0]])
        mujoco.mj_step(arena.model, data, 80)
        data.ctrl[:] = 0.0002 / WHEEL_RADIUS  # 0.2 mm/s
        if kept_awake:
            arena.keep_commanded_awake(data)
        for _ in range(80):
            mujoco.mj_step(arena.model, data)
        assert _asleep(arena, data)[0] != kept_awake
    assert arena.poses(data.qpos)[0][0, 0] == 0.0  # the sleeper never moved


def test_the_simulation_wakes_a_sleeping_robot_its_controller_commands():
    scene = dataclasses.replace(parse_scene(MINIMAL_SCENE), duration=12.0)
    simulation = Simulation(scene)
    simulation.run()
    asleep = np.flatnonzero(_asleep(simulation.arena, simulation.data))
    assert len(asleep)
    robot = int(asleep[0])
    before = simulation.poses()[0][robot].copy()
    count = scene.robot_count
    speed = np.zeros(count)
    speed[robot] = 3.0  # rad/s on both wheels
    simulation.controller.control_step = lambda sensing: (speed, speed)
    for index in range(240, 250):
        simulation.control_step(index)
    assert np.hypot(*(simulation.poses()[0][robot] - before)) > 0.02


TWO_ROBOTS = """
name = "two"
duration = 20.0
[swarm]
count = 2
positions = [[0.0, -6.0, 0.0], [0.3, -6.0, 0.0]]
[[targets]]
position = [0.0, 0.0]
"""


def test_two_robots_asleep_against_each_other_are_one_touch_not_a_new_one_on_waking():
    """MuJoCo skips the contact of two sleepers: without the simulation's rule the touch
    would end when they fall asleep and count again when one of them wakes against the
    other."""
    observer = MetricsObserver()
    simulation = Simulation(parse_scene(TWO_ROBOTS), observers=[observer])
    arena, data = simulation.arena, simulation.data
    wheel = SPEED / WHEEL_RADIUS
    commands = {"push": [wheel, 0.0], "rest": [0.0, 0.0], "press": [0.0, -wheel]}
    phase = {"now": "push"}
    simulation.controller.control_step = lambda sensing: (
        np.array(commands[phase["now"]]),
        np.array(commands[phase["now"]]),
    )
    asleep_in_contact = pressed_in_contact = False
    simulation._publish()
    for index in range(320):
        phase["now"] = "push" if index < 20 else "rest" if index < 300 else "press"
        simulation.control_step(index)
        if (index + 1) % simulation.controls_per_log == 0:
            simulation._publish()
        if phase["now"] == "rest" and _asleep(arena, data).all():
            asleep_in_contact = asleep_in_contact or (0, 1) in simulation._contacts_now
            assert simulation._robot_contacts()[0].size == 0, "MuJoCo skips their contact"
        if phase["now"] == "press":
            assert not _asleep(arena, data).any()
            pressed_in_contact = pressed_in_contact or simulation._robot_contacts()[0].size > 0
    assert asleep_in_contact, "the two came to rest touching and slept"
    assert pressed_in_contact, "the woken robot pressed against the other"
    assert sum(row.new_robot_contacts for row in observer.rows) == 1


def test_holding_the_stopped_keeps_an_awake_robot_up_and_leaves_a_sleeper_asleep():
    arena, data, _ = probe_world([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    mujoco.mj_step(arena.model, data, 80)
    assert _asleep(arena, data).all()
    _drive(arena, data, [0], SPEED)  # wakes robot 0
    mujoco.mj_step(arena.model, data, 8)
    data.ctrl[:] = 0.0
    for _ in range(40):
        arena.keep_commanded_awake(data, hold_resting=True)
        mujoco.mj_step(arena.model, data, 4)
    assert _asleep(arena, data).tolist() == [False, True]
    arena.keep_commanded_awake(data)
    mujoco.mj_step(arena.model, data, 80)
    assert _asleep(arena, data).all()


def test_robots_of_a_simulation_fall_asleep_only_in_the_sleep_gates_window():
    scene = dataclasses.replace(parse_scene(MINIMAL_SCENE), duration=12.0, seed=5)
    simulation = Simulation(scene)
    period, window = simulation.sleep_gate
    assert (period, window) == (10, 3)  # 0.5 s at 20 Hz; 12 physics steps >= mjMINAWAKE
    onsets, before = [], _asleep(simulation.arena, simulation.data)
    for index in range(int(scene.duration * scene.rates.control)):
        simulation.control_step(index)
        now = _asleep(simulation.arena, simulation.data)
        onsets += [index] * int((now & ~before).sum())
        before = now
    assert len(onsets) >= 3
    assert all(index % period < window for index in onsets), onsets


def _replayed(simulation, commands, mocaps, keep_awake, gate=True):
    """The loop's wheel commands (and mocap positions) replayed on a fresh ``MjData``: woken
    and held as the loop does (``keep_awake``), woken only (``gate`` off), or not at all."""
    model = simulation.model
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, simulation.arena.spawn_key)
    mujoco.mj_forward(model, data)
    for index, (ctrl, mocap) in enumerate(zip(commands, mocaps, strict=True)):
        data.ctrl[:] = ctrl
        data.mocap_pos[:] = mocap
        if keep_awake and gate:
            simulation.keep_awake(data, index)
        elif keep_awake:
            simulation.arena.keep_commanded_awake(data)
        mujoco.mj_step(model, data, simulation.physics_per_control)
    return data


def test_a_bare_replay_of_the_loops_commands_through_keep_awake_is_the_loops_physics():
    """What ``tools/bench_sim.py`` compares the loop with: the same commands, woken and held
    as the loop does (``Simulation.keep_awake``), give its physics bit for bit, robots falling
    asleep included; woken without the sleep gate's hold, or not woken, they do not."""
    scene = dataclasses.replace(parse_scene(MINIMAL_SCENE), duration=12.0, seed=5)
    simulation = Simulation(scene)
    commands, mocaps, step = [], [], simulation.control_step

    def recorded(index: int) -> None:
        step(index)
        commands.append(simulation.data.ctrl.copy())
        mocaps.append(simulation.data.mocap_pos.copy())

    simulation.control_step = recorded
    simulation.run()
    assert _asleep(simulation.arena, simulation.data).any()
    replayed = _replayed(simulation, commands, mocaps, keep_awake=True)
    assert replayed.qpos.tobytes() == simulation.data.qpos.tobytes()
    assert replayed.tree_asleep.tolist() == simulation.data.tree_asleep.tolist()
    ungated = _replayed(simulation, commands, mocaps, keep_awake=True, gate=False)
    assert ungated.qpos.tobytes() != simulation.data.qpos.tobytes()
    unwoken = _replayed(simulation, commands, mocaps, keep_awake=False)
    assert unwoken.qpos.tobytes() != simulation.data.qpos.tobytes()
