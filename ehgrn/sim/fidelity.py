"""Fidelity probes of the robot model: five short manoeuvres on bare MuJoCo, for any base and
physics rate, so that a faster model can be compared with the reference (free base, 200 Hz).

- ``straight``: both wheels at 0.78 m/s rim speed for 2 s, then stopped for 50 ms and
  driven again (a control period's step in the command);
- ``slow_start``: both wheels from rest to the e-puck profile's largest rim command
  (0.103 m/s) for 1 s, where the torque limit does not bind and only the servo and the
  contact shape the start;
- ``turn``: wheels at -/+0.2 m/s (turn in place) for 2 s;
- ``crash``: two robots 0.6 m apart drive head-on at 0.78 m/s and keep pushing;
- ``push``: a 0.5 m obstacle moving at 0.6 m/s runs into a robot whose wheels hold still.

Each returns a small dict of measured quantities (SI units); ``tools/model_fidelity.py``
prints them side by side and ``tests/test_model.py`` checks them.
"""

from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from ehgrn.scene import Physics, Rates, Scene, parse_scene
from ehgrn.sim.arena import AXLE_LENGTH, BODY_RADIUS, WHEEL_RADIUS, Arena, build_arena

RIM_SPEED = 0.78  # m/s, the controller's largest rim command (0.98 x the 0.8 m/s cap)
SLOW_RIM_SPEED = 0.103  # m/s, the e-puck profile's largest rim command (0.8 x 0.129 m/s)
TURN_RIM_SPEED = 0.2  # m/s
OBSTACLE_SPEED = 0.6  # m/s, the paper's moving obstacle
OBSTACLE_RADIUS = 0.5  # m


def probe_world(
    poses: list[list[float]],
    base: str = Physics().base,
    physics_hz: float = Rates().physics,
    obstacle_path: str = "",
    sleep: bool = Physics().sleep,
) -> tuple[Arena, mujoco.MjData, Scene]:
    """Robots at ``poses`` (x, y, heading) on bare MuJoCo, at rest, with a far target and an
    obstacle of 0.5 m on ``obstacle_path`` if given (scene file ``path`` syntax)."""
    rows = ", ".join(f"[{x}, {y}, {h}]" for x, y, h in poses)
    obstacle = (
        f"[[obstacles]]\nradius = {OBSTACLE_RADIUS}\npath = {obstacle_path}\n"
        if obstacle_path
        else ""
    )
    scene = parse_scene(f"""
name = "fidelity"
duration = 4.0
[swarm]
count = {len(poses)}
positions = [{rows}]
[[targets]]
position = [30.0, 30.0]
{obstacle}""")
    scene = dataclasses.replace(
        scene,
        physics=Physics(base=base, sleep=sleep),
        rates=dataclasses.replace(Rates(), physics=physics_hz),
    )
    arena = build_arena(scene, np.asarray(scene.positions))
    data = mujoco.MjData(arena.model)
    mujoco.mj_resetDataKeyframe(arena.model, data, arena.spawn_key)
    if len(arena.obstacle_mocap):
        data.mocap_pos[arena.obstacle_mocap, :2] = scene.obstacle_positions(0.0)
    mujoco.mj_forward(arena.model, data)
    return arena, data, scene


def _drive(arena: Arena, data: mujoco.MjData, left: float, right: float) -> None:
    data.ctrl[arena.left_actuators] = left / WHEEL_RADIUS
    data.ctrl[arena.right_actuators] = right / WHEEL_RADIUS
    arena.keep_commanded_awake(data)


def _tilt(arena: Arena, data: mujoco.MjData) -> float:
    """Largest angle (rad) between a robot's up axis and the world's."""
    bodies = arena.model.jnt_bodyid[np.searchsorted(arena.model.jnt_qposadr, arena.robot_qpos)]
    up = data.xmat[bodies][:, 8]  # z component of the body's z axis
    return float(np.max(np.arccos(np.clip(up, -1.0, 1.0))))


def _warnings(data: mujoco.MjData) -> int:
    return int(sum(warning.number for warning in data.warning))


