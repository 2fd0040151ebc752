"""The simulator: it adapts the pure controllers to MuJoCo (dm_control-style runner).

Each control step it fills ``Sensing`` from the physics, asks the controller for wheel
speeds, writes them to the actuators and steps the physics a whole number of times. The
upper layer runs every ``control/upper`` control steps. Observers receive a ``Sample`` at
the log rate and never touch the physics.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from ehgrn.errors import SimulationError
from ehgrn.geometry import pairwise_distances
from ehgrn.interrupts import raised_by_signal
from ehgrn.lower.controller import ControllerSettings, Sensing, SwarmController
from ehgrn.lower.grn import LowerLayerOptions
from ehgrn.samples import Sample
from ehgrn.scene import PROFILES, Scene
from ehgrn.sim.arena import (
    AXLE_LENGTH,
    BODY_RADIUS,
    WHEEL_RADIUS,
    Arena,
    allocate_data,
    build_arena,
    sleep_gate,
    spawn_poses,
)
from ehgrn.sim.radio import Radio, latency_rounds
from ehgrn.sim.sensors import Estimate, Sensors
from ehgrn.sim.simulation_kernels import closest_approach, physics_checks, robot_contacts
from ehgrn.sim.swarm_index import SwarmIndex
from ehgrn.sim.targets import TargetMotion
from ehgrn.upper.genome import Genome, resolve_genome
from ehgrn.upper.options import UpperLayerOptions

#: MuJoCo's warnings that mean the state was garbage (it resets the state and goes on).
_INSTABILITY_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQPOS,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADCTRL,
)
_INSTABILITY_INDICES = np.array([int(kind) for kind in _INSTABILITY_WARNINGS])


class Observer(Protocol):
    """Watches a run: ``start`` once, ``sample`` at the log rate, ``finish`` always."""

    def start(self, simulation: Simulation) -> None: ...

    def sample(self, sample: Sample) -> None: ...

    def finish(self, simulation: Simulation) -> None: ...


#: Blow-up rule: a robot faster than this many times max(speed cap, fastest obstacle).
SPEED_LIMIT_FACTOR = 3.0
#: Blow-up rule: robots overlapping by more than this fraction of the body radius.
PENETRATION_LIMIT = 0.5


def _path_speed(trajectory) -> float:
    """Fastest speed (m/s) along a piecewise-linear path (0 for a point that holds still)."""
    if len(trajectory.times) < 2:
        return 0.0
    steps = np.hypot(*np.diff(trajectory.points, axis=0).T) / np.diff(trajectory.times)
    return float(steps.max())


#: Samples keep 10 micrometres (and 1e-5 rad, m/s): far below what the physics resolves.
SAMPLE_DECIMALS = 5


def _quantise(values: NDArray) -> NDArray:
    return np.round(values, SAMPLE_DECIMALS)


@dataclass
class RunSummary:
    wall_time: float  # s, the simulation loop alone
    sim_time: float  # s


class Simulation:
    """One scene on MuJoCo physics, driven by the EH-GRN controllers."""

    def __init__(
        self,
        scene: Scene,
        genome: Genome | None = None,
        upper_options: UpperLayerOptions | None = None,
        lower_options: LowerLayerOptions | None = None,
        observers: Sequence[Observer] = (),
        arena: Arena | None = None,
    ) -> None:
        """``arena``: a world already compiled for this scene under another seed (a sweep
        reuses one across seeds); robots enter it only through its spawn keyframe, which is
        rewritten here with this seed's start poses, so the run is the same as on a new one."""
        self.scene = scene
        self.genome = genome or resolve_genome(scene.params, scene.source)
        self.rng = np.random.default_rng(scene.seed)
        self.start_poses = spawn_poses(scene, self.rng)
        if arena is None:
            arena = build_arena(scene, self.start_poses)
        else:
            arena.set_poses(
                arena.model.key_qpos[arena.spawn_key],
                self.start_poses[:, :2],
                self.start_poses[:, 2],
            )
        self.arena: Arena = arena
        self.model = self.arena.model
        self.data = allocate_data(self.model, scene.source)
        self._warning_counts = self.data.warning.number  # a view into the data, read each step
        rates = scene.rates
        self.physics_per_control = rates.steps("control", "physics")
        self.controls_per_upper = rates.steps("upper", "control")
        self.controls_per_log = max(1, rates.steps("log", "physics") // self.physics_per_control)
        self.control_period = 1.0 / rates.control
        #: (period, window) in control steps (``arena.sleep_gate``); a tool may set another
        self.sleep_gate = sleep_gate(self.physics_per_control, rates.control)
        self.controller = SwarmController(
            scene.robot_count,
            self.genome,
            ControllerSettings(
                max_speed=scene.max_speed,
                neighbourhood_radius=scene.neighbourhood_radius,
                control_period=self.control_period,
                axle_length=AXLE_LENGTH,
                wheel_radius=WHEEL_RADIUS,
                obstacles_in_upper_layer=scene.obstacles_in_upper_layer,
                safety=scene.safety,
                body_radius=BODY_RADIUS,
                slot_rule=scene.slot_rule,
                comm_range=scene.comm_range,
                sensing_noise=scene.noise.sensing,
                radio_latency=scene.noise.latency,
                speed_margin=PROFILES[scene.profile].speed_margin,
            ),
            scene.requirement,
            upper_options,
            lower_options,
            target_count=len(scene.targets),
            obstacle_count=len(scene.obstacles),
        )
        self.targets = TargetMotion(scene)
        self.observers = list(observers)
        self.active = np.ones(scene.robot_count, dtype=bool)
        self._static_mocap = self.targets.static and all(
            len(o.trajectory.times) == 1 for o in scene.obstacles
        )
        self._failure_times = [(f.time, np.array(f.robots)) for f in scene.failures]
        self._shell_to_robot = np.full(self.model.ngeom, -1, dtype=np.int64)
        self._shell_to_robot[self.arena.robot_shell_geoms] = np.arange(scene.robot_count)
        self._obstacle_of_geom = np.full(self.model.ngeom, -1, dtype=np.int64)
        self._obstacle_of_geom[self.arena.obstacle_geoms] = np.arange(len(scene.obstacles))
        self._obstacle_speed = max(
            (_path_speed(o.trajectory) for o in scene.obstacles),
            default=0.0,
        )
        self._obstacle_radii = scene.obstacle_radii  # and the reach of sensing, per step
        self._target_reach = np.full(len(scene.targets), scene.sensing_range)
        self._obstacle_reach = scene.sensing_range + self._obstacle_radii
        self._render: tuple[mujoco.MjModel, mujoco.MjData] | None = None
        self._obstacles_at: dict[float, NDArray] = {}  # the last two instants asked for
        self.reset()

    # State -------------------------------------------------------------------------------
    def reset(self) -> None:
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.arena.spawn_key)
        self.controller.reset(np.random.default_rng(self.scene.seed))
        self._reset_realism()
        self.active[:] = True
        self._move_mocap(0.0)
        mujoco.mj_forward(self.model, self.data)
        self._contacts_now: set[tuple[int, int]] = set()
        self._obstacle_contacts_now: set[tuple[int, int]] = set()
        self._swarm_index = SwarmIndex()  # the KD-tree of the control step (swarm_index.py)
        self._reset_window()

    def _reset_window(self) -> None:
        self._new_contacts = 0
        self._new_obstacle_contacts = 0
        self._window_max_speed = 0.0
        self._window_clearance = np.inf
        self._fresh_pattern = False

    def _reset_realism(self) -> None:
        """Sensors, radio and targets start afresh, each from its own stream of the seed."""
        scene = self.scene
        noise_rng, radio_rng = (np.random.default_rng([scene.seed, stream]) for stream in (1, 2))
        self.sensors = Sensors(
            scene.noise, scene.sensing_range, scene.neighbourhood_radius, noise_rng
        )
        self.radio = Radio(
            scene.comm_range,
            scene.noise.packet_loss,
            latency_rounds(scene.noise.latency, self.control_period),
            radio_rng,
        )
        self.targets.reset()
        self.estimate: Estimate | None = None
        self._generations_seen = 0

    def target_positions(self) -> NDArray:
        """The targets' true positions now (T, 2, m): paths, or fleeing."""
        return self.targets.positions

    @property
    def time(self) -> float:
        return float(self.data.time)

    def poses(self) -> tuple[NDArray, NDArray]:
        """Planar positions (N, 2, m) and headings (N,, rad) read from the base joints."""
        return self.arena.poses(self.data.qpos)

    def planar_speeds(self) -> NDArray:
        velocity = self.arena.planar_velocities(self.data.qvel)
        return np.hypot(velocity[:, 0], velocity[:, 1])

    def render_view(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        """The full (visual) model of this world and its data, posed as the physics is now.

        Rendering never reads the lean physics model: the visual model is built once from
        the same spec path, and each call copies the joints and mocap poses into it.
        """
        if self._render is None:
            arena = build_arena(self.scene, self.start_poses, visual=True)
            self._render = (arena.model, allocate_data(arena.model, self.scene.source))
        model, data = self._render
        data.qpos[:] = self.data.qpos
        data.mocap_pos[:] = self.data.mocap_pos
        data.mocap_quat[:] = self.data.mocap_quat
        mujoco.mj_kinematics(model, data)
        mujoco.mj_camlight(model, data)
        return model, data

    def _obstacle_positions(self, at: float) -> NDArray:
        """The obstacles' positions (O, 2, m) at ``at`` (s), computed once per instant (a
        control step asks for its start and its middle, then its start again)."""
        if at not in self._obstacles_at:
            if len(self._obstacles_at) > 1:
                del self._obstacles_at[next(iter(self._obstacles_at))]
            self._obstacles_at[at] = self.scene.obstacle_positions(at)
        return self._obstacles_at[at]

    def _move_mocap(self, at: float) -> None:
        if self._static_mocap and at > 0:
            return
        if len(self.arena.target_mocap) and not (self.targets.static and at > 0):
            self.data.mocap_pos[self.arena.target_mocap, :2] = self.targets.positions
        if len(self.arena.obstacle_mocap):
            self.data.mocap_pos[self.arena.obstacle_mocap, :2] = self._obstacle_positions(at)

    def sense(self, round_index: int = 0) -> Sensing:
        """Turn the truth into what the robots perceive: their pose estimates, their noisy
        detections and the messages due this round."""
        positions, headings = self.poses()
        return self._sense(round_index, positions, headings, cKDTree(positions))

    def _sense(
        self,
        round_index: int,
        positions: NDArray,
        headings: NDArray,
        tree: cKDTree | SwarmIndex,
    ) -> Sensing:
        """``sense`` on the true poses now and a KD-tree over all robots' positions (the
        control step shares it with the radio)."""
        now, active = self.time, self.active
        estimate = self.sensors.own_pose(positions, headings)
        self.estimate = estimate
        targets = self.target_positions()
        obstacles = self._obstacle_positions(now)
        radii = self._obstacle_radii
        seen_targets, seen_obstacles = self.sensors.detect_groups(
            tree,
            positions,
            headings,
            estimate,
            [(targets, self._target_reach), (obstacles, self._obstacle_reach)],
            active,
        )
        return Sensing(
            time=now,
            positions=estimate.positions,
            headings=estimate.headings,
            active=active.copy(),
            targets=seen_targets,
            obstacles=seen_obstacles,
            obstacle_radii=radii,
            neighbours=self.sensors.neighbours(tree, positions, headings, estimate, active),
            inbox=self.radio.receive(round_index),
        )

    # Loop --------------------------------------------------------------------------------
    def _apply_failures(self) -> None:
        for at, robots in self._failure_times:
            if at <= self.time + 1e-9:
                self.active[robots] = False

    def control_step(self, index: int) -> None:
        self._apply_failures()
        positions, headings = self.poses()  # the truth until the physics steps
        tree = self._swarm_index.update(positions)
        sensing = self._sense(index, positions, headings, tree)
        if index % self.controls_per_upper == 0:
            self.controller.update_patterns(sensing)
            self._fresh_pattern = True
        left, right = self.controller.control_step(sensing)
        if self.controller.generations != self._generations_seen:  # a new leader's first
            self._generations_seen = self.controller.generations
            self._fresh_pattern = True
        self.radio.broadcast(
            index, positions, self.active, self.controller.outbox(), all_robots=tree
        )
        ctrl = self.data.ctrl
        ctrl[self.arena.left_actuators] = left
        ctrl[self.arena.right_actuators] = right
        self.targets.step(
            self.time + self.control_period / 2, self.control_period, positions, self.active
        )
        self._move_mocap(self.time + self.control_period / 2)
        self._step_physics(index)
        self._check_physics()
        if self.observers:  # only a sample reads the window
            self._observe_window()

    def may_fall_asleep(self, index: int) -> bool:
        """Whether robots at rest may start falling asleep in control step ``index``
        (``arena.sleep_gate``; always, when sleeping is off: nothing sleeps then)."""
        period, window = self.sleep_gate
        return not self.scene.physics.sleep or index % period < window

    def keep_awake(self, data: mujoco.MjData, index: int) -> None:
        """Before the physics of control step ``index`` on ``data`` (its ``ctrl`` set): keep
        the robots commanded to move awake, and outside the sleep gate's window the others
        too (``Arena.keep_commanded_awake``). The loop calls it, and so does a bare replay
        of its commands, to give the same physics."""
        self.arena.keep_commanded_awake(data, hold_resting=not self.may_fall_asleep(index))

    def _step_physics(self, index: int) -> None:
        """Step the physics over control period ``index``. While a robot could reach an
        obstacle within it, step one physics step at a time and count robot-obstacle
        contacts after each; otherwise no contact is possible and one call does all the
        steps. Robots are kept awake first (``keep_awake``)."""
        self.keep_awake(self.data, index)
        if not len(self.arena.obstacle_geoms) or not self._obstacle_within_reach():
            mujoco.mj_step(self.model, self.data, self.physics_per_control)
            self._obstacle_contacts_now = set()
            return
        for _ in range(self.physics_per_control):
            mujoco.mj_step(self.model, self.data)
            self._observe_obstacle_contacts()

    def _obstacle_within_reach(self) -> bool:
        """Whether some robot and obstacle could touch within the coming control period: the
        gap closes at most at the obstacle's top speed plus twice the faster of the robots'
        cap and their present speed (a shoved robot), with 2 cm to spare."""
        positions, _ = self.poses()
        gap, fastest = closest_approach(
            positions,
            self._obstacle_positions(self.time),
            self._obstacle_radii,
            BODY_RADIUS,
            self.arena.planar_velocities(self.data.qvel),
        )
        robot_speed = max(self.scene.max_speed, fastest)
        reach = self.control_period * (self._obstacle_speed + 2 * robot_speed) + 0.02
        return bool(gap <= reach)

    def _observe_obstacle_contacts(self) -> None:
        contacts = self.data.contact[: self.data.ncon]
        robot = np.maximum(
            self._shell_to_robot[contacts.geom1], self._shell_to_robot[contacts.geom2]
        )
        obstacle = np.maximum(
            self._obstacle_of_geom[contacts.geom1], self._obstacle_of_geom[contacts.geom2]
        )
        touching = (robot >= 0) & (obstacle >= 0) & (contacts.dist <= 0)
        pairs = set(zip(robot[touching].tolist(), obstacle[touching].tolist(), strict=True))
        self._new_obstacle_contacts += len(pairs - self._obstacle_contacts_now)
        self._obstacle_contacts_now = pairs

    def _check_physics(self) -> None:
        """Stop a run whose physics went wrong rather than log a silent wrong result.

        Diverged: a NaN, a MuJoCo instability warning, a robot faster than
        ``SPEED_LIMIT_FACTOR`` x the larger of the speed cap and the fastest obstacle (which
        may shove it), or two robots inside each other (a contact deeper than
        ``PENETRATION_LIMIT`` x the body radius).
        """
        problem = None
        contacts = self.data.contact  # the ncon contacts of the last step
        bad, speed, *robots, depth = physics_checks(
            self._warning_counts,
            _INSTABILITY_INDICES,
            self.data.qpos,
            self.arena.planar_velocities(self.data.qvel),
            contacts.geom1,
            contacts.geom2,
            contacts.dist,
            self._shell_to_robot,
        )
        if bad:
            problem = "NaN or MuJoCo instability warning"
        else:
            if not hasattr(self, "_speed_limit"):
                fastest = max(
                    [_path_speed(o.trajectory) for o in self.scene.obstacles], default=0.0
                )
                self._speed_limit = SPEED_LIMIT_FACTOR * max(self.scene.max_speed, fastest)
            self._fastest = speed  # both kept for _observe_window, after the same step
            self._robot_contacts_now = tuple(robots)
            if speed > self._speed_limit:
                problem = f"a robot at {speed:.3g} m/s, past {self._speed_limit:.3g} m/s"
            elif depth > PENETRATION_LIMIT * BODY_RADIUS:
                problem = f"two robots {1000 * depth:.1f} mm inside each other"
        if problem:
            raise SimulationError(
                f"{self.scene.source}: physics diverged at t = {self.time:.3f} s "
                f"({problem}); the log, if any, is finished as far as it got"
            )

    def _robot_contacts(self) -> tuple[NDArray, NDArray, NDArray]:
        """The robot-robot contacts now: the two robots of each and its distance (m,
        negative: overlap)."""
        contacts = self.data.contact  # the ncon contacts of the last step
        first, second, distance, _ = robot_contacts(
            contacts.geom1, contacts.geom2, contacts.dist, self._shell_to_robot
        )
        return first, second, distance

    def _observe_window(self) -> None:
        """What a sample instant could miss, kept since the last sample: new robot contacts,
        the fastest robot, the closest approach to an obstacle."""
        self._window_max_speed = max(self._window_max_speed, self._fastest)
        first, second, dist = self._robot_contacts_now
        touching = dist <= 0
        low = np.minimum(first[touching], second[touching]).tolist()
        high = np.maximum(first[touching], second[touching]).tolist()
        pairs = set(zip(low, high, strict=True))
        asleep = self.data.tree_asleep[self.arena.robot_trees] >= 0
        # MuJoCo skips the contact of two robots asleep against each other: the same touch
        pairs |= {pair for pair in self._contacts_now if asleep[pair[0]] and asleep[pair[1]]}
        self._new_contacts += len(pairs - self._contacts_now)
        self._contacts_now = pairs
        if len(self.arena.obstacle_geoms):
            positions, _ = self.poses()
            obstacles = self._obstacle_positions(self.time)
            clearance = (
                pairwise_distances(positions, obstacles)
                - self.scene.obstacle_radii[None]
                - BODY_RADIUS
            )
            self._window_clearance = min(self._window_clearance, float(clearance.min()))

    def make_sample(self) -> Sample:
        """The observed state, quantised to ``SAMPLE_DECIMALS`` so that a log holds exactly
        what the run's own metrics saw."""
        positions, headings = self.poses()
        pattern = self.controller.leading_pattern
        held = self.controller.held_patterns()
        clearance = self._window_clearance
        sample = Sample(
            time=round(self.time, 9),
            positions=_quantise(positions),
            headings=_quantise(headings),
            speeds=_quantise(self.planar_speeds()),
            steering_to=_quantise(self.controller.steering_to),
            internal_state=_quantise(self.controller.internal_state),
            organising=self.controller.organising.copy(),
            has_pattern=self.controller.pattern_of >= 0,
            active=self.active.copy(),
            target_positions=_quantise(self.target_positions()),
            obstacle_positions=_quantise(self._obstacle_positions(self.time)),
            obstacle_radii=self.scene.obstacle_radii,
            pattern_count=len(held),
            pattern=pattern if self._fresh_pattern else None,
            curves=held if self._fresh_pattern else None,
            new_robot_contacts=self._new_contacts,
            new_obstacle_contacts=self._new_obstacle_contacts,
            max_speed_since_last=round(self._window_max_speed, SAMPLE_DECIMALS),
            min_clearance_since_last=(
                round(clearance, SAMPLE_DECIMALS) if np.isfinite(clearance) else None
            ),
            estimated_positions=(
                _quantise(self.estimate.positions) if self.estimate is not None else None
            ),
            estimated_headings=(
                _quantise(self.estimate.headings) if self.estimate is not None else None
            ),
            radio=self.radio.statistics.as_dict(),
        )
        self._reset_window()
        return sample

    def run(self, progress: bool = False) -> RunSummary:
        """Simulate the whole scene. Observers always get ``finish``, even on errors."""
        controls = int(round(self.scene.duration * self.scene.rates.control))
        bar = _progress(controls, self.scene.name) if progress else None
        for observer in self.observers:
            observer.start(self)
        started = time.perf_counter()
        try:
            self._publish()
            for index in range(controls):
                self.control_step(index)
                if (index + 1) % self.controls_per_log == 0:
                    self._publish()
                if bar is not None:
                    bar.update(1)
        except SystemError as error:
            # Ctrl-C, SIGTERM or a sweep's deadline landing inside a compiled kernel: raise
            # the signal's own exception, not numba's SystemError around it
            signalled = raised_by_signal(error)
            if signalled is not None:
                raise signalled from None
            raise
        finally:
            wall = time.perf_counter() - started
            self.wall_time = wall
            if bar is not None:
                bar.close()
            for observer in self.observers:
                observer.finish(self)
        return RunSummary(wall_time=wall, sim_time=self.time)

    def _publish(self) -> None:
        if not self.observers:
            self._reset_window()
            return
        sample = self.make_sample()
        for observer in self.observers:
            observer.sample(sample)


def _progress(total: int, name: str):
    from tqdm import tqdm

    return tqdm(total=total, desc=name, unit="step", leave=False, dynamic_ncols=True)
