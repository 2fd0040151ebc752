"""Sweep files: parsed, expanded into runs and validated before anything runs.

Every variant (scene x grid combination x seed) is built as TOML text with
``ehgrn.overrides`` and checked by ``parse_scene``; its parameter set is resolved here, on the
driver, so that a run carries everything it needs (no file paths) to any executor.
"""

from __future__ import annotations

import glob
import hashlib
import itertools
import json
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from ehgrn.errors import InputError, read_input
from ehgrn.overrides import (
    PARAMS_FIELD,
    apply_overrides,
    resolve_params_path,
    resolve_path_values,
)
from ehgrn.scene import parse_scene
from ehgrn.upper.genome import resolve_genome

SWEEP_KEYS = ("name", "scenes", "seeds", "grid")


@dataclass(frozen=True)
class RunSpec:
    """One run: a validated scene variant as text, its seed, grid values and parameter set."""

    run: str  # stable id: hash of scene text, seed, grid values and parameters
    scene: str  # the scene file's path as the sweep file gives it
    seed: int
    grid: dict[str, object]  # dotted field -> value as written in the sweep file
    scene_text: str
    genome: dict  # the parameter set (Genome.to_dict())
    max_speed: float  # m/s, the variant's speed cap (for the success rule)
    source: str = field(default="<scene>")  # names the scene in errors


@dataclass(frozen=True)
class Sweep:
    name: str
    source: str
    grid_fields: tuple[str, ...]
    runs: tuple[RunSpec, ...]


def run_id(scene_text: str, seed: int, grid: dict[str, object], genome: dict) -> str:
    """16 hex digits of SHA-256 over everything that decides the run."""
    blob = json.dumps(
        {"scene": scene_text, "seed": seed, "grid": grid, "genome": genome}, sort_keys=True
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def _scene_paths(value: object, source: str, folder: Path) -> list[str]:
    if not isinstance(value, list) or not value:
        raise InputError(source, "scenes", "must be a non-empty list of paths or globs")
    found: list[str] = []
    for index, pattern in enumerate(value):
        if not isinstance(pattern, str) or not pattern:
            raise InputError(source, f"scenes[{index}]", f"must be a path or glob, got {pattern!r}")
        matches = sorted(glob.glob(pattern, root_dir=folder))
        if not matches:
            raise InputError(source, f"scenes[{index}]", f"{pattern!r} matches no file")
        found.extend(match for match in matches if match not in found)
    return found


def _seeds(value: object, source: str) -> list[int] | None:
    if value is None:
        return None
    if not isinstance(value, list) or not value:
        raise InputError(source, "seeds", "must be a non-empty list of integers >= 0")
    for index, seed in enumerate(value):
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise InputError(source, f"seeds[{index}]", f"must be an integer >= 0, got {seed!r}")
    return list(dict.fromkeys(value))


def _grid(value: object, source: str) -> dict[str, list]:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise InputError(source, "grid", "must be a table of dotted field -> list of values")
    for key, values in value.items():
        if key == "seed":
            raise InputError(source, "grid.seed", "give seeds with the top-level seeds list")
        if not isinstance(values, list) or not values:
            raise InputError(source, f'grid."{key}"', "must be a non-empty list of values")
    return value


def _grid_error(error: InputError, fields: tuple[str, ...], source: str, scene: str):
    """Name the grid field a scene's complaint is about, if it is about one."""
    for name in fields:
        if f"{name}.".startswith(f"{error.field}.") or error.field.startswith(f"{name}."):
            problem = f"in {scene}: {error.field}: {error.problem}"
            return InputError(source, f'grid."{name}"', problem)
    return error


def load_sweep(path: str | Path) -> Sweep:
    """Read, expand and validate a sweep file; any problem is one ``InputError``."""
    source = str(path)
    text = read_input(path, "sweep")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise InputError(source, "toml", f"is not valid TOML ({error})") from None
    unknown = sorted(set(data) - set(SWEEP_KEYS))
    if unknown:
        raise InputError(source, unknown[0], "is not a known key")
    folder = Path(path).parent
    name = data.get("name", Path(path).stem)
    if not isinstance(name, str) or not name:
        raise InputError(source, "name", f"must be a non-empty string, got {name!r}")
    scenes = _scene_paths(data.get("scenes"), source, folder)
    seeds = _seeds(data.get("seeds"), source)
    grid = _grid(data.get("grid"), source)
    fields = tuple(grid)
    runs: list[RunSpec] = []
    for scene_path in scenes:
        file = folder / scene_path
        base_text = read_input(file, "scene")
        base = parse_scene(base_text, scene_path)
        for combination in itertools.product(*grid.values()):
            values = dict(zip(fields, combination, strict=True))
            for seed in seeds if seeds is not None else [base.seed]:
                overrides = resolve_path_values(values, folder)
                if seeds is not None:
                    overrides["seed"] = seed
                try:
                    variant = apply_overrides(base_text, overrides, scene_path)
                    variant = resolve_params_path(variant, file.parent)
                    scene = parse_scene(variant, scene_path)
                    genome = resolve_genome(scene.params, scene_path, PARAMS_FIELD).to_dict()
                except InputError as error:
                    raise _grid_error(error, fields, source, scene_path) from None
                runs.append(
                    RunSpec(
                        run=run_id(variant, seed, values, genome),
                        scene=scene_path,
                        seed=seed,
                        grid=values,
                        scene_text=variant,
                        genome=genome,
                        max_speed=scene.max_speed,
                        source=scene_path,
                    )
                )
    unique = {spec.run: spec for spec in reversed(runs)}  # a repeated variant runs once
    ordered = tuple(spec for spec in runs if unique.get(spec.run) is spec)
    return Sweep(name=name, source=source, grid_fields=fields, runs=ordered)
