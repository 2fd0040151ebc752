"""Replay: the scene rebuilt from a log's metadata, the logged poses played back into the
model, and the same pictures rendered without simulating again."""

from __future__ import annotations

from pathlib import Path

import mujoco

from ehgrn.errors import InputError
from ehgrn.observers.framing import Framer
from ehgrn.observers.log_reader import RunLog, read_log
from ehgrn.observers.overlay import SNAPSHOT_SIZE, Overlay
from ehgrn.observers.render import SnapshotRenderer, snapshot_name
from ehgrn.outputs import atomic_path
from ehgrn.sim.arena import allocate_data, build_arena


class Replayer:
    def __init__(self, log: RunLog, size: tuple[int, int] = SNAPSHOT_SIZE) -> None:
        self.log = log
        self.arena = build_arena(log.scene, log.start_poses, visual=True)
        self.data = allocate_data(self.arena.model, log.scene.source)
        self.size = size
        self.renderer = SnapshotRenderer(self.arena.model, *size, log.scene.obstacle_radii)

    def framer(self) -> Framer:
        """A fresh framer: fed the log's overlays in order, it frames them as the run did."""
        return Framer(self.log.scene, self.log.start_poses, self.size[0] / self.size[1])

    def __enter__(self) -> Replayer:
        return self

    def __exit__(self, *_) -> None:
        self.renderer.close()

    def pose(self, overlay: Overlay) -> None:
        """Put robots, targets and obstacles where the log says they were."""
        arena, data = self.arena, self.data
        arena.set_poses(data.qpos, overlay.positions, overlay.headings)
        if len(arena.target_mocap):
            data.mocap_pos[arena.target_mocap, :2] = overlay.target_positions
        if len(arena.obstacle_mocap):
            data.mocap_pos[arena.obstacle_mocap, :2] = overlay.obstacle_positions
        mujoco.mj_forward(arena.model, data)

    def snapshots(self, times: list[float], directory: str | Path) -> list[Path]:
        """The snapshot at each time: the first logged state at or after it, or the last."""
        framer, pending, written = self.framer(), sorted(times), {}
        overlay = frame = None
        for overlay in self.log.overlays():
            frame = framer.update(overlay)
            while pending and overlay.time >= pending[0] - 1e-6:
                time = pending.pop(0)
                written[time] = self._save(overlay, frame, time, directory)
            if not pending:
                break
        for time in pending:
            written[time] = self._save(overlay, frame, time, directory)
        return [written[time] for time in times]

    def _save(self, overlay: Overlay, frame, time: float, directory: str | Path) -> Path:
        self.pose(overlay)
        path = Path(directory) / snapshot_name(time)
        self.renderer.save(self.data, overlay, frame, path)
        return path

    def video(self, path: str | Path, fps: float | None = None) -> int:
        """Every logged state as one frame of an MP4 (needs the ``video`` extra)."""
        try:
            import imageio.v2 as imageio
        except ImportError:
            raise InputError(
                str(path), "--video", "needs imageio: pip install 'ehgrn[video]'"
            ) from None
        rate = fps or self.log.scene.rates.log
        frames = 0
        with atomic_path(path) as temporary:
            writer = imageio.get_writer(
                temporary, format="FFMPEG", fps=rate, codec="libx264", macro_block_size=8
            )
            try:
                framer = self.framer()
                for overlay in self.log.overlays():
                    self.pose(overlay)
                    frame = framer.update(overlay)
                    writer.append_data(self.renderer.render(self.data, overlay, frame))
                    frames += 1
            finally:
                writer.close()
        return frames


def replay(
    log_path: str | Path,
    snapshot_times: list[float],
    snapshot_dir: str | Path,
    video_path: str | Path | None = None,
    size: tuple[int, int] = SNAPSHOT_SIZE,
) -> list[Path]:
    log = read_log(log_path)
    end = float(log.states[-1]["time"])
    beyond = [t for t in snapshot_times if t > end + 1e-6]
    if beyond:
        raise InputError(
            str(log_path),
            "--snapshots",
            f"{beyond[0]:g} s is past the log's last state ({end:g} s)",
        )
    with Replayer(log, size) as replayer:
        written = replayer.snapshots(snapshot_times, snapshot_dir)
        if video_path:
            replayer.video(video_path)
            written.append(Path(video_path))
    return written
