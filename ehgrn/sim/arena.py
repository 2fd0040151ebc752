"""The MuJoCo world of a scene, assembled with ``mujoco.MjSpec``: a floor, a camera from above,
N e-pucks attached with prefixes, and targets and obstacles as mocap bodies.

The robot base is the scene's ``[physics] base``: ``planar`` (slide x, y, z and a yaw hinge;
the casters, which only carry pitch, are removed) or ``free`` (a free joint). The physics
model leaves out every visual-only geom; ``build_arena(..., visual=True)`` builds the same
world with them, for rendering (same joints, same qpos layout). Wheel limits follow from
the scene's speed cap: a wheel rim never exceeds ``max_speed``.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from copy import deepcopy as copy_element
from dataclasses import dataclass
from functools import cached_property
from xml.etree import ElementTree

import mujoco
import numpy as np
from numpy.typing import NDArray

from ehgrn.errors import SimulationError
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


#: qpos and qvel entries of each robot's base joints, by base.
BASE_QPOS = {"planar": 4, "free": 7}
VISUAL_GROUP = 2  # geom group of the robot file's visual-only geoms
CASTER_CLASS = "slider"  # the robot file's frictionless front and rear nubs


@dataclass(frozen=True)
class Arena:
    """The compiled world and the index arrays that read it without Python loops."""

    model: mujoco.MjModel
    spec: mujoco.MjSpec
    base: str  # "planar" or "free"
    robot_qpos: NDArray[np.int64]  # (N,) start of each robot's base joints in qpos
    robot_qvel: NDArray[np.int64]  # (N,) start in qvel
    robot_trees: NDArray[np.int64]  # (N,) kinematic tree of each robot (sleep state)
    robot_shell_geoms: NDArray[np.int64]  # (N,) collision geom of each robot body
    left_actuators: NDArray[np.int64]
    right_actuators: NDArray[np.int64]
    target_mocap: NDArray[np.int64]
    obstacle_mocap: NDArray[np.int64]
    obstacle_geoms: NDArray[np.int64]
    spawn_key: int  # keyframe holding the start poses (``mj_resetDataKeyframe``)

    def poses(self, qpos: NDArray) -> tuple[NDArray, NDArray]:
        """Planar positions (N, 2, m) and headings (N,, rad, in [-pi, pi)) from ``qpos``."""
        if self.base == "planar":
            pose = qpos[self._pose_rows]  # x, y, z, yaw
            return pose[:, :2], (pose[:, 3] + np.pi) % (2 * np.pi) - np.pi
        pose = qpos[self._pose_rows]  # x, y, z, qw, qx, qy, qz
        w, x, y, z = pose[:, 3], pose[:, 4], pose[:, 5], pose[:, 6]
        return pose[:, :2], np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))

    @cached_property
    def _pose_rows(self) -> NDArray[np.int64]:
        """(N, 4) planar or (N, 7) free: each robot's base coordinates in qpos."""
        return self.robot_qpos[:, None] + np.arange(4 if self.base == "planar" else 7)

    @cached_property
    def _velocity_rows(self) -> NDArray[np.int64]:
        return self.robot_qvel[:, None] + np.arange(2)

    def planar_velocities(self, qvel: NDArray) -> NDArray:
        """World-frame planar velocities (N, 2, m/s) of the robots' base frames: the first
        two base dofs in both bases (a free joint's linear velocity is in the world frame)."""
        return qvel[self._velocity_rows]

    def keep_commanded_awake(self, data: mujoco.MjData, hold_resting: bool = False) -> None:
        """Keep every robot whose wheels are commanded to turn awake, and wake it if asleep.

        MuJoCo never lets a tree sleep while its applied forces are nonzero bytes, and wakes a
        sleeping one that has them (``treeCanSleep``), but it ignores ``ctrl`` (its waking
        happens before actuation). So each commanded robot gets -0.0 as the applied force on
        its first base dof: not zero bytes (the sign bit), and adding it changes no force
        (x + -0.0 = x). The others get +0.0 and may sleep once at rest. Call after setting
        ``ctrl`` and before ``mj_step``.

        ``hold_resting``: the awake robots that are not commanded get -0.0 too, so that none
        starts falling asleep (the sleeping ones are left asleep): ``sleep_gate``.
        """
        ctrl = data.ctrl
        held = (ctrl[self.left_actuators] != 0) | (ctrl[self.right_actuators] != 0)
        if hold_resting:
            held |= data.tree_asleep[self.robot_trees] < 0
        data.qfrc_applied[self.robot_qvel] = np.where(held, -0.0, 0.0)

    def set_poses(self, qpos: NDArray, positions: NDArray, headings: NDArray) -> None:
        """Write planar poses into ``qpos`` (on the floor, upright)."""
        start = self.robot_qpos
        qpos[start] = positions[:, 0]
        qpos[start + 1] = positions[:, 1]
        qpos[start + 2] = 0.0
        if self.base == "planar":
            qpos[start + 3] = headings
            return
        qpos[start + 3] = np.cos(headings / 2)
        qpos[start + 4] = 0.0
        qpos[start + 5] = 0.0
        qpos[start + 6] = np.sin(headings / 2)


