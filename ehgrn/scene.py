"""Scene files (``scenes/*.toml``, contract section 1): parsing and validation in one place.

Every problem is an ``InputError`` that names the file, the field and what is wrong, raised
before anything runs.
"""

from __future__ import annotations

import math
import tomllib
from bisect import bisect_right
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ehgrn.errors import InputError, check_nesting, read_input
from ehgrn.upper.grid import check_grid
from ehgrn.upper.options import PatternRequirement, option


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A point that holds still (one row) or follows a piecewise-linear path of [t, x, y]."""

    times: NDArray  # (K,), s, increasing
    points: NDArray  # (K, 2), m

    def at(self, time: float) -> NDArray:
        """Position (m) at ``time`` (s); the ends hold before the first and after the last time.
        On a path, an array of times gives the positions per axis, (2, K)."""
        if len(self.times) == 1:
            return self.points[0]
        return np.array([np.interp(time, self.times, self.points[:, axis]) for axis in (0, 1)])

    def coordinates_at(self, time: float) -> tuple[float, float]:
        """``at`` for one time (s) as two floats: ``np.interp`` per axis, bit for bit (its
        formula and its cases), without arrays (the simulation asks every control step)."""
        times, points = self._vertices
        time = float(time)
        if time >= times[-1]:
            return points[-1]
        if time <= times[0]:
            return points[0]
        index = bisect_right(times, time) - 1
        if times[index] == time:
            return points[index]
        before, after = points[index], points[index + 1]
        return (
            _interpolated(time, times[index], times[index + 1], before[0], after[0]),
            _interpolated(time, times[index], times[index + 1], before[1], after[1]),
        )

    @cached_property
    def _vertices(self) -> tuple[list[float], list[tuple[float, float]]]:
        points = np.asarray(self.points, dtype=float).tolist()
        return np.asarray(self.times, dtype=float).tolist(), [tuple(point) for point in points]


def _interpolated(time: float, start: float, end: float, first: float, last: float) -> float:
    """numpy's interpolation between two vertices (its NaN fallbacks included)."""
    slope = (last - first) / (end - start)
    value = slope * (time - start) + first
    if math.isnan(value):
        value = slope * (time - end) + last
        if math.isnan(value) and first == last:
            value = first
    return value


@dataclass(frozen=True)
class Obstacle:
    trajectory: Trajectory
    radius: float  # m


# Realism (issue 10): noise, the robot profile, fleeing targets ----------------------------
@dataclass(frozen=True)
class Noise:
    """``[noise]``: what separates a robot's estimates from the truth (all 0: ideal robots)."""

    localisation: float = 0.0  # m, std per axis of a robot's own position estimate
    heading: float = 0.0  # rad, std of its heading estimate
    sensing: float = 0.0  # m, std per axis of each sensed target, obstacle and neighbour
    packet_loss: float = 0.0  # probability in [0, 1) that one radio message is lost
    latency: float = 0.0  # s, radio delay, rounded to whole control periods


@dataclass(frozen=True)
class Profile:
    """``[swarm] profile``: a robot's limits and its sensors' default noise."""

    max_speed: float  # m/s
    sensing_range: float  # m
    comm_range: float  # m
    noise: Noise
    #: wheel rims are commanded to at most (1 - margin) x the cap (docs/model.md, realism)
    speed_margin: float = 0.04


#: "paper": the paper's idealised robots. "epuck": a real e-puck (values sourced in
#: models/README.md): 6.28 rad/s on 20.5 mm wheels, the range-and-bearing board's reach and
#: noise for sensing and radio.
PROFILES = {
    "paper": Profile(max_speed=0.8, sensing_range=10.0, comm_range=5.0, noise=Noise()),
    "epuck": Profile(
        max_speed=0.129,
        sensing_range=0.8,
        comm_range=0.8,
        noise=Noise(localisation=0.01, heading=0.02, sensing=0.02, packet_loss=0.1, latency=0.05),
        speed_margin=0.2,
    ),
}


@dataclass(frozen=True)
class Evade:
    """``evade = { speed, range }``: the target flees the robots within ``range`` (m) at up to
    ``speed`` (m/s) and ignores its path from then on."""

    speed: float
    range: float


# --------------------------------------------------------------------------------------------
@dataclass(frozen=True)
class Failure:
    """Robots that stop at ``time`` (s) and stay where they are, as obstacles to the rest."""

    time: float
    robots: tuple[int, ...]


