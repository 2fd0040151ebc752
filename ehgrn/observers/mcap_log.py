"""The run log: an MCAP file (chunked, zstd) of JSON messages that open in Foxglove.

Its channels, schemas and encoders are defined once in ``observers/channels.py`` (shared
with the live view and the reader); log time = sim time in integer nanoseconds.

Metadata ``ehgrn.run`` holds the scene text, the parameter set, the start poses, the seed
and the versions of ehgrn and MuJoCo; the scene file is also attached.
"""

from __future__ import annotations

import contextlib
import json
import time
from collections.abc import Sequence
from pathlib import Path
from typing import IO

import mujoco
import numpy as np
from mcap.writer import CompressionType, Writer

from ehgrn import __version__
from ehgrn.observers.channels import ChannelSpec, message_bytes, nanoseconds, run_channels
from ehgrn.samples import Sample

CHUNK_SIZE = 256 * 1024  # bytes: a chunk closes every second or so of wall time
FLUSH_EVERY = 2.0  # s of wall time
ATTACH_SCENE_LIMIT = 1 << 20  # characters: a bigger scene is not attached a second time
END_METADATA = "ehgrn.end"  # metadata written last: complete "true" / "false", sim_time (s)


class McapLogger:
    """Observer that writes the log. Use as a context manager so that ``finish`` always runs.

    ``channels`` defaults to every channel of a run of this scene (``run_channels``)."""

    def __init__(
        self,
        path: str | Path,
        scene_text: str,
        scene_source: str,
        genome: dict,
        start_poses: np.ndarray,
        seed: int,
        channels: Sequence[ChannelSpec] | None = None,
    ) -> None:
        if channels is None:
            from ehgrn.scene import parse_scene

            channels = run_channels(parse_scene(scene_text, scene_source))
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._stream: IO[bytes] = open(self.path, "wb")  # noqa: SIM115 - closed in finish()
        self._writer = Writer(self._stream, chunk_size=CHUNK_SIZE, compression=CompressionType.ZSTD)
        self._writer.start(profile="", library=f"ehgrn {__version__}")
        self._channels = [(spec, self._channel(spec)) for spec in channels]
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
        if len(scene_text) <= ATTACH_SCENE_LIMIT:  # a big scene is kept once, in the metadata
            self._writer.add_attachment(
                0,
                0,
                Path(scene_source).name or "scene.toml",
                "application/toml",
                scene_text.encode(),
            )
        self._stream.flush()  # the metadata reaches the disk before the first sample
        self._last_flush = time.monotonic()
        self._failed = False
        self._finished = False

    def _channel(self, spec: ChannelSpec) -> int:
        schema_id = self._writer.register_schema(spec.schema_name, "jsonschema", spec.schema_text)
        return self._writer.register_channel(spec.topic, "json", schema_id)

    @classmethod
    def of(cls, path: str | Path, simulation, **options) -> McapLogger:
        """The log of ``simulation``'s run: its scene, genome, start poses and seed."""
        scene = simulation.scene
        return cls(
            path,
            scene.text,
            scene.source,
            simulation.genome.to_dict(),
            simulation.start_poses,
            scene.seed,
            **options,
        )

    def __enter__(self) -> McapLogger:
        return self

    def __exit__(self, *_) -> None:
        self.finish()

    # Observer ----------------------------------------------------------------------------
    def start(self, simulation) -> None:
        """Everything the log needs from the run is given to the constructor."""

    def sample(self, sample: Sample) -> None:
        stamp = nanoseconds(sample.time)
        try:
            for spec, channel_id in self._channels:
                message = spec.encode(sample)
                if message is not None:
                    self._writer.add_message(channel_id, stamp, message_bytes(message), stamp)
            if time.monotonic() - self._last_flush > FLUSH_EVERY:
                self._stream.flush()
                self._last_flush = time.monotonic()
        except OSError as error:
            self._failed = True  # a full disk: the file keeps its readable prefix
            raise OSError(error.errno, error.strerror, str(self.path)) from None

    def finish(self, simulation=None) -> None:
        """Close the log: a record ``ehgrn.end`` says whether the run reached its duration
        (``complete``), then the index. After a write failed (a full disk) the file is only
        closed: what reached the disk is a readable prefix."""
        if self._finished:
            return
        self._finished = True
        if self._failed:
            with contextlib.suppress(OSError):
                self._stream.close()
            return
        complete = simulation is not None and (
            simulation.time >= simulation.scene.duration - 0.5 / simulation.scene.rates.control
        )
        sim_time = simulation.time if simulation is not None else float("nan")
        try:
            self._writer.add_metadata(
                END_METADATA, {"complete": str(complete).lower(), "sim_time": f"{sim_time:.9g}"}
            )
            self._writer.finish()
        finally:
            self._stream.close()
