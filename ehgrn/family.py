"""Random scenes of the kind the paper describes, for measuring beyond its own scenes.

``write_family`` draws every scene from one ``numpy.random.Generator``: targets (static or
moving), obstacles on straight lines that pass near a target or right through it, swarm
sizes, spawn places and radio ranges, all within the ranges of ``FamilySettings``. Every
scene it writes uses only the fields of contract section 1 and passes ``parse_scene``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np
import tomli_w

from ehgrn.errors import InputError
from ehgrn.outputs import atomic_path
from ehgrn.scene import Scene, parse_scene
from ehgrn.upper.options import option


@dataclass(frozen=True)
class FamilySettings:
    """The ranges a family's scenes are drawn from (uniformly unless said otherwise)."""

    duration: float = option(60.0, "length of every scene (s)")
    targets_min: int = option(1, "fewest targets in a scene")
    targets_max: int = option(3, "most targets in a scene")
    target_spread: float = option(3.0, "targets start uniformly in a disc of this radius (m)")
    moving_target_fraction: float = option(0.5, "probability that a target moves")
    target_speed_max: float = option(0.07, "a moving target's speed, up to this (m/s)")
    obstacles_min: int = option(0, "fewest obstacles in a scene")
    obstacles_max: int = option(2, "most obstacles in a scene")
    obstacle_radius_min: float = option(0.3, "smallest obstacle radius (m)")
    obstacle_radius_max: float = option(1.0, "largest obstacle radius (m)")
    obstacle_speed_min: float = option(0.2, "slowest obstacle (m/s)")
    obstacle_speed_max: float = option(0.45, "fastest obstacle (m/s)")
    obstacle_miss_max: float = option(
        3.0, "an obstacle's line passes this close to a target's centre, at most (m)"
    )
    crossing_fraction: float = option(
        0.3, "probability that an obstacle's line goes right through a target's centre"
    )
    passing_time_min: float = option(10.0, "earliest time the obstacle is nearest its target (s)")
    passing_time_max: float = option(50.0, "latest time the obstacle is nearest its target (s)")
    robots_min: int = option(10, "smallest swarm")
    robots_max: int = option(100, "largest swarm")
    spawn_distance_min: float = option(7.0, "nearest spawn-disc centre to the targets' centre (m)")
    spawn_distance_max: float = option(11.0, "farthest spawn-disc centre (m)")
    spawn_area_per_robot: float = option(0.5, "spawn disc area per robot (m^2)")
    spawn_radius_min: float = option(1.5, "smallest spawn disc radius (m)")
    comm_range_min: float = option(5.0, "shortest radio range (m)")
    comm_range_max: float = option(10.0, "longest radio range (m)")
    sensing_range: float = option(10.0, "sensing range of every robot (m)")
    max_speed: float = option(0.8, "robots' speed cap (m/s)")
    start_clearance: float = option(
        1.0, "at t = 0 an obstacle is at least this far from the spawn disc and the targets (m)"
    )
    end_clearance: float = option(
        6.0,
        "at t = duration an obstacle's surface is at least this far from every target (m); "
        "d_min + d_obs_min lets a closed ring in the band keep d_obs_min (docs/model.md)",
    )

    def check(self, source: str = "family") -> None:
        """Refuse inconsistent settings with one ``InputError``."""
        for f in fields(self):
            value = getattr(self, f.name)
            if not np.isfinite(value) or value < 0:
                raise InputError(source, f.name, f"must be a finite number >= 0, got {value}")
        for low, high in (
            ("targets_min", "targets_max"),
            ("obstacles_min", "obstacles_max"),
            ("obstacle_radius_min", "obstacle_radius_max"),
            ("obstacle_speed_min", "obstacle_speed_max"),
            ("passing_time_min", "passing_time_max"),
            ("robots_min", "robots_max"),
            ("spawn_distance_min", "spawn_distance_max"),
            ("comm_range_min", "comm_range_max"),
        ):
            if getattr(self, low) > getattr(self, high):
                raise InputError(source, low, f"must not exceed {high} ({getattr(self, high)})")
        for name in ("duration", "obstacle_radius_min", "comm_range_min", "sensing_range"):
            if getattr(self, name) <= 0:
                raise InputError(source, name, "must be > 0")
        if self.targets_min < 1 or self.robots_min < 1:
            raise InputError(
                source, "targets_min" if self.targets_min < 1 else "robots_min", "must be >= 1"
            )
        for name in ("moving_target_fraction", "crossing_fraction"):
            if getattr(self, name) > 1:
                raise InputError(source, name, f"must lie in [0, 1], got {getattr(self, name)}")
        if self.passing_time_max > self.duration:
            raise InputError(
                source, "passing_time_max", f"must not exceed duration ({self.duration})"
            )


def _round(values) -> float | list[float]:
    """Millimetres (and milliseconds) are plenty for a scene file."""
    if np.ndim(values) == 0:
        return round(float(values), 3)
    return [round(float(v), 3) for v in values]


def _unit(rng: np.random.Generator) -> np.ndarray:
    angle = rng.uniform(-np.pi, np.pi)
    return np.array([np.cos(angle), np.sin(angle)])


def _in_disc(rng: np.random.Generator, radius: float) -> np.ndarray:
    return radius * np.sqrt(rng.random()) * _unit(rng)


def _path(start: np.ndarray, velocity: np.ndarray, duration: float) -> list[list[float]]:
    end = start + velocity * duration
    return [[0.0, *_round(start)], [_round(duration), *_round(end)]]


def _at(path: list[list[float]], time: float) -> np.ndarray:
    (t0, *p0), (t1, *p1) = path
    return np.asarray(p0) + (np.asarray(p1) - np.asarray(p0)) * (time - t0) / (t1 - t0)


