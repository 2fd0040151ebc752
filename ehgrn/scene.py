"""Scene files (``scenes/*.toml``, contract section 1): parsing and validation in one place.

Every problem is an ``InputError`` that names the file, the field and what is wrong, raised
before anything runs.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ehgrn.errors import InputError, read_input
from ehgrn.upper.options import PatternRequirement


@dataclass(frozen=True, eq=False)
class Trajectory:
    """A point that holds still (one row) or follows a piecewise-linear path of [t, x, y]."""

    times: NDArray  # (K,), s, increasing
    points: NDArray  # (K, 2), m

    def at(self, time: float) -> NDArray:
        """Position (m) at ``time`` (s); the ends hold before the first and after the last time."""
        if len(self.times) == 1:
            return self.points[0]
        return np.array([np.interp(time, self.times, self.points[:, axis]) for axis in (0, 1)])


@dataclass(frozen=True)
class Obstacle:
    trajectory: Trajectory
    radius: float  # m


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

    physics: float = 200.0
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
    safety: bool = True  # the obstacle safety layer under the lower layer (lower/safety.py)
    source: str = "<scene>"
    text: str = ""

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
    return np.array([t.at(time) for t in trajectories], dtype=float).reshape(-1, 2)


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
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise InputError(source, "toml", f"is not valid TOML ({error})") from None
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
    sensing_range = swarm.number("sensing_range", 10.0, positive=True)
    comm_range = swarm.number("comm_range", 5.0, positive=True)
    max_speed = swarm.number("max_speed", 0.8, positive=True)
    neighbourhood_radius = swarm.number("neighbourhood_radius", NEIGHBOURHOOD_RADIUS, positive=True)
    safety = swarm.boolean("safety", Scene.safety)
    swarm.finish()

    targets = []
    for index, table in enumerate(_table_list(root, "targets", 1)):
        fields = _Fields(table, source, f"targets[{index}]")
        targets.append(_trajectory(fields))
        fields.finish()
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
    root.finish()
    return Scene(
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
        safety=safety,
        source=source,
        text=text,
    )


def _check_rates(rates: Rates, source: str) -> None:
    for slow, fast, key in Rates.PAIRS:
        if whole_ratio(getattr(rates, fast), getattr(rates, slow)) is None:
            raise InputError(
                source,
                f"rates.{key}",
                f"{getattr(rates, slow):g} Hz must divide {getattr(rates, fast):g} Hz "
                "a whole number of times",
            )


def load_scene(path: str | Path) -> Scene:
    return parse_scene(read_input(path, "scene"), str(path))
