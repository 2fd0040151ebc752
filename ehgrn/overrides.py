"""Dotted scene-field overrides (``swarm.count=40``), shared by ``ehgrn run --set`` and sweeps.

An override rewrites a scene's TOML text; the schema stays in ``ehgrn.scene.parse_scene``,
which refuses a field it does not know. A missing table on the way (``noise`` in
``noise.packet_loss``) is created; an array of tables is indexed as ``targets[0].position``.
"""

from __future__ import annotations

import re
import tomllib
from collections.abc import Mapping
from pathlib import Path

import tomli_w

from ehgrn.errors import InputError, check_nesting
from ehgrn.scene import Scene, parse_scene
from ehgrn.upper.genome import PRESETS

PARAMS_FIELD = "pattern.params"
_SEGMENT = re.compile(r"^([A-Za-z_][A-Za-z0-9_-]*)(?:\[(\d+)\])?$")


def parse_value(text: str) -> object:
    """A command-line value read as a TOML value (``40`` int, ``0.2`` float, ``[1, 2]`` list,
    ``true``); anything that is not one (``paper``) is taken as a bare string."""
    check_nesting(text, "command line", "--set")  # issue 13: no RecursionError traceback
    try:
        return tomllib.loads(f"value = {text}")["value"]
    except tomllib.TOMLDecodeError:
        return text


def parse_assignment(text: str, source: str = "command line") -> tuple[str, object]:
    """``FIELD=VALUE`` -> (field path, value)."""
    field, separator, value = text.partition("=")
    if not separator or not field.strip():
        raise InputError(source, "--set", f"must be FIELD=VALUE, got {text!r}")
    return field.strip(), parse_value(value.strip())


def _set(data: dict, path: str, value: object, source: str) -> None:
    segments = path.split(".")
    table: object = data
    for depth, segment in enumerate(segments):
        match = _SEGMENT.match(segment)
        if match is None:
            raise InputError(source, path, f"is not a dotted field path (bad part {segment!r})")
        key, index = match.group(1), match.group(2)
        last = depth == len(segments) - 1
        if not isinstance(table, dict):
            raise InputError(source, path, f"{'.'.join(segments[:depth])} is not a table")
        if index is not None:
            items = table.get(key)
            if not isinstance(items, list) or int(index) >= len(items):
                raise InputError(source, path, f"the scene has no {key}[{index}]")
            if last:
                items[int(index)] = value
                return
            table = items[int(index)]
            continue
        if last:
            table[key] = value
            return
        table = table.setdefault(key, {})


def apply_overrides(text: str, overrides: Mapping[str, object], source: str = "<scene>") -> str:
    """The scene's TOML text with each dotted field set to its value (not validated)."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise InputError(source, "toml", f"is not valid TOML ({error})") from None
    for path, value in overrides.items():
        _set(data, path, value, source)
    return tomli_w.dumps(data)


def resolve_path_values(overrides: Mapping[str, object], base: Path) -> dict[str, object]:
    """Overrides with each file path value (``pattern.params`` other than a preset, or any
    string that names an existing file under ``base``) made absolute from ``base``."""
    resolved = {}
    for path, value in overrides.items():
        if (
            isinstance(value, str)
            and value not in PRESETS
            and (path == PARAMS_FIELD or (base / value).is_file())
        ):
            value = str((base / value).resolve())
        resolved[path] = value
    return resolved


def resolve_params_path(text: str, folder: Path) -> str:
    """The scene text with a relative ``pattern.params`` file path made absolute from
    ``folder`` (the scene's own folder), so the text runs from anywhere."""
    pattern = tomllib.loads(text).get("pattern")
    params = pattern.get("params") if isinstance(pattern, dict) else None
    if not isinstance(params, str) or params in PRESETS or Path(params).is_absolute():
        return text
    return apply_overrides(text, {PARAMS_FIELD: str((folder / params).resolve())})


def overridden_scene(
    text: str, overrides: Mapping[str, object], source: str, folder: Path | None = None
) -> Scene:
    """Apply ``overrides`` to a scene's text and validate the result.

    A problem names ``source`` (the scene file) and the field. With ``folder``, a relative
    parameter-file path in the scene resolves from it.
    """
    changed = apply_overrides(text, overrides, source) if overrides else text
    if folder is not None:
        changed = resolve_params_path(changed, folder)
    return parse_scene(changed, source)
