"""The e-puck model in MuJoCo Menagerie's manner: it loads, and steps under random controls
without a single MuJoCo warning."""

import dataclasses

import mujoco
import numpy as np
import pytest

import ehgrn.sim.arena as arena_module
from ehgrn.errors import SimulationError
from ehgrn.scene import BASES, Physics, Rates, parse_scene
from ehgrn.sim.arena import MODELS, VISUAL_GROUP, build_arena, spawn_poses
from ehgrn.sim.fidelity import OBSTACLE_SPEED, PROBES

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


@pytest.mark.parametrize("base", BASES)
def test_arena_of_twenty_robots_steps_without_warnings(base):
    scene = parse_scene(MINIMAL_SCENE.replace("count = 4", "count = 20"))
    scene = dataclasses.replace(scene, physics=Physics(base=base))
    arena = build_arena(scene, spawn_poses(scene, np.random.default_rng(3)))
    data = mujoco.MjData(arena.model)
    mujoco.mj_resetDataKeyframe(arena.model, data, arena.spawn_key)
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


# Fidelity of the default base and rate against the reference (free base, 200 Hz) -----------
REFERENCE = ("free", 200.0)
DEFAULT = (Physics().base, Rates().physics)


@pytest.fixture(scope="module")
def probes():
    return {
        variant: {name: probe(*variant) for name, probe in PROBES.items()}
        for variant in (REFERENCE, DEFAULT)
    }


def test_default_base_drives_straight_like_the_reference(probes):
    fast, reference = probes[DEFAULT]["straight"], probes[REFERENCE]["straight"]
    assert fast["speed_ratio"] == pytest.approx(reference["speed_ratio"], abs=0.01)
    assert fast["speed_ratio"] > 0.98 and fast["peak_speed_ratio"] <= 1.0
    assert fast["restart_peak_ratio"] <= 1.01, "no overshoot when the wheels start again"
    assert fast["heading_drift"] < 1e-6 and fast["lift"] < 1e-3
    assert fast["warnings"] == 0


def test_default_base_starts_at_epuck_speed_without_outrunning_its_wheels(probes):
    start, reference = probes[DEFAULT]["slow_start"], probes[REFERENCE]["slow_start"]
    assert start["start_peak_ratio"] > 0.98, "the body reaches its rims"
    assert start["start_peak_ratio"] <= reference["start_peak_ratio"] + 0.02, (
        "a start from rest outruns the rims no more than the reference's does"
    )
    assert start["warnings"] == 0


def test_default_base_turns_in_place_like_the_reference(probes):
    fast, reference = probes[DEFAULT]["turn"], probes[REFERENCE]["turn"]
    assert fast["yaw_rate_ratio"] == pytest.approx(reference["yaw_rate_ratio"], abs=0.01)
    assert fast["centre_drift"] < 1e-3 and fast["warnings"] == 0


def test_head_on_crash_stays_shallow_and_on_the_floor(probes):
    fast = probes[DEFAULT]["crash"]
    assert 0 < fast["overlap"] < 0.02, "shells touch but sink less than 2 cm into each other"
    assert fast["lift"] < 0.005 and fast["tilt"] < 1e-6
    assert fast["speed_after_touch"] <= 0.8 and fast["warnings"] == 0


def test_obstacle_pushes_a_robot_as_the_reference_does(probes):
    fast, reference = probes[DEFAULT]["push"], probes[REFERENCE]["push"]
    assert fast["travel"] == pytest.approx(reference["travel"], rel=0.03)
    assert fast["top_speed"] <= 1.05 * OBSTACLE_SPEED, "a pushed robot is not flung"
    assert 0 < fast["overlap"] < 0.03 and fast["warnings"] == 0


@pytest.mark.parametrize("base", BASES)
def test_poses_written_are_the_poses_read_for_both_bases(base):
    scene = dataclasses.replace(parse_scene(MINIMAL_SCENE), physics=Physics(base=base))
    poses = spawn_poses(scene, np.random.default_rng(2))
    arena = build_arena(scene, poses)
    data = mujoco.MjData(arena.model)
    mujoco.mj_resetDataKeyframe(arena.model, data, arena.spawn_key)
    positions, headings = arena.poses(data.qpos)
    assert np.allclose(positions, poses[:, :2]) and np.allclose(headings, poses[:, 2])
    mujoco.mj_forward(arena.model, data)
    bodies = [
        mujoco.mj_name2id(arena.model, mujoco.mjtObj.mjOBJ_BODY, f"robot{i}/epuck")
        for i in range(4)
    ]
    assert np.allclose(data.xpos[bodies, :2], poses[:, :2]), "the joints put the bodies there"