def whole_ratio(fast: float, slow: float) -> int | None:
    """How many times ``slow`` (Hz) goes into ``fast`` (Hz), or ``None`` if not a whole number."""
    ratio = fast / slow
    return int(round(ratio)) if ratio >= 1 and abs(ratio - round(ratio)) <= 1e-9 else None


@dataclass(frozen=True)
class Rates:
    """Loop rates (Hz): physics > control > upper layer, each a whole multiple of the next."""

    physics: float = 80.0
    control: float = 20.0
    upper: float = 2.0
    log: float = 10.0

    #: (slower, faster, scene key) of every pair that must divide a whole number of times.
    PAIRS = (
        ("control", "physics", "control_hz"),
        ("upper", "control", "upper_hz"),
        ("log", "physics", "log_hz"),
    )

    def steps(self, slow: str, fast: str) -> int:
        """Steps of the ``fast`` loop per step of the ``slow`` one (dm_control's check)."""
        count = whole_ratio(getattr(self, fast), getattr(self, slow))
        if count is None:
            raise ValueError(
                f"{slow} rate {getattr(self, slow):g} Hz does not divide "
                f"{fast} rate {getattr(self, fast):g} Hz"
            )
        return count


@dataclass(frozen=True)
class View:
    """``[view]``: a fixed snapshot frame. Unset, snapshots frame the targets and the swarm
    (``observers/framing.py``)."""

    center: tuple[float, float] | None = None  # m, the middle of the picture
    width: float | None = None  # m, the picture's horizontal extent


#: Robot base joint models (docs/model.md, "Base and rate").
BASES = ("planar", "free")


@dataclass(frozen=True)
class Physics:
    """How the robots are modelled in MuJoCo (``[physics]``; evidence in models/README.md)."""

    base: str = option(
        "planar",
        'robot base joints: "planar" (slide x, y, z and a yaw hinge, no casters) or "free" '
        "(a free joint on two wheels and two frictionless casters)",
    )
    sleep: bool = option(
        True,
        "let a robot at rest whose wheels are commanded to stop sleep (MuJoCo's sleeping "
        "islands); a wheel command or a touch by a robot or an obstacle wakes it",
    )


#: r_n of Eqs. 15-16 (m), chosen by measurement (docs/model.md).
NEIGHBOURHOOD_RADIUS = 0.4


@dataclass(frozen=True)
class Scene:
    name: str
    duration: float  # s
    seed: int
    robot_count: int
    spawn_center: NDArray | None  # m
    spawn_radius: float  # m
    positions: NDArray | None  # (N, 3): x, y (m), heading (rad)
    sensing_range: float  # m
    comm_range: float  # m
    max_speed: float  # m/s
    targets: tuple[Trajectory, ...]
    obstacles: tuple[Obstacle, ...]
    requirement: PatternRequirement
    obstacles_in_upper_layer: bool
    params: str
    rates: Rates = field(default_factory=Rates)
    failures: tuple[Failure, ...] = ()
    neighbourhood_radius: float = NEIGHBOURHOOD_RADIUS  # m, r_n of Eqs. 15-16
    noise: Noise = field(default_factory=Noise)
    profile: str = "paper"
    slot_rule: str = "claims"  # "claims" (decentralised), "assignment" (central), "nearest"
    evade: tuple[Evade | None, ...] = ()  # per target; empty or None: it never flees
    physics: Physics = field(default_factory=Physics)
    safety: bool = True  # the obstacle safety layer under the lower layer (lower/safety.py)
    source: str = "<scene>"
    text: str = ""
    view: View = field(default_factory=View)

    def target_positions(self, time: float) -> NDArray:
        """Target positions (T, 2, m) at ``time`` (s); the array is shared while all stand still."""
        return _positions(self.targets, time)

    def obstacle_positions(self, time: float) -> NDArray:
        """Obstacle positions (O, 2, m) at ``time`` (s)."""
        return _positions(tuple(obstacle.trajectory for obstacle in self.obstacles), time)

    @property
    def obstacle_radii(self) -> NDArray:
        return np.array([obstacle.radius for obstacle in self.obstacles], dtype=float)


@lru_cache(maxsize=64)
def _static_positions(trajectories: tuple[Trajectory, ...]) -> NDArray:
    positions = np.array([t.points[0] for t in trajectories], dtype=float).reshape(-1, 2)
    positions.flags.writeable = False
    return positions


def _positions(trajectories: tuple[Trajectory, ...], time: float) -> NDArray:
    if all(len(t.times) == 1 for t in trajectories):
        return _static_positions(trajectories)
    return np.array([t.coordinates_at(time) for t in trajectories], dtype=float).reshape(-1, 2)