def straight(base: str, physics_hz: float) -> dict[str, float]:
    """Steady speed over the second second against the rim speed; lift and tilt."""
    arena, data, _ = probe_world([[0.0, 0.0, 0.0]], base, physics_hz)
    _drive(arena, data, RIM_SPEED, RIM_SPEED)
    steps = int(physics_hz)
    tilt, lift, speeds = 0.0, 0.0, []
    for step in range(2 * steps):
        mujoco.mj_step(arena.model, data)
        tilt = max(tilt, _tilt(arena, data))
        lift = max(lift, float(data.qpos[arena.robot_qpos[0] + 2]))
        if step >= steps:
            speeds.append(float(np.hypot(*arena.planar_velocities(data.qvel)[0])))
    _, heading = arena.poses(data.qpos)
    _drive(arena, data, 0.0, 0.0)
    mujoco.mj_step(arena.model, data, int(0.05 * physics_hz))
    _drive(arena, data, RIM_SPEED, RIM_SPEED)
    restart = []
    for _ in range(steps // 2):
        mujoco.mj_step(arena.model, data)
        restart.append(float(np.hypot(*arena.planar_velocities(data.qvel)[0])))
    return {
        "speed_ratio": float(np.mean(speeds)) / RIM_SPEED,
        "peak_speed_ratio": max(speeds) / RIM_SPEED,
        "restart_peak_ratio": max(restart) / RIM_SPEED,
        "heading_drift": float(abs(heading[0])),
        "lift": lift,
        "tilt": tilt,
        "warnings": _warnings(data),
    }


def slow_start(base: str, physics_hz: float) -> dict[str, float]:
    """Fastest body speed against the rim speed over 1 s from rest at e-puck rim speed."""
    arena, data, _ = probe_world([[0.0, 0.0, 0.0]], base, physics_hz)
    mujoco.mj_step(arena.model, data, int(0.5 * physics_hz))  # settle on the floor
    _drive(arena, data, SLOW_RIM_SPEED, SLOW_RIM_SPEED)
    peak = 0.0
    for _ in range(int(physics_hz)):
        mujoco.mj_step(arena.model, data)
        peak = max(peak, float(np.hypot(*arena.planar_velocities(data.qvel)[0])))
    return {"start_peak_ratio": peak / SLOW_RIM_SPEED, "warnings": _warnings(data)}


def turn(base: str, physics_hz: float) -> dict[str, float]:
    """Mean yaw rate over the second second against the ideal 2 v / axle; centre drift."""
    arena, data, _ = probe_world([[0.0, 0.0, 0.0]], base, physics_hz)
    _drive(arena, data, -TURN_RIM_SPEED, TURN_RIM_SPEED)
    steps = int(physics_hz)
    mujoco.mj_step(arena.model, data, steps)
    _, start = arena.poses(data.qpos)
    turned = 0.0
    for _ in range(steps):
        _, before = arena.poses(data.qpos)
        mujoco.mj_step(arena.model, data)
        _, after = arena.poses(data.qpos)
        turned += float((after[0] - before[0] + np.pi) % (2 * np.pi) - np.pi)
    positions, _ = arena.poses(data.qpos)
    ideal = 2 * TURN_RIM_SPEED / AXLE_LENGTH
    return {
        "yaw_rate_ratio": turned / ideal,
        "centre_drift": float(np.hypot(*positions[0])),
        "warnings": _warnings(data),
    }


def crash(base: str, physics_hz: float) -> dict[str, float]:
    """Head-on at full speed, pushing on for 2 s: deepest overlap of the shells, fastest
    speed after the first touch, lift and tilt."""
    arena, data, _ = probe_world([[-0.3, 0.0, 0.0], [0.3, 0.0, np.pi]], base, physics_hz)
    _drive(arena, data, RIM_SPEED, RIM_SPEED)
    overlap, after_speed, tilt, lift, touched = 0.0, 0.0, 0.0, 0.0, False
    for _ in range(int(2 * physics_hz)):
        mujoco.mj_step(arena.model, data)
        positions, _ = arena.poses(data.qpos)
        depth = 2 * BODY_RADIUS - float(np.hypot(*(positions[0] - positions[1])))
        touched = touched or depth > 0
        overlap = max(overlap, depth)
        if touched:
            speeds = np.hypot(*arena.planar_velocities(data.qvel).T)
            after_speed = max(after_speed, float(speeds.max()))
        tilt = max(tilt, _tilt(arena, data))
        lift = max(lift, float(np.max(data.qpos[arena.robot_qpos + 2])))
    return {
        "overlap": overlap,
        "speed_after_touch": after_speed,
        "lift": lift,
        "tilt": tilt,
        "warnings": _warnings(data),
    }


def push(base: str, physics_hz: float) -> dict[str, float]:
    """An obstacle at 0.6 m/s hits a robot that holds its wheels still: the robot's travel
    over 2 s, its fastest speed, the deepest overlap with the obstacle, lift and tilt."""
    path = f"[[0.0, -1.0, 0.0], [4.0, {-1.0 + 4 * OBSTACLE_SPEED}, 0.0]]"
    arena, data, scene = probe_world([[0.0, 0.0, 0.3]], base, physics_hz, obstacle_path=path)
    _drive(arena, data, 0.0, 0.0)
    top_speed, overlap, tilt, lift = 0.0, 0.0, 0.0, 0.0
    for _ in range(int(2 * physics_hz)):
        data.mocap_pos[arena.obstacle_mocap, :2] = scene.obstacle_positions(data.time)
        mujoco.mj_step(arena.model, data)
        positions, _ = arena.poses(data.qpos)
        gap = float(np.hypot(*(positions[0] - data.mocap_pos[arena.obstacle_mocap[0], :2])))
        overlap = max(overlap, OBSTACLE_RADIUS + BODY_RADIUS - gap)
        top_speed = max(top_speed, float(np.hypot(*arena.planar_velocities(data.qvel)[0])))
        tilt = max(tilt, _tilt(arena, data))
        lift = max(lift, float(data.qpos[arena.robot_qpos[0] + 2]))
    positions, _ = arena.poses(data.qpos)
    return {
        "travel": float(np.hypot(*positions[0])),
        "top_speed": top_speed,
        "overlap": overlap,
        "lift": lift,
        "tilt": tilt,
        "warnings": _warnings(data),
    }


PROBES = {
    "straight": straight,
    "slow_start": slow_start,
    "turn": turn,
    "crash": crash,
    "push": push,
}