#: s: robots at rest fall asleep together, at the start of each such period (``sleep_gate``)
SLEEP_GATE_PERIOD = 0.5


def sleep_gate(
    physics_per_control: int, control_hz: float, seconds: float = SLEEP_GATE_PERIOD
) -> tuple[int, int]:
    """(period, window) in control steps: robots at rest may fall asleep only in the first
    ``window`` control steps of every ``period`` (``seconds``) and are held awake in the
    others (``Arena.keep_commanded_awake``). The window holds MuJoCo's ``mjMINAWAKE``
    physics steps at rest, after which a tree sleeps.

    Why: each physics step in which some tree falls asleep, MuJoCo computes the step's
    velocities and constraints a second time (``mj_sleep`` in ``mj_advance``). Robots
    coming to rest one by one made that one step in two at 1000 robots; gated, they fall
    asleep together, in a few steps per period. A held robot is simply awake: the gate
    only delays sleeping, so it is as exact as sleeping is.

    The hold is decided once per control step: a sleeper woken by a touch during a held
    step is not held until the next one, so with ``mjMINAWAKE`` (10) physics steps or more
    per control step it can fall asleep outside the window (a cost, not an error).
    """
    window = -(-mujoco.mjMINAWAKE // physics_per_control)
    return max(window, round(seconds * control_hz)), window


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
    if scene.physics.sleep:
        spec.option.enableflags |= mujoco.mjtEnableBit.mjENBL_SLEEP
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


def robot_spec(base: str, visual: bool, max_wheel_speed: float) -> mujoco.MjSpec:
    """The e-puck of ``models/epuck.xml``, lean for physics (no visual geoms, no casters on a
    planar base) or full for rendering (``visual``), with wheel limits set."""
    robot = mujoco.MjSpec.from_file(str(ROBOT_FILE))
    for actuator in robot.actuators:
        actuator.ctrlrange = [-max_wheel_speed, max_wheel_speed]
    for geom in list(robot.geoms):
        caster = geom.classname.name == CASTER_CLASS
        if (geom.group == VISUAL_GROUP and not visual) or (caster and base == "planar"):
            robot.delete(geom)
    return robot


def _with_robots(spec: mujoco.MjSpec, robot: mujoco.MjSpec, count: int, base: str) -> mujoco.MjSpec:
    """The world ``spec`` with ``count`` copies of ``robot`` named ``robot{i}/...`` and their
    base joints, as a new spec parsed from one MJCF document.

    Building a spec element by element is O(N^2) in MuJoCo 4.0.1: every added element
    re-hashes the whole spec (google-deepmind/mujoco#3397; the fixes are not released), and
    ``MjSpec.attach`` copies a robot element by element. 1000 attached robots took 134 s on
    the loaded machine. The robot's MJCF (``robot.to_xml()``) is therefore repeated in the
    world's MJCF, its names prefixed and its default classes and materials shared, and
    parsed once (1000 robots in about 2 s; the parser is quadratic too, with a far smaller
    constant).
    """
    world = ElementTree.fromstring(spec.to_xml())
    model = ElementTree.fromstring(robot.to_xml())
    for section in ("default", "asset"):
        target = world.find(section)
        if target is None:
            target = ElementTree.SubElement(world, section)
        target.extend(list(model.find(section)))
    body, actuators = model.find("worldbody/body"), list(model.find("actuator"))
    worldbody = world.find("worldbody")
    first_mocap = next(
        (i for i, child in enumerate(worldbody) if child.get("mocap") == "true"), len(worldbody)
    )
    robots, actuator_section = [], world.find("actuator")
    if actuator_section is None:
        actuator_section = ElementTree.SubElement(world, "actuator")
    for index in range(count):
        prefix = f"robot{index}/"
        copy = copy_element(body)
        for element in copy.iter():
            if "name" in element.attrib:
                element.set("name", prefix + element.get("name"))
        copy.set("sleep", "allowed")  # MuJoCo's default: an actuated tree never sleeps
        for position, joint in enumerate(_base_joints(prefix + "root", base)):
            copy.insert(position, joint)
        robots.append(copy)
        for actuator in actuators:
            wheel = copy_element(actuator)
            wheel.set("name", prefix + wheel.get("name"))
            wheel.set("joint", prefix + wheel.get("joint"))
            actuator_section.append(wheel)
    worldbody[first_mocap:first_mocap] = robots
    return mujoco.MjSpec.from_string(ElementTree.tostring(world, encoding="unicode"))


def _base_joints(name: str, base: str) -> list[ElementTree.Element]:
    if base == "free":
        return [ElementTree.Element("freejoint", name=name)]
    slides = [
        ElementTree.Element("joint", name=f"{name}_{axis}", type="slide", axis=vector)
        for axis, vector in (("x", "1 0 0"), ("y", "0 1 0"), ("z", "0 0 1"))
    ]
    return [*slides, ElementTree.Element("joint", name=f"{name}_yaw", type="hinge", axis="0 0 1")]


#: bytes of MuJoCo's arena whatever the world's size
ARENA_FLOOR = 64 << 20
#: bytes of arena per robot for its contacts and constraint rows (about 3 kB used at 20 to
#: 1000 robots, crowded or spread out)
ARENA_PER_ROBOT = 64 << 10


def arena_memory(bodies: int, robots: int) -> int:
    """Bytes of MuJoCo's per-step arena for a world of ``bodies`` bodies (the world body
    included) and ``robots`` robots.

    Collision detection reserves room for every possible pair of bodies, in two buffers of
    one int per pair: just under 4 b^2 bytes (36.9 MB of the 36.9 MB used at 1000 robots,
    3.66 GB at 10 000, ``data.maxuse_arena``), of which it writes only the pairs it finds,
    so that most of it is never touched. To that come each robot's contacts and constraint
    rows and a floor. MuJoCo's own estimate (1.77 GB at 1000 robots) and the earlier 100
    bytes x N^2 (40 GB at 20 000, which this 24 GB machine could not allocate) asked for
    far more; an overflow would stop the run with MuJoCo's error, not a wrong result.
    """
    return ARENA_FLOOR + 4 * bodies * bodies + ARENA_PER_ROBOT * robots


def allocate_data(model: mujoco.MjModel, source: str) -> mujoco.MjData:
    """A new ``MjData`` for ``model``; an arena the machine cannot allocate is a
    ``SimulationError`` naming ``source`` (the scene) and the size asked for."""
    with _allocating(source, model.narena, model.nbody):
        return mujoco.MjData(model)


@contextmanager
def _allocating(source: str, size: int, bodies: int) -> Iterator[None]:
    """MuJoCo's failure to allocate an arena of ``size`` bytes inside the block as a
    one-line ``SimulationError``; any other error passes as it is."""
    try:
        yield
    except ValueError as error:
        if "allocate" not in str(error):
            raise
        raise SimulationError(
            f"{source}: the physics needs {size / 1e9:.1f} GB of memory for this world "
            f"({bodies} bodies) and the machine could not allocate it"
        ) from error


def build_arena(scene: Scene, poses: NDArray, visual: bool = False) -> Arena:
    """Compile the scene's world with robots at ``poses`` (N, 3); ``visual`` keeps the robots'
    visual geoms (for rendering; the physics never needs them)."""
    base = scene.physics.base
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
    max_wheel_speed = scene.max_speed / WHEEL_RADIUS
    robot = robot_spec(base, visual, max_wheel_speed)
    # counted on the small specs: the world's ``MjSpec.bodies`` takes O(N^2) time to list
    # (1.2 s at 4000 robots); each spec lists its world body too
    bodies = len(spec.bodies) + len(poses) * (len(robot.bodies) - 1)
    spec = _with_robots(spec, robot, len(poses), base)
    robot_qpos_size = BASE_QPOS[base] + 2  # base joints, then the two wheels
    spawn = np.zeros(len(poses) * robot_qpos_size)
    spec.add_key(name="spawn", qpos=spawn)
    spec.memory = arena_memory(bodies, len(poses))
    with _allocating(scene.source, spec.memory, bodies):
        model = spec.compile()  # which allocates an arena too
    # set again, exact: the MJCF text the world was parsed from keeps 6 digits
    model.actuator_ctrlrange[:] = [-max_wheel_speed, max_wheel_speed]
    count = len(poses)

    def ids(kind: mujoco.mjtObj, names: list[str]) -> NDArray[np.int64]:
        return np.array([mujoco.mj_name2id(model, kind, name) for name in names], dtype=np.int64)

    first_joint = "root_x" if base == "planar" else "root"
    joints = ids(mujoco.mjtObj.mjOBJ_JOINT, [f"robot{i}/{first_joint}" for i in range(count)])
    obstacle_bodies = ids(
        mujoco.mjtObj.mjOBJ_BODY, [f"obstacle{i}" for i in range(len(scene.obstacles))]
    )
    target_bodies = ids(mujoco.mjtObj.mjOBJ_BODY, [f"target{i}" for i in range(len(scene.targets))])
    arena = Arena(
        model=model,
        spec=spec,
        base=base,
        robot_qpos=model.jnt_qposadr[joints].astype(np.int64),
        robot_qvel=model.jnt_dofadr[joints].astype(np.int64),
        robot_trees=model.body_treeid[model.jnt_bodyid[joints]].astype(np.int64),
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
        spawn_key=0,
    )
    qpos = model.key_qpos[0]
    arena.set_poses(qpos, np.asarray(poses)[:, :2], np.asarray(poses)[:, 2])
    spec.keys[0].qpos = qpos.copy()
    return arena