def test_physics_model_is_lean_and_render_model_is_full():
    scene = parse_scene(MINIMAL_SCENE)
    poses = spawn_poses(scene, np.random.default_rng(0))
    lean, full = build_arena(scene, poses), build_arena(scene, poses, visual=True)
    assert lean.model.nq == full.model.nq and lean.model.nu == full.model.nu
    assert not np.any(lean.model.geom_group == VISUAL_GROUP)
    assert np.count_nonzero(full.model.geom_group == VISUAL_GROUP) == 5 * 4
    robot_geoms = lean.model.geom_bodyid > 0
    assert np.count_nonzero(robot_geoms & (lean.model.geom_contype == 1)) == 2 * 4, (
        "a planar robot touches the floor with its two wheels only"
    )


def _pushed_crowd(count: int, side: int, seed: int):
    """``count`` robots 0.08 m apart in rows of ``side`` (shells 6 mm from touching) after
    40 control periods of random full-speed wheels: the arena and its data."""
    rows = ", ".join(f"[{0.08 * (i % side)}, {0.08 * (i // side)}, 0.0]" for i in range(count))
    scene = parse_scene(
        f'name = "crowd"\nduration = 1.0\n[swarm]\ncount = {count}\npositions = [{rows}]\n'
        "[[targets]]\nposition = [30.0, 30.0]\n"
    )
    arena = build_arena(scene, np.asarray(scene.positions))
    data = mujoco.MjData(arena.model)
    mujoco.mj_resetDataKeyframe(arena.model, data, arena.spawn_key)
    rng = np.random.default_rng(seed)
    for _ in range(40):
        data.ctrl[:] = rng.uniform(*arena.model.actuator_ctrlrange.T)
        mujoco.mj_step(arena.model, data, 5)
    assert data.ncon > 2 * count, "robots push each other, not only the floor"
    assert sum(warning.number for warning in data.warning) == 0
    return arena, data


def test_arena_memory_budget_holds_a_crowded_swarm_with_room_to_spare():
    arena, data = _pushed_crowd(225, 15, seed=0)
    assert data.maxuse_arena < arena.model.narena / 2


@pytest.fixture
def collision_budget(monkeypatch) -> int:
    """The arena budget without its 64 MB floor and with a tenth of the per-robot share:
    the collision step's 4 b^2 bytes and little else. Returns the per-robot bytes."""
    monkeypatch.setattr(arena_module, "ARENA_FLOOR", 0)
    monkeypatch.setattr(arena_module, "ARENA_PER_ROBOT", 6 << 10)
    return 6 << 10


def test_the_arena_budget_without_its_floor_holds_the_collision_step(collision_budget):
    """That budget holds a crowd pushing each other; the step uses more than 2 b^2 bytes,
    so half that term would not."""
    arena, data = _pushed_crowd(300, 20, seed=1)
    bodies = arena.model.nbody
    assert arena.model.narena == 4 * bodies * bodies + collision_budget * 300
    assert 2 * bodies * bodies < data.maxuse_arena <= arena.model.narena


def test_an_arena_the_machine_cannot_allocate_is_a_one_line_error(monkeypatch):
    monkeypatch.setattr(arena_module, "arena_memory", lambda bodies, robots: 1 << 50)
    scene = parse_scene(MINIMAL_SCENE)
    with pytest.raises(SimulationError, match=r"needs 1125899\.9 GB of memory .* could not"):
        build_arena(scene, spawn_poses(scene, np.random.default_rng(0)))


@pytest.mark.parametrize("base", BASES)
@pytest.mark.parametrize("visual", [False, True])
def test_the_arena_is_sized_for_every_body_of_the_compiled_world(collision_budget, base, visual):
    """The body count is taken from the small specs (the world's body list is slow to
    take at thousands of robots): it must be the compiled model's, with obstacles and
    targets in the world."""
    scene = dataclasses.replace(
        parse_scene(
            MINIMAL_SCENE.replace("count = 4", "count = 7")
            + "[[obstacles]]\nposition = [3.0, 3.0]\nradius = 0.3\n"
        ),
        physics=Physics(base=base),
    )
    arena = build_arena(scene, spawn_poses(scene, np.random.default_rng(0)), visual=visual)
    assert len(scene.obstacles) == 1 and len(scene.targets) >= 1
    bodies = arena.model.nbody
    assert arena.model.narena == 4 * bodies * bodies + collision_budget * 7
