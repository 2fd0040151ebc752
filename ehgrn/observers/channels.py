"""One definition of every channel a run publishes: topic, schema name, JSON schema, encoder.

The MCAP logger (``mcap_log.py``), the live view (``live.py``) and the reader
(``log_reader.py``) all take their channels from here, so that one Foxglove layout serves
a log and a live run alike. Message times are sim time in integer nanoseconds.

- ``/tf`` foxglove.FrameTransforms: every robot's pose in ``world``;
- ``/scene`` foxglove.SceneUpdate: robots, targets, obstacles, pattern curves and slots;
- ``/morphogen`` foxglove.Grid: the morphogen field M (cells of at most 0.2 m), when the
  upper layer regenerates;
- ``/swarm/state`` ehgrn.SwarmState: per-robot lower-layer state (G, P, role, slot) and the
  bookkeeping that metrics need, so that ``ehgrn metrics`` recomputes them from the log;
- ``/metrics`` ehgrn.Metrics: the run's metrics at each sample, for Foxglove's Plot panel.

An encoder turns a ``Sample`` into one message (a dict of JSON values and numpy arrays, which
orjson writes) or ``None`` when the channel has nothing to say at that sample.
"""

from __future__ import annotations

import base64
import json
from collections.abc import Callable
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import orjson

from ehgrn.metrics import sample_metrics
from ehgrn.observers.metrics_observer import metric_row
from ehgrn.samples import Sample
from ehgrn.sim.arena import BODY_HEIGHT, BODY_RADIUS

if TYPE_CHECKING:
    from ehgrn.scene import Scene

GRID_CELL = 0.2  # m, the coarsest cell of the logged morphogen field
_NUMPY = orjson.OPT_SERIALIZE_NUMPY


@dataclass(frozen=True)
class ChannelSpec:
    """A channel: its topic, schema name and JSON schema, and the encoder of its messages."""

    topic: str
    schema_name: str
    schema: dict
    encode: Callable[[Sample], dict | None]

    @property
    def schema_text(self) -> bytes:
        return json.dumps(self.schema).encode()


def message_bytes(message: dict) -> bytes:
    """A message as the JSON bytes both the log and the live view send."""
    return orjson.dumps(message, option=_NUMPY)


def nanoseconds(seconds: float) -> int:
    return int(round(seconds * 1e9))