class _Fields:
    """Reads one TOML table, tracking which keys were used so that unknown keys are refused."""

    def __init__(self, table: object, source: str, prefix: str) -> None:
        if not isinstance(table, dict):
            raise InputError(source, prefix or "scene", "must be a table")
        self.table, self.source, self.prefix, self.used = table, source, prefix, set()

    def name(self, key: str) -> str:
        return f"{self.prefix}.{key}" if self.prefix else key

    def fail(self, key: str, problem: str) -> InputError:
        return InputError(self.source, self.name(key), problem)

    def has(self, key: str) -> bool:
        return key in self.table

    def raw(self, key: str, default: object = None, required: bool = False) -> object:
        self.used.add(key)
        if key not in self.table:
            if required:
                raise self.fail(key, "is required")
            return default
        return self.table[key]

    def number(
        self,
        key: str,
        default: float | None = None,
        required: bool = False,
        positive: bool = False,
        non_negative: bool = False,
    ) -> float:
        value = self.raw(key, default, required)
        return _number(value, self, key, positive=positive, non_negative=non_negative)

    def integer(
        self,
        key: str,
        default: int | None = None,
        required: bool = False,
        minimum: int | None = None,
    ) -> int:
        value = self.raw(key, default, required)
        if isinstance(value, bool) or not isinstance(value, int):
            raise self.fail(key, f"must be an integer, got {value!r}")
        if minimum is not None and value < minimum:
            raise self.fail(key, f"must be >= {minimum}, got {value}")
        return value

    def string(self, key: str, default: str | None = None, required: bool = False) -> str:
        value = self.raw(key, default, required)
        if not isinstance(value, str) or not value:
            raise self.fail(key, f"must be a non-empty string, got {value!r}")
        return value

    def boolean(self, key: str, default: bool) -> bool:
        value = self.raw(key, default)
        if not isinstance(value, bool):
            raise self.fail(key, f"must be true or false, got {value!r}")
        return value

    def rows(self, key: str, width: int, required: bool = False, minimum_rows: int = 1):
        value = self.raw(key, None, required)
        if value is None:
            return None
        if not isinstance(value, list) or len(value) < minimum_rows:
            raise self.fail(
                key, f"must be a list of at least {minimum_rows} rows of {width} numbers"
            )
        rows = []
        for index, row in enumerate(value):
            if not isinstance(row, list) or len(row) != width:
                raise InputError(
                    self.source,
                    f"{self.name(key)}[{index}]",
                    f"must be a list of {width} numbers, got {row!r}",
                )
            rows.append([_number(item, self, f"{key}[{index}]") for item in row])
        return np.array(rows, dtype=float)

    def finish(self) -> None:
        unknown = sorted(set(self.table) - self.used)
        if unknown:
            raise self.fail(unknown[0], "is not a known key")


def _number(
    value: object, fields: _Fields, key: str, positive: bool = False, non_negative: bool = False
) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise fields.fail(key, f"must be a number, got {value!r}")
    if not math.isfinite(value):
        raise fields.fail(key, f"must be finite, got {value!r}")
    if positive and value <= 0:
        raise fields.fail(key, f"must be > 0, got {value}")
    if non_negative and value < 0:
        raise fields.fail(key, f"must be >= 0, got {value}")
    return float(value)


def _pair(fields: _Fields, key: str) -> NDArray:
    """A required [x, y] (m)."""
    value = fields.raw(key, required=True)
    if not isinstance(value, list) or len(value) != 2:
        raise fields.fail(key, f"must be [x, y], got {value!r}")
    return np.array([_number(item, fields, key) for item in value])


def _trajectory(fields: _Fields) -> Trajectory:
    if fields.has("position") == fields.has("path"):
        raise fields.fail(
            "position", "give exactly one of position = [x, y] or path = [[t, x, y], ...]"
        )
    if fields.has("position"):
        return Trajectory(np.zeros(1), _pair(fields, "position").reshape(1, 2))
    path = fields.rows("path", 3)
    if np.any(np.diff(path[:, 0]) <= 0):
        raise fields.fail("path", "times must be strictly increasing")
    return Trajectory(path[:, 0], path[:, 1:])


def _table_list(root: _Fields, key: str, minimum: int) -> list:
    value = root.raw(key, [])
    if not isinstance(value, list) or len(value) < minimum:
        raise root.fail(key, f"needs at least {minimum} [[{key}]] table(s)")
    return value