def draw_scene(settings: FamilySettings, rng: np.random.Generator, name: str) -> dict:
    """One random scene as a TOML-ready table (contract section 1's fields only)."""
    s = settings
    count = int(rng.integers(s.robots_min, s.robots_max + 1))
    targets = []
    for _ in range(int(rng.integers(s.targets_min, s.targets_max + 1))):
        start = _in_disc(rng, s.target_spread)
        if rng.random() < s.moving_target_fraction:
            speed = rng.uniform(0.0, s.target_speed_max)
            targets.append({"path": _path(start, speed * _unit(rng), s.duration)})
        else:
            targets.append({"position": _round(start)})
    target_paths = [
        t.get("path") or [[0.0, *t["position"]], [s.duration, *t["position"]]] for t in targets
    ]
    centre = np.mean([p[0][1:] for p in target_paths], axis=0)
    spawn_center = centre + rng.uniform(s.spawn_distance_min, s.spawn_distance_max) * _unit(rng)
    spawn_radius = max(s.spawn_radius_min, float(np.sqrt(count * s.spawn_area_per_robot / np.pi)))

    obstacles = []
    for _ in range(int(rng.integers(s.obstacles_min, s.obstacles_max + 1))):
        for _attempt in range(100):
            radius = rng.uniform(s.obstacle_radius_min, s.obstacle_radius_max)
            speed = rng.uniform(s.obstacle_speed_min, s.obstacle_speed_max)
            passing = rng.uniform(s.passing_time_min, s.passing_time_max)
            heading = _unit(rng)
            aim = _at(target_paths[int(rng.integers(len(target_paths)))], passing)
            miss = (
                0.0 if rng.random() < s.crossing_fraction else rng.uniform(0, s.obstacle_miss_max)
            )
            point = aim + miss * np.array([-heading[1], heading[0]])
            start = point - speed * passing * heading
            clear = radius + s.start_clearance
            end = start + speed * s.duration * heading
            if (
                np.linalg.norm(start - spawn_center) > spawn_radius + clear
                and all(np.linalg.norm(start - np.asarray(p[0][1:])) > clear for p in target_paths)
                and all(
                    np.linalg.norm(end - _at(p, s.duration)) >= radius + s.end_clearance
                    for p in target_paths
                )
            ):
                obstacles.append(
                    {"radius": _round(radius), "path": _path(start, speed * heading, s.duration)}
                )
                break
    return {
        "name": name,
        "duration": float(s.duration),
        "seed": int(rng.integers(0, 2**31 - 1)),
        "swarm": {
            "count": count,
            "spawn": {"center": _round(spawn_center), "radius": _round(spawn_radius)},
            "sensing_range": float(s.sensing_range),
            "comm_range": _round(rng.uniform(s.comm_range_min, s.comm_range_max)),
            "max_speed": float(s.max_speed),
        },
        "targets": targets,
        "obstacles": obstacles,
    }


#: Bearings (deg) and radii sampled by ``required_gap``.
BEARING_STEP = 0.5
RADII = 41


def required_gap(scene: Scene, time: float) -> float:
    """The smallest largest gap (deg) that any ring of robots in the band [d_min, d_max] of
    each target can have at ``time`` (s) while every robot keeps d_obs_min from every
    obstacle's surface: the widest arc of bearings on which no radius of the band is allowed,
    over the targets. Above 90 degrees the success rule and the requirement cannot both hold."""
    need = scene.requirement
    bearings = np.radians(np.arange(0.0, 360.0, BEARING_STEP))
    directions = np.stack([np.cos(bearings), np.sin(bearings)], axis=-1)
    radii = np.linspace(need.d_min, need.d_max, RADII)
    widest = 0.0
    for target in scene.targets:
        points = target.at(time) + radii[None, :, None] * directions[:, None, :]
        allowed = np.ones(points.shape[:2], dtype=bool)
        for obstacle in scene.obstacles:
            surface = np.linalg.norm(points - obstacle.trajectory.at(time), axis=-1)
            allowed &= surface - obstacle.radius >= need.d_obs_min
        free = allowed.any(axis=1)
        if not free.any():
            return 360.0
        blocked = np.roll(~free, -int(np.argmax(free)))
        runs = np.diff(np.flatnonzero(np.diff(np.concatenate([[0], blocked, [0]]))))[::2]
        if len(runs):
            widest = max(widest, (float(runs.max()) + 1) * BEARING_STEP)
    return widest


def write_family(
    out_dir: str | Path, count: int, seed: int, settings: FamilySettings | None = None
) -> list[Path]:
    """Write ``count`` scenes ``family-SEED-III.toml`` into ``out_dir``; each passes
    ``parse_scene``. The same count, seed and settings give the same files."""
    settings = settings or FamilySettings()
    settings.check()
    if count < 1:
        raise InputError("command line", "--count", f"must be >= 1, got {count}")
    if seed < 0:
        raise InputError("command line", "--seed", f"must be >= 0, got {seed}")
    rng = np.random.default_rng(seed)
    changed = {k: v for k, v in asdict(settings).items() if v != getattr(FamilySettings, k)}
    settings_text = ", ".join(f"{k} = {v}" for k, v in changed.items()) or "the defaults"
    texts = {}
    for index in range(count):
        name = f"family-{seed}-{index:03d}"
        text = (
            f"# Drawn by `ehgrn family --seed {seed}` (scene {index}); settings: "
            f"{settings_text}.\n" + tomli_w.dumps(draw_scene(settings, rng, name))
        )
        parse_scene(text, name)
        texts[Path(out_dir) / f"{name}.toml"] = text
    for path, text in texts.items():
        with atomic_path(path) as temporary:
            temporary.write_text(text)
    return list(texts)