def _stamp(seconds: float) -> dict:
    total = nanoseconds(seconds)
    return {"sec": total // 1_000_000_000, "nsec": total % 1_000_000_000}


def _point(x: float, y: float, z: float = 0.0) -> dict:
    return {"x": float(x), "y": float(y), "z": float(z)}


def _yaw(heading: float) -> dict:
    return {"x": 0.0, "y": 0.0, "z": float(np.sin(heading / 2)), "w": float(np.cos(heading / 2))}


def _colour(r: float, g: float, b: float, a: float = 1.0) -> dict:
    return {"r": r, "g": g, "b": b, "a": a}


def _entity(stamp: dict, entity_id: str, **shapes: list) -> dict:
    entity = {
        "timestamp": stamp,
        "frame_id": "world",
        "id": entity_id,
        "lifetime": {"sec": 0, "nsec": 0},
        "frame_locked": False,
        "metadata": [],
    }
    for kind in (
        "arrows",
        "cubes",
        "spheres",
        "cylinders",
        "lines",
        "triangles",
        "texts",
        "models",
    ):
        entity[kind] = shapes.get(kind, [])
    return entity


def _nullable(rows: np.ndarray) -> list:
    """Rows as lists, with ``None`` for rows that hold NaN (JSON has no NaN)."""
    missing = ~np.all(np.isfinite(rows), axis=1)
    return [
        None if gone else row for row, gone in zip(rows.tolist(), missing.tolist(), strict=True)
    ]


# Encoders --------------------------------------------------------------------------------
def encode_transforms(sample: Sample) -> dict:
    stamp = _stamp(sample.time)
    return {
        "transforms": [
            {
                "timestamp": stamp,
                "parent_frame_id": "world",
                "child_frame_id": f"robot{i}",
                "translation": _point(x, y),
                "rotation": _yaw(h),
            }
            for i, ((x, y), h) in enumerate(zip(sample.positions, sample.headings, strict=True))
        ]
    }


def encode_scene(sample: Sample) -> dict:
    return {"deletions": [], "entities": _entities(sample)}


def _entities(sample: Sample) -> list[dict]:
    stamp = _stamp(sample.time)
    robots = [
        {
            "pose": {"position": _point(x, y, BODY_HEIGHT / 2), "orientation": _yaw(h)},
            "size": _point(2 * BODY_RADIUS, 2 * BODY_RADIUS, BODY_HEIGHT),
            "bottom_scale": 1.0,
            "top_scale": 1.0,
            "color": (
                _colour(0.4, 0.4, 0.4)
                if not active
                else _colour(0.1, 0.45, 0.9)
                if organising
                else _colour(0.35, 0.75, 0.35)
            ),
        }
        for (x, y), h, active, organising in zip(
            sample.positions, sample.headings, sample.active, sample.organising, strict=True
        )
    ]
    targets = [
        {
            "pose": {"position": _point(x, y, 0.05), "orientation": _yaw(0)},
            "size": _point(0.3, 0.3, 0.1),
            "bottom_scale": 1.0,
            "top_scale": 1.0,
            "color": _colour(0.85, 0.1, 0.1),
        }
        for x, y in sample.target_positions
    ]
    obstacles = [
        {
            "pose": {"position": _point(x, y, 0.15), "orientation": _yaw(0)},
            "size": _point(2 * r, 2 * r, 0.3),
            "bottom_scale": 1.0,
            "top_scale": 1.0,
            "color": _colour(0.2, 0.2, 0.25),
        }
        for (x, y), r in zip(sample.obstacle_positions, sample.obstacle_radii, strict=True)
    ]
    entities = [
        _entity(stamp, "robots", cylinders=robots),
        _entity(stamp, "targets", cylinders=targets),
        _entity(stamp, "obstacles", cylinders=obstacles),
    ]
    if sample.curves is not None:
        lines, slots = [], []
        for pattern in sample.curves:
            curve = np.round(pattern.curve.samples, 4)
            lines.append(
                {
                    "type": 0,
                    "pose": {"position": _point(0, 0), "orientation": _yaw(0)},
                    "thickness": 0.05,
                    "scale_invariant": False,
                    "points": [_point(x, y, 0.02) for x, y in curve],
                    "color": _colour(0.95, 0.55, 0.1),
                    "colors": [],
                    "indices": [],
                }
            )
            slots += [
                {
                    "pose": {"position": _point(x, y, 0.02), "orientation": _yaw(0)},
                    "size": _point(0.12, 0.12, 0.12),
                    "color": _colour(0.95, 0.8, 0.1),
                }
                for x, y in pattern.slots
            ]
        entities.append(_entity(stamp, "pattern", lines=lines, spheres=slots))
    return entities


def encode_grid(sample: Sample) -> dict | None:
    """M on cells of at most ``GRID_CELL`` m (every k-th cell of the upper layer's grid), at
    the samples where the upper layer regenerated."""
    field = sample.pattern
    if field is None:
        return None
    grid = field.grid
    stride = max(1, int(GRID_CELL / grid.resolution + 1e-9))
    values = np.ascontiguousarray(field.morphogen[::stride, ::stride], dtype="<f4")
    cell = grid.resolution * stride
    return {
        "timestamp": _stamp(sample.time),
        "frame_id": "world",
        "pose": {
            "position": _point(grid.x0 - grid.resolution / 2, grid.y0 - grid.resolution / 2, -0.01),
            "orientation": _yaw(0),
        },
        "column_count": values.shape[1],
        "cell_size": {"x": cell, "y": cell},
        "row_stride": 4 * values.shape[1],
        "cell_stride": 4,
        "fields": [{"name": "morphogen", "offset": 0, "type": 7}],
        "data": base64.b64encode(values.tobytes()).decode(),
    }


def _optional(values: np.ndarray | None) -> np.ndarray | None:
    return None if values is None else np.ascontiguousarray(values)


def encode_state(sample: Sample) -> dict:
    """Arrays go to orjson as they are (it writes numpy arrays itself)."""
    return {
        "time": sample.time,
        "positions": np.ascontiguousarray(sample.positions),
        "headings": np.ascontiguousarray(sample.headings),
        "internal_state": np.ascontiguousarray(sample.internal_state),
        "steering_to": _nullable(sample.steering_to),
        "organising": np.ascontiguousarray(sample.organising),
        "has_pattern": np.ascontiguousarray(sample.has_pattern),
        "active": np.ascontiguousarray(sample.active),
        "speeds": np.ascontiguousarray(sample.speeds),
        "target_positions": np.ascontiguousarray(sample.target_positions),
        "obstacle_positions": np.ascontiguousarray(sample.obstacle_positions),
        "obstacle_radii": np.ascontiguousarray(sample.obstacle_radii),
        "pattern_count": sample.pattern_count,
        "new_robot_contacts": sample.new_robot_contacts,
        "new_obstacle_contacts": sample.new_obstacle_contacts,
        "max_speed_since_last": sample.max_speed_since_last,
        "min_clearance_since_last": sample.min_clearance_since_last,
        "estimated_positions": _optional(sample.estimated_positions),
        "estimated_headings": _optional(sample.estimated_headings),
        "radio": sample.radio,
        "pattern": (
            [
                {
                    "points": np.round(p.curve.samples, 4),
                    "slots": np.round(p.slots, 4),
                    "closed": p.closed,
                }
                for p in sample.curves
            ]
            if sample.curves is not None
            else None
        ),
    }


# Schemas ---------------------------------------------------------------------------------
#: Foxglove knows its own messages by name; the schema text only needs to say what JSON
#: cannot: which strings are base64 bytes. The published schemas (npm @foxglove/schemas)
#: validate every message in the tests.
TRANSFORMS_SCHEMA = {"title": "foxglove.FrameTransforms", "type": "object"}
SCENE_SCHEMA = {"title": "foxglove.SceneUpdate", "type": "object"}
GRID_SCHEMA = {
    "title": "foxglove.Grid",
    "type": "object",
    "properties": {"data": {"type": "string", "contentEncoding": "base64"}},
}
STATE_SCHEMA = {
    "title": "ehgrn.SwarmState",
    "type": "object",
    "properties": {
        "time": {"type": "number", "description": "sim time (s)"},
        "positions": {"type": "array", "description": "G: robot positions (m), [[x, y], ...]"},
        "headings": {"type": "array", "description": "robot headings (rad)"},
        "internal_state": {"type": "array", "description": "P of Eq. 14, [[px, py], ...]"},
        "steering_to": {"type": "array", "description": "slot each robot steers to (m) or null"},
        "organising": {"type": "array"},
        "has_pattern": {"type": "array"},
        "active": {"type": "array"},
        "speeds": {"type": "array"},
        "target_positions": {"type": "array"},
        "obstacle_positions": {"type": "array"},
        "obstacle_radii": {"type": "array"},
        "pattern_count": {"type": "integer"},
        "new_robot_contacts": {"type": "integer"},
        "new_obstacle_contacts": {"type": "integer"},
        "max_speed_since_last": {"type": "number"},
        "min_clearance_since_last": {"type": ["number", "null"]},
        # issue 10: what the robots believed, beside the truth above
        "estimated_positions": {
            "type": ["array", "null"],
            "description": "each robot's estimate of its own position (m)",
        },
        "estimated_headings": {"type": ["array", "null"], "description": "own heading (rad)"},
        "radio": {
            "type": ["object", "null"],
            "description": "radio messages sent, lost, delayed since the start",
        },
    },
}

TRANSFORMS = ChannelSpec("/tf", "foxglove.FrameTransforms", TRANSFORMS_SCHEMA, encode_transforms)
SCENE = ChannelSpec("/scene", "foxglove.SceneUpdate", SCENE_SCHEMA, encode_scene)
MORPHOGEN = ChannelSpec("/morphogen", "foxglove.Grid", GRID_SCHEMA, encode_grid)
STATE = ChannelSpec("/swarm/state", "ehgrn.SwarmState", STATE_SCHEMA, encode_state)

_NUMBER_OR_NULL = {"type": ["number", "null"]}
METRICS_SCHEMA = {
    "title": "ehgrn.Metrics",
    "description": "the run's metrics at each logged sample (ehgrn.metrics.sample_metrics)",
    "type": "object",
    "properties": {
        "time": {"type": "number", "description": "sim time (s)"},
        "entrapment_ratio": {
            "type": "number",
            "description": "fraction of robots whose nearest target lies in [d_min, d_max]",
        },
        "max_gap_deg": {
            "type": "number",
            "description": "over targets, the largest angular gap (deg) of robots within 2 d_max",
        },
        "caged": {"type": "boolean", "description": "every target's largest gap below 90 deg"},
        "tracking_error": {
            **_NUMBER_OR_NULL,
            "description": "mean distance (m) of the robots to their slots; null: none steer",
        },
        "min_obstacle_clearance": {
            **_NUMBER_OR_NULL,
            "description": "smallest robot-obstacle surface distance (m) since the last sample",
        },
        "pattern_count": {"type": "integer", "description": "distinct patterns held"},
        "robot_contacts": {
            "type": "integer",
            "description": "robot-robot contacts begun since the last sample",
        },
        "max_speed": {
            "type": "number",
            "description": "largest planar robot speed (m/s) since the last sample",
        },
        "min_slot_spacing": {
            **_NUMBER_OR_NULL,
            "description": "smallest slot spacing (m) of a pattern regenerated at this sample",
        },
    },
    "additionalProperties": {"type": ["number", "boolean", "null"]},
}


def metrics_channel(d_min: float, d_max: float) -> ChannelSpec:
    """``/metrics``: the run's metrics over time, for Foxglove's Plot panel."""

    def encode(sample: Sample) -> dict:
        return sample_metrics(metric_row(sample), d_min, d_max)

    return ChannelSpec("/metrics", "ehgrn.Metrics", METRICS_SCHEMA, encode)


#: The channels that need nothing from the scene (``run_channels`` adds ``/metrics``).
CHANNELS: tuple[ChannelSpec, ...] = (TRANSFORMS, SCENE, MORPHOGEN, STATE)


def run_channels(scene: Scene) -> tuple[ChannelSpec, ...]:
    """Every channel of a run of ``scene``, in the order they are written at each sample."""
    requirement = scene.requirement
    return (*CHANNELS, metrics_channel(requirement.d_min, requirement.d_max))