def parse_scene(text: str, source: str = "<scene>") -> Scene:
    """Validate a scene's TOML text; ``source`` names it in errors."""
    check_nesting(text, source, "toml")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise InputError(source, "toml", f"is not valid TOML ({error})") from None
    except RecursionError:
        raise InputError(source, "toml", "nests too deeply to parse") from None
    root = _Fields(data, source, "")
    name = root.string("name", required=True)
    duration = root.number("duration", required=True, positive=True)
    seed = root.integer("seed", 0, minimum=0)

    swarm = _Fields(root.raw("swarm", required=True), source, "swarm")
    count = swarm.integer("count", required=True, minimum=1)
    positions = swarm.rows("positions", 3)
    spawn_center, spawn_radius = None, 0.0
    if swarm.has("spawn"):
        if positions is not None:
            raise swarm.fail("spawn", "give spawn or positions, not both")
        spawn = _Fields(swarm.raw("spawn"), source, "swarm.spawn")
        spawn_center = _pair(spawn, "center")
        spawn_radius = spawn.number("radius", required=True, positive=True)
        spawn.finish()
    elif positions is None:
        raise swarm.fail("spawn", "is required (or give positions)")
    if positions is not None and len(positions) != count:
        raise swarm.fail("positions", f"has {len(positions)} rows but count is {count}")
    profile_name = swarm.string("profile", "paper")
    if profile_name not in PROFILES:
        raise swarm.fail("profile", f"must be one of {sorted(PROFILES)}, got {profile_name!r}")
    profile = PROFILES[profile_name]
    sensing_range = swarm.number("sensing_range", profile.sensing_range, positive=True)
    comm_range = swarm.number("comm_range", profile.comm_range, positive=True)
    max_speed = swarm.number("max_speed", profile.max_speed, positive=True)
    slot_rule = swarm.string("slot_rule", Scene.slot_rule)
    if slot_rule not in ("claims", "assignment", "nearest"):
        raise swarm.fail("slot_rule", f"must be claims, assignment or nearest, got {slot_rule!r}")
    neighbourhood_radius = swarm.number("neighbourhood_radius", NEIGHBOURHOOD_RADIUS, positive=True)
    safety = swarm.boolean("safety", Scene.safety)
    swarm.finish()

    targets, evade = [], []
    for index, table in enumerate(_table_list(root, "targets", 1)):
        fields = _Fields(table, source, f"targets[{index}]")
        evade.append(_evade(fields, source, f"targets[{index}].evade"))
        targets.append(_trajectory(fields))
        fields.finish()
    noise = _noise(root, source, profile.noise)
    obstacles = []
    for index, table in enumerate(_table_list(root, "obstacles", 0)):
        fields = _Fields(table, source, f"obstacles[{index}]")
        radius = fields.number("radius", 0.5, positive=True)
        obstacles.append(Obstacle(_trajectory(fields), radius))
        fields.finish()

    pattern = _Fields(root.raw("pattern", {}), source, "pattern")
    paper = PatternRequirement()
    requirement = PatternRequirement(
        d_min=pattern.number("d_min", paper.d_min, positive=True),
        d_max=pattern.number("d_max", paper.d_max, positive=True),
        d_obs_min=pattern.number("d_obs_min", paper.d_obs_min, positive=True),
    )
    if requirement.d_max <= requirement.d_min:
        raise pattern.fail(
            "d_max", f"must exceed d_min ({requirement.d_min}), got {requirement.d_max}"
        )
    in_upper = pattern.boolean("obstacles_in_upper_layer", True)
    params = pattern.string("params", "default")
    pattern.finish()

    rates_table = _Fields(root.raw("rates", {}), source, "rates")
    default_rates = Rates()
    rates = Rates(
        physics=rates_table.number("physics_hz", default_rates.physics, positive=True),
        control=rates_table.number("control_hz", default_rates.control, positive=True),
        upper=rates_table.number("upper_hz", default_rates.upper, positive=True),
        log=rates_table.number("log_hz", default_rates.log, positive=True),
    )
    rates_table.finish()
    _check_rates(rates, source)

    physics_table = _Fields(root.raw("physics", {}), source, "physics")
    physics = Physics(
        base=physics_table.string("base", Physics().base),
        sleep=physics_table.boolean("sleep", Physics().sleep),
    )
    if physics.base not in BASES:
        raise physics_table.fail("base", f"must be one of {', '.join(BASES)}, got {physics.base!r}")
    physics_table.finish()

    failures = []
    for index, table in enumerate(_table_list(root, "failures", 0)):
        fields = _Fields(table, source, f"failures[{index}]")
        time = fields.number("time", required=True, non_negative=True)
        robots = fields.raw("robots", required=True)
        if (
            not isinstance(robots, list)
            or not robots
            or not all(
                isinstance(r, int) and not isinstance(r, bool) and 0 <= r < count for r in robots
            )
        ):
            raise fields.fail(
                "robots", f"must be a non-empty list of robot indices in [0, {count})"
            )
        failures.append(Failure(time, tuple(robots)))
        fields.finish()
    view = _view(_Fields(root.raw("view", {}), source, "view"))
    root.finish()
    scene = Scene(
        name=name,
        duration=duration,
        seed=seed,
        robot_count=count,
        spawn_center=spawn_center,
        spawn_radius=spawn_radius,
        positions=positions,
        sensing_range=sensing_range,
        comm_range=comm_range,
        max_speed=max_speed,
        targets=tuple(targets),
        obstacles=tuple(obstacles),
        requirement=requirement,
        obstacles_in_upper_layer=in_upper,
        params=params,
        rates=rates,
        failures=tuple(failures),
        neighbourhood_radius=neighbourhood_radius,
        noise=noise,
        profile=profile_name,
        slot_rule=slot_rule,
        evade=tuple(evade) if any(e is not None for e in evade) else (),
        physics=physics,
        safety=safety,
        source=source,
        text=text,
        view=view,
    )
    check_limits(scene)
    # Upper layer: refuse target layouts whose grid would be too large (ehgrn.upper.grid).
    check_grid(_target_layouts(tuple(targets), duration), requirement, source=source)
    return scene


