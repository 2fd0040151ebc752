"""Replay: the scene rebuilt from a log's metadata, the logged poses played back into the
model, and the same pictures rendered without simulating again."""

from __future__ import annotations

from pathlib import Path

import mujoco

from ehgrn.errors import InputError
from ehgrn.observers.log_reader import RunLog, read_log
from ehgrn.observers.overlay import SNAPSHOT_SIZE, Overlay
from ehgrn.observers.render import SnapshotRenderer, snapshot_name
from ehgrn.observers.snapshots import framing_points
from ehgrn.outputs import atomic_path
from ehgrn.sim.arena import build_arena


class Replayer:
    def __init__(self, log: RunLog, size: tuple[int, int] = SNAPSHOT_SIZE) -> None:
        self.log = log
        self.arena = build_arena(log.scene, log.start_poses, visual=True)
        self.data = mujoco.MjData(self.arena.model)
        self.renderer = SnapshotRenderer(
            self.arena.model, framing_points(log.scene, log.start_poses), *size
        )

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

    def snapshot(self, time: float, directory: str | Path) -> Path:
        overlay = self.log.overlay_at(time)
        self.pose(overlay)
        path = Path(directory) / snapshot_name(time)
        self.renderer.save(self.data, overlay, path)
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
                for overlay in self.log.overlays():
                    self.pose(overlay)
                    writer.append_data(self.renderer.render(self.data, overlay))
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
    with Replayer(read_log(log_path), size) as replayer:
        written = [replayer.snapshot(time, snapshot_dir) for time in snapshot_times]
        if video_path:
            replayer.video(video_path)
            written.append(Path(video_path))
    return written
