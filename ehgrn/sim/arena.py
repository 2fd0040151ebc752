"""The MuJoCo world of a scene, assembled with ``mujoco.MjSpec``: a floor, a camera from above,
N e-pucks attached with prefixes and free joints, and targets and obstacles as mocap bodies.

Wheel limits follow from the scene's speed cap: a wheel rim never exceeds ``max_speed``.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from ehgrn.model_files import models_dir
from ehgrn.scene import Scene

MODELS = models_dir()  # the repository's models/ (one copy; packaged by setup.py)
ROBOT_FILE = MODELS / "epuck.xml"
WHEEL_RADIUS = 0.0205  # m
AXLE_LENGTH = 0.053  # m, wheel separation
BODY_RADIUS = 0.037  # m
BODY_HEIGHT = 0.05  # m
TARGET_RADIUS = 0.15  # m, drawn only
OBSTACLE_HEIGHT = 0.3  # m


@dataclass(frozen=True)
class Arena:
    """The compiled world and the index arrays that read it without Python loops."""

    model: mujoco.MjModel
    spec: mujoco.MjSpec
    robot_qpos: NDArray[np.int64]  # (N,) start of each robot's free joint in qpos
    robot_qvel: NDArray[np.int64]  # (N,) start in qvel
    robot_shell_geoms: NDArray[np.int64]  # (N,) collision geom of each robot body
    left_actuators: NDArray[np.int64]
    right_actuators: NDArray[np.int64]
    target_mocap: NDArray[np.int64]
    obstacle_mocap: NDArray[np.int64]
    obstacle_geoms: NDArray[np.int64]


def spawn_poses(scene: Scene, rng: np.random.Generator, min_separation: float = 0.25) -> NDArray:
    """Start poses (N, 3): x, y (m), heading (rad); uniform in the spawn disc, kept apart."""
    if scene.positions is not None:
        return np.asarray(scene.positions, dtype=float)
    poses = np.zeros((scene.robot_count, 3))
    placed = 0
    for _ in range(1000 * scene.robot_count):
        radius = scene.spawn_radius * np.sqrt(rng.random())
        angle = 2 * np.pi * rng.random()
        point = scene.spawn_center + radius * np.array([np.cos(angle), np.sin(angle)])
        if placed and np.min(np.linalg.norm(poses[:placed, :2] - point, axis=1)) < min_separation:
            continue
        poses[placed] = [point[0], point[1], rng.uniform(-np.pi, np.pi)]
        placed += 1
        if placed == scene.robot_count:
            return poses
    raise ValueError(
        f"cannot place {scene.robot_count} robots {min_separation} m apart in the spawn disc"
    )


def _world(scene: Scene, extent: float) -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    spec.modelname = scene.name
    spec.compiler.autolimits = True
    spec.option.timestep = 1.0 / scene.rates.physics
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.4, 0.4, 0.4]
    spec.visual.headlight.specular = [0.0, 0.0, 0.0]
    spec.visual.map.zfar = 200.0
    spec.stat.extent = extent
    texture = spec.add_texture(
        name="grid",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        width=256,
        height=256,
        rgb1=[0.93, 0.93, 0.93],
        rgb2=[0.86, 0.86, 0.86],
    )
    material = spec.add_material(name="floor", texrepeat=[extent, extent], texuniform=True)
    material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = texture.name
    spec.worldbody.add_geom(
        name="floor",
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[extent, extent, 0.1],
        material="floor",
        contype=0,
        conaffinity=1,
    )
    spec.worldbody.add_light(
        pos=[0, 0, 30], dir=[0, 0, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL, castshadow=0
    )
    return spec


def build_arena(scene: Scene, poses: NDArray) -> Arena:
    """Compile the scene's world with robots at ``poses`` (N, 3)."""
    landmarks = np.vstack(
        [poses[:, :2], scene.target_positions(0.0), scene.obstacle_positions(0.0)]
    )
    centre = landmarks.mean(axis=0)
    extent = float(2 * np.max(np.abs(landmarks - centre)) + 20.0)
    spec = _world(scene, extent)
    spec.worldbody.add_camera(
        name="top",
        pos=[centre[0], centre[1], extent],
        quat=[1, 0, 0, 0],
        fovy=45.0,
        mode=mujoco.mjtCamLight.mjCAMLIGHT_FIXED,
    )
    robot = mujoco.MjSpec.from_file(str(ROBOT_FILE))
    spec.copy_during_attach = True
    max_wheel_speed = scene.max_speed / WHEEL_RADIUS
    for actuator in robot.actuators:
        actuator.ctrlrange = [-max_wheel_speed, max_wheel_speed]
    for index, (x, y, heading) in enumerate(poses):
        frame = spec.worldbody.add_frame(
            pos=[x, y, 0.0], quat=[np.cos(heading / 2), 0.0, 0.0, np.sin(heading / 2)]
        )
        spec.attach(robot, prefix=f"robot{index}/", frame=frame)
        spec.body(f"robot{index}/epuck").add_freejoint(name=f"robot{index}/root")
    for index, _ in enumerate(scene.targets):
        body = spec.worldbody.add_body(name=f"target{index}", mocap=True)
        body.add_geom(
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[TARGET_RADIUS, 0.05, 0],
            rgba=[0.9, 0.1, 0.1, 1],
            contype=0,
            conaffinity=0,
            pos=[0, 0, 0.05],
        )
    for index, obstacle in enumerate(scene.obstacles):
        body = spec.worldbody.add_body(name=f"obstacle{index}", mocap=True)
        body.add_geom(
            name=f"obstacle{index}",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[obstacle.radius, OBSTACLE_HEIGHT / 2, 0],
            pos=[0, 0, OBSTACLE_HEIGHT / 2],
            rgba=[0.2, 0.2, 0.25, 1],
            contype=2,
            conaffinity=2,
            condim=1,
        )
    model = spec.compile()
    count = len(poses)

    def ids(kind: mujoco.mjtObj, names: list[str]) -> NDArray[np.int64]:
        return np.array([mujoco.mj_name2id(model, kind, name) for name in names], dtype=np.int64)

    joints = ids(mujoco.mjtObj.mjOBJ_JOINT, [f"robot{i}/root" for i in range(count)])
    obstacle_bodies = ids(
        mujoco.mjtObj.mjOBJ_BODY, [f"obstacle{i}" for i in range(len(scene.obstacles))]
    )
    target_bodies = ids(mujoco.mjtObj.mjOBJ_BODY, [f"target{i}" for i in range(len(scene.targets))])
    return Arena(
        model=model,
        spec=spec,
        robot_qpos=model.jnt_qposadr[joints].astype(np.int64),
        robot_qvel=model.jnt_dofadr[joints].astype(np.int64),
        robot_shell_geoms=ids(mujoco.mjtObj.mjOBJ_GEOM, [f"robot{i}/shell" for i in range(count)]),
        left_actuators=ids(
            mujoco.mjtObj.mjOBJ_ACTUATOR, [f"robot{i}/left_wheel" for i in range(count)]
        ),
        right_actuators=ids(
            mujoco.mjtObj.mjOBJ_ACTUATOR, [f"robot{i}/right_wheel" for i in range(count)]
        ),
        target_mocap=model.body_mocapid[target_bodies].astype(np.int64),
        obstacle_mocap=model.body_mocapid[obstacle_bodies].astype(np.int64),
        obstacle_geoms=ids(
            mujoco.mjtObj.mjOBJ_GEOM, [f"obstacle{i}" for i in range(len(scene.obstacles))]
        ),
    )