def _target_layouts(targets: tuple[Trajectory, ...], duration: float) -> NDArray:
    """Target positions (S, T, 2) at every path vertex within the run and 64 even times."""
    vertices = np.concatenate([t.times for t in targets])
    times = np.union1d(np.linspace(0.0, duration, 65), vertices[vertices <= duration])
    return np.array([[t.at(time) for t in targets] for time in times], dtype=float)


def _noise(root: _Fields, source: str, defaults: Noise) -> Noise:
    """``[noise]``: each field set overrides the profile's default."""
    table = _Fields(root.raw("noise", {}), source, "noise")
    values = {
        key: table.number(key, getattr(defaults, key), non_negative=True)
        for key in ("localisation", "heading", "sensing", "packet_loss", "latency")
    }
    if values["packet_loss"] >= 1.0:
        raise table.fail("packet_loss", f"must be in [0, 1), got {values['packet_loss']}")
    table.finish()
    return Noise(**values)


def _evade(fields: _Fields, source: str, name: str) -> Evade | None:
    if not fields.has("evade"):
        return None
    table = _Fields(fields.raw("evade"), source, name)
    evade = Evade(
        speed=table.number("speed", required=True, positive=True),
        range=table.number("range", required=True, positive=True),
    )
    table.finish()
    return evade


def _view(fields: _Fields) -> View:
    """``[view] center = [x, y], width = w`` (m): both or neither."""
    if not (fields.has("center") or fields.has("width")):
        fields.finish()
        return View()
    missing = "width" if fields.has("center") else "center"
    if not fields.has(missing):
        raise fields.fail(missing, "is required with center and width together")
    center = _pair(fields, "center")
    width = fields.number("width", required=True, positive=True)
    fields.finish()
    return View((float(center[0]), float(center[1])), width)


def _check_rates(rates: Rates, source: str) -> None:
    for slow, fast, key in Rates.PAIRS:
        if whole_ratio(getattr(rates, fast), getattr(rates, slow)) is None:
            raise InputError(
                source,
                f"rates.{key}",
                f"{getattr(rates, slow):g} Hz must divide {getattr(rates, fast):g} Hz "
                "a whole number of times",
            )


# Limits (issue 13): what cannot run is refused before anything is allocated. -----------------
#: Largest swarm a scene may ask for (the simulator targets 5000; beyond this, refused).
MAX_ROBOTS = 20_000
#: Largest |coordinate|, spawn radius or obstacle radius (m).
MAX_COORDINATE = 1e4
#: Longest duration (s) of a scene.
MAX_DURATION = 1e6
#: The e-puck's body diameter (m), 2 x ``ehgrn.sim.arena.BODY_RADIUS``.
BODY_DIAMETER = 0.074
#: Gap (m) the spawn keeps between robot centres (``ehgrn.sim.arena.spawn_poses``).
SPAWN_SEPARATION = 0.25
#: Area fraction of the spawn disc that random placement can fill quickly (random sequential
#: adsorption jams at 0.547; 0.4 leaves room for the rejection sampler).
SPAWN_PACKING = 0.4


