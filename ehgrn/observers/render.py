"""PNG snapshots rendered headless with MuJoCo's offscreen renderer (OSMesa or EGL).

A camera above the scene frames the robots, targets, obstacles and the current pattern,
like the paper's Figs. 4 and 6. Robots (7 cm) would be a pixel or two at that range, so
each carries a marker disc coloured by role; curves and slots are drawn as markers that
are not part of the physics.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from ehgrn.errors import SimulationError
from ehgrn.observers.overlay import SNAPSHOT_SIZE, Overlay
from ehgrn.outputs import atomic_path

ORGANISING = np.array([0.1, 0.45, 0.9, 1.0], dtype=np.float32)
FOLLOWING = np.array([0.35, 0.75, 0.35, 1.0], dtype=np.float32)
STOPPED = np.array([0.4, 0.4, 0.4, 1.0], dtype=np.float32)
CURVE = np.array([0.95, 0.55, 0.1, 1.0], dtype=np.float32)
SLOT = np.array([0.95, 0.8, 0.1, 1.0], dtype=np.float32)
TARGET = np.array([0.85, 0.1, 0.1, 1.0], dtype=np.float32)


def snapshot_name(time: float) -> str:
    """Contract: ``t{T:06.2f}.png``."""
    return f"t{time:06.2f}.png"


def frame_camera(points: NDArray, fovy_deg: float, aspect: float, margin: float = 3.0):
    """A top-down camera (lookat, distance) that holds every point with ``margin`` (m)."""
    low, high = points.min(axis=0) - margin, points.max(axis=0) + margin
    half_height = max((high[1] - low[1]) / 2, (high[0] - low[0]) / 2 / aspect)
    distance = half_height / np.tan(np.radians(fovy_deg) / 2)
    return np.array([*(low + high) / 2, 0.0]), float(distance)


class SnapshotRenderer:
    """Renders one model's frames to PNG files."""

    def __init__(
        self,
        model: mujoco.MjModel,
        framing_points: NDArray,
        width: int = SNAPSHOT_SIZE[0],
        height: int = SNAPSHOT_SIZE[1],
    ) -> None:
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        try:
            self.renderer = mujoco.Renderer(model, height=height, width=width)
        except Exception as error:  # noqa: BLE001 - any GL failure means no snapshots
            raise SimulationError(
                f"offscreen rendering failed ({error}); install libosmesa6 or an EGL driver"
            ) from None
        self.model = model
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        lookat, distance = frame_camera(framing_points, model.vis.global_.fovy, width / height)
        self.camera.lookat[:] = lookat
        self.camera.distance = distance
        self.camera.elevation = -90.0
        self.camera.azimuth = 90.0
        self.marker_radius = max(0.15, distance * 0.009)

    def render(self, data: mujoco.MjData, overlay: Overlay) -> NDArray:
        self.renderer.update_scene(data, camera=self.camera)
        scene = self.renderer.scene
        for curve in overlay.curves:
            for start, end in zip(curve[:-1], curve[1:], strict=True):
                self._line(scene, start, end, CURVE, 0.25 * self.marker_radius)
        for slot in overlay.slots:
            self._disc(scene, slot, 0.45 * self.marker_radius, SLOT, 0.04)
        for index, position in enumerate(overlay.positions):
            colour = (
                STOPPED
                if not overlay.active[index]
                else (ORGANISING if overlay.organising[index] else FOLLOWING)
            )
            self._disc(scene, position, self.marker_radius, colour, 0.08)
        for target in overlay.target_positions:
            self._disc(scene, target, 1.6 * self.marker_radius, TARGET, 0.06)
        return self.renderer.render()

    def save(self, data: mujoco.MjData, overlay: Overlay, path: str | Path) -> None:
        pixels = self.render(data, overlay)
        write_png(path, pixels)

    def close(self) -> None:
        self.renderer.close()

    @staticmethod
    def _room(scene: mujoco.MjvScene) -> bool:
        return scene.ngeom < scene.maxgeom

    def _disc(self, scene, position, radius, rgba, height) -> None:
        if not self._room(scene):
            return
        mujoco.mjv_initGeom(
            scene.geoms[scene.ngeom],
            mujoco.mjtGeom.mjGEOM_CYLINDER,
            np.array([radius, 0.005, 0.0]),
            np.array([position[0], position[1], height]),
            np.eye(3).ravel(),
            rgba,
        )
        _flat(scene.geoms[scene.ngeom])
        scene.ngeom += 1

    def _line(self, scene, start, end, rgba, width) -> None:
        if not self._room(scene):
            return
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(
            geom, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.eye(3).ravel(), rgba
        )
        mujoco.mjv_connector(
            geom,
            mujoco.mjtGeom.mjGEOM_CAPSULE,
            width,
            np.array([start[0], start[1], 0.03]),
            np.array([end[0], end[1], 0.03]),
        )
        _flat(geom)
        scene.ngeom += 1


def _flat(geom: mujoco.MjvGeom) -> None:
    """Markers show their own colour whatever the lighting."""
    geom.emission = 0.6
    geom.specular = 0.0
    geom.shininess = 0.0


def write_png(path: str | Path, pixels: NDArray) -> None:
    """Write an (H, W, 3) uint8 image as PNG with the standard library alone."""
    import struct
    import zlib

    height, width, _ = pixels.shape
    raw = b"".join(b"\x00" + pixels[row].tobytes() for row in range(height))

    def chunk(kind: bytes, body: bytes) -> bytes:
        return (
            struct.pack(">I", len(body))
            + kind
            + body
            + struct.pack(">I", zlib.crc32(kind + body) & 0xFFFFFFFF)
        )

    header = struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0)
    png = (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", header)
        + chunk(b"IDAT", zlib.compress(raw, 6))
        + chunk(b"IEND", b"")
    )
    with atomic_path(path) as temporary:
        temporary.write_bytes(png)
