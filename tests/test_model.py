"""The e-puck model in MuJoCo Menagerie's manner: it loads, and steps under random controls
without a single MuJoCo warning."""

import mujoco
import numpy as np
import pytest

from ehgrn.scene import parse_scene
from ehgrn.sim.arena import MODELS, build_arena, spawn_poses

from .conftest import MINIMAL_SCENE


def _step_randomly(model, data, seconds, seed):
    rng = np.random.default_rng(seed)
    low, high = model.actuator_ctrlrange.T
    for _ in range(int(seconds / model.opt.timestep / 10)):
        data.ctrl[:] = rng.uniform(low, high)
        mujoco.mj_step(model, data, 10)
    return [warning.number for warning in data.warning]


def test_robot_file_holds_no_global_option_compiler_or_freejoint():
    text = (MODELS / "epuck.xml").read_text()
    for forbidden in ("<option", "<compiler", "<freejoint", 'type="free"'):
        assert forbidden not in text


@pytest.mark.parametrize("scene_file", ["scene.xml"])
def test_scene_steps_one_second_under_random_controls_without_warnings(scene_file):
    model = mujoco.MjModel.from_xml_path(str(MODELS / scene_file))
    data = mujoco.MjData(model)
    assert _step_randomly(model, data, 1.0, seed=0) == [0] * len(data.warning)
    assert np.all(np.isfinite(data.qpos))
    assert abs(data.qpos[2]) < 0.01, "the robot stays on the floor"


def test_arena_of_twenty_robots_steps_without_warnings():
    scene = parse_scene(MINIMAL_SCENE.replace("count = 4", "count = 20"))
    arena = build_arena(scene, spawn_poses(scene, np.random.default_rng(3)))
    data = mujoco.MjData(arena.model)
    assert _step_randomly(arena.model, data, 1.0, seed=1) == [0] * len(data.warning)
    heights = data.qpos[arena.robot_qpos + 2]
    assert np.all(np.abs(heights) < 0.01)


def test_wheels_roll_the_robot_forward_at_rim_speed():
    model = mujoco.MjModel.from_xml_path(str(MODELS / "scene.xml"))
    data = mujoco.MjData(model)
    data.ctrl[:] = 6.0  # rad/s, rim speed 6.0 * 0.0205 m
    mujoco.mj_step(model, data, int(1.0 / model.opt.timestep))
    assert data.qvel[0] == pytest.approx(6.0 * 0.0205, rel=0.03)
    assert abs(data.qvel[1]) < 1e-3


def test_spawn_keeps_robots_apart_inside_the_disc():
    scene = parse_scene(MINIMAL_SCENE.replace("count = 4", "count = 30"))
    poses = spawn_poses(scene, np.random.default_rng(0))
    gaps = np.linalg.norm(poses[:, None, :2] - poses[None, :, :2], axis=2)
    np.fill_diagonal(gaps, np.inf)
    assert gaps.min() >= 0.25
    assert np.all(np.linalg.norm(poses[:, :2] - scene.spawn_center, axis=1) <= scene.spawn_radius)