def spawn_capacity(radius: float, separation: float = SPAWN_SEPARATION) -> int:
    """Robots a spawn disc of ``radius`` (m) holds ``separation`` (m) apart (see SPAWN_PACKING)."""
    return int(SPAWN_PACKING * (radius / (separation / 2) + 1) ** 2)


def check_limits(scene: Scene) -> None:
    """Refuse sizes that cannot run and scenes whose physics would go wrong, naming the limit."""
    source = scene.source

    def fail(field: str, problem: str) -> InputError:
        return InputError(source, field, problem)

    if scene.robot_count > MAX_ROBOTS:
        raise fail("swarm.count", f"{scene.robot_count} robots; the limit is {MAX_ROBOTS}")
    if scene.duration > MAX_DURATION:
        raise fail("duration", f"{scene.duration:g} s; the limit is {MAX_DURATION:g} s")
    control_period = 1.0 / scene.rates.control
    if scene.duration < control_period - 1e-12:
        raise fail(
            "duration",
            f"{scene.duration:g} s is shorter than one control step ({control_period:g} s)",
        )
    if scene.max_speed * control_period >= BODY_DIAMETER:
        raise fail(
            "rates.control_hz",
            f"at {scene.rates.control:g} Hz a robot at max_speed {scene.max_speed:g} m/s moves "
            f"{scene.max_speed * control_period:g} m per control step, not less than its "
            f"{BODY_DIAMETER} m diameter; raise control_hz above "
            f"{scene.max_speed / BODY_DIAMETER:g} Hz or lower max_speed",
        )
    coordinates = [("swarm.spawn.center", scene.spawn_center)]
    coordinates += [
        ("swarm.positions", None if scene.positions is None else scene.positions[:, :2])
    ]
    coordinates += [(f"targets[{i}]", t.points) for i, t in enumerate(scene.targets)]
    coordinates += [(f"obstacles[{i}]", o.trajectory.points) for i, o in enumerate(scene.obstacles)]
    for field_name, values in coordinates:
        if values is not None and np.any(np.abs(values) > MAX_COORDINATE):
            raise fail(field_name, f"a coordinate beyond +-{MAX_COORDINATE:g} m (the limit)")
    if scene.spawn_radius > MAX_COORDINATE:
        raise fail(
            "swarm.spawn.radius", f"{scene.spawn_radius:g} m; the limit is {MAX_COORDINATE:g} m"
        )
    for index, obstacle in enumerate(scene.obstacles):
        if obstacle.radius > MAX_COORDINATE:
            raise fail(f"obstacles[{index}].radius", f"the limit is {MAX_COORDINATE:g} m")
    if scene.positions is None:
        capacity = spawn_capacity(scene.spawn_radius)
        if scene.robot_count > capacity:
            raise fail(
                "swarm.spawn.radius",
                f"a disc of {scene.spawn_radius:g} m holds at most {capacity} robots "
                f"{SPAWN_SEPARATION} m apart, not {scene.robot_count}",
            )
        return
    _check_positions(scene, fail)


def _check_positions(scene: Scene, fail) -> None:
    """No two robots closer than a body diameter, and none inside an obstacle (KD-tree)."""
    from scipy.spatial import cKDTree

    points = scene.positions[:, :2]
    pairs = cKDTree(points).query_pairs(BODY_DIAMETER, output_type="ndarray")
    if len(pairs):
        first, second = sorted(int(i) for i in pairs[0])
        raise fail(
            "swarm.positions",
            f"robots {first} and {second} are closer than a body diameter ({BODY_DIAMETER} m)",
        )
    if scene.obstacles:
        centres = scene.obstacle_positions(0.0)
        for index, (centre, radius) in enumerate(zip(centres, scene.obstacle_radii, strict=True)):
            inside = np.flatnonzero(np.hypot(*(points - centre).T) < radius + BODY_DIAMETER / 2)
            if len(inside):
                raise fail(
                    "swarm.positions",
                    f"robot {int(inside[0])} starts inside obstacles[{index}]",
                )


def load_scene(path: str | Path) -> Scene:
    return parse_scene(read_input(path, "scene"), str(path))
