"""The run log: an MCAP file (chunked, zstd) of JSON messages that open in Foxglove.

Channels (log time = sim time in integer nanoseconds):

- ``/tf`` foxglove.FrameTransforms: every robot's pose in ``world``;
- ``/scene`` foxglove.SceneUpdate: robots, targets, obstacles, pattern curves and slots;
- ``/morphogen`` foxglove.Grid: the morphogen field M (cells of at most 0.2 m), when the
  upper layer regenerates;
- ``/swarm/state`` ehgrn.SwarmState: per-robot lower-layer state (G, P, role, slot) and the
  bookkeeping that metrics need, so that ``ehgrn metrics`` recomputes them from the log.

Metadata ``ehgrn.run`` holds the scene text, the parameter set, the start poses, the seed
and the versions of ehgrn and MuJoCo; the scene file is also attached.
"""

from __future__ import annotations

import base64
import json
import time
from pathlib import Path
from typing import IO

import mujoco
import numpy as np
import orjson
from mcap.writer import CompressionType, Writer

from ehgrn import __version__
from ehgrn.samples import Sample
from ehgrn.sim.arena import BODY_HEIGHT, BODY_RADIUS

_NUMPY = orjson.OPT_SERIALIZE_NUMPY
CHUNK_SIZE = 256 * 1024  # bytes: a chunk closes every second or so of wall time
FLUSH_EVERY = 2.0  # s of wall time
GRID_CELL = 0.2  # m, the coarsest cell of the logged morphogen field

#: Schemas registered for the Foxglove channels. Foxglove knows these messages by name; the
#: schema text only needs to say what JSON cannot: which strings are base64 bytes. The
#: published schemas (npm @foxglove/schemas) validate every message in the tests.
FOXGLOVE_SCHEMAS = {
    "/tf": {"title": "foxglove.FrameTransforms", "type": "object"},
    "/scene": {"title": "foxglove.SceneUpdate", "type": "object"},
    "/morphogen": {
        "title": "foxglove.Grid",
        "type": "object",
        "properties": {"data": {"type": "string", "contentEncoding": "base64"}},
    },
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
        "max_speed_since_last": {"type": "number"},
        "min_clearance_since_last": {"type": ["number", "null"]},
        "new_obstacle_contacts": {"type": "integer"},
    },
}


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


class McapLogger:
    """Observer that writes the log. Use as a context manager so that ``finish`` always runs."""

    def __init__(
        self,
        path: str | Path,
        scene_text: str,
        scene_source: str,
        genome: dict,
        start_poses: np.ndarray,
        seed: int,
    ) -> None:
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._stream: IO[bytes] = open(self.path, "wb")  # noqa: SIM115 - closed in finish()
        self._writer = Writer(self._stream, chunk_size=CHUNK_SIZE, compression=CompressionType.ZSTD)
        self._writer.start(profile="", library=f"ehgrn {__version__}")
        self._channels = {}
        for topic, schema in FOXGLOVE_SCHEMAS.items():
            self._channels[topic] = self._channel(topic, schema["title"], schema)
        self._channels["/swarm/state"] = self._channel(
            "/swarm/state", "ehgrn.SwarmState", STATE_SCHEMA
        )
        self._writer.add_metadata(
            "ehgrn.run",
            {
                "scene_text": scene_text,
                "scene_source": scene_source,
                "params": json.dumps(genome),
                "start_poses": json.dumps(start_poses.tolist()),
                "seed": str(seed),
                "ehgrn_version": __version__,
                "mujoco_version": mujoco.__version__,
            },
        )
        self._writer.add_attachment(
            0, 0, Path(scene_source).name or "scene.toml", "application/toml", scene_text.encode()
        )
        self._last_flush = time.monotonic()
        self._finished = False

    def _channel(self, topic: str, name: str, schema: dict) -> int:
        schema_id = self._writer.register_schema(name, "jsonschema", json.dumps(schema).encode())
        return self._writer.register_channel(topic, "json", schema_id)

    def __enter__(self) -> McapLogger:
        return self

    def __exit__(self, *_) -> None:
        self.finish()

    def _write(self, topic: str, at: float, message: dict) -> None:
        stamp = nanoseconds(at)
        self._writer.add_message(
            self._channels[topic], stamp, orjson.dumps(message, option=_NUMPY), stamp
        )

    # Observer ----------------------------------------------------------------------------
    def start(self, simulation) -> None:
        """Everything the log needs from the run is given to the constructor."""

    def sample(self, sample: Sample) -> None:
        stamp = _stamp(sample.time)
        self._write(
            "/tf",
            sample.time,
            {
                "transforms": [
                    {
                        "timestamp": stamp,
                        "parent_frame_id": "world",
                        "child_frame_id": f"robot{i}",
                        "translation": _point(x, y),
                        "rotation": _yaw(h),
                    }
                    for i, ((x, y), h) in enumerate(
                        zip(sample.positions, sample.headings, strict=True)
                    )
                ]
            },
        )
        self._write("/scene", sample.time, {"deletions": [], "entities": self._entities(sample)})
        if sample.pattern is not None:
            self._write("/morphogen", sample.time, self._grid(sample))
        self._write("/swarm/state", sample.time, self._state(sample))
        if time.monotonic() - self._last_flush > FLUSH_EVERY:
            self._stream.flush()
            self._last_flush = time.monotonic()

    def finish(self, simulation=None) -> None:
        if self._finished:
            return
        self._finished = True
        self._writer.finish()
        self._stream.close()

    # Messages ----------------------------------------------------------------------------
    def _entities(self, sample: Sample) -> list[dict]:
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

    def _grid(self, sample: Sample) -> dict:
        """M on cells of at most ``GRID_CELL`` m: every k-th cell of the upper layer's grid."""
        field = sample.pattern
        grid = field.grid
        stride = max(1, int(GRID_CELL / grid.resolution + 1e-9))
        values = np.ascontiguousarray(field.morphogen[::stride, ::stride], dtype="<f4")
        cell = grid.resolution * stride
        return {
            "timestamp": _stamp(sample.time),
            "frame_id": "world",
            "pose": {
                "position": _point(
                    grid.x0 - grid.resolution / 2, grid.y0 - grid.resolution / 2, -0.01
                ),
                "orientation": _yaw(0),
            },
            "column_count": values.shape[1],
            "cell_size": {"x": cell, "y": cell},
            "row_stride": 4 * values.shape[1],
            "cell_stride": 4,
            "fields": [{"name": "morphogen", "offset": 0, "type": 7}],
            "data": base64.b64encode(values.tobytes()).decode(),
        }

    @staticmethod
    def _state(sample: Sample) -> dict:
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
            "max_speed_since_last": sample.max_speed_since_last,
            "min_clearance_since_last": sample.min_clearance_since_last,
            "new_obstacle_contacts": sample.new_obstacle_contacts,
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
