"""PNG snapshots rendered headless with MuJoCo's offscreen renderer (OSMesa or EGL).

A camera above the scene shows the frame ``observers/framing.py`` chose (the targets and
the swarm, like the paper's Figs. 4 and 6); an obstacle or robot outside it is drawn as an
arrow at the frame's edge, pointing at it. Robots (7 cm) would be a pixel or two at that
range, so each carries a marker disc coloured by role; curves and slots are drawn as
markers that are not part of the physics.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from ehgrn.errors import SimulationError
from ehgrn.observers.framing import Frame
from ehgrn.observers.overlay import SNAPSHOT_SIZE, Overlay
from ehgrn.outputs import atomic_path
from ehgrn.sim.arena import BODY_RADIUS

ORGANISING = np.array([0.1, 0.45, 0.9, 1.0], dtype=np.float32)
FOLLOWING = np.array([0.35, 0.75, 0.35, 1.0], dtype=np.float32)
STOPPED = np.array([0.4, 0.4, 0.4, 1.0], dtype=np.float32)
CURVE = np.array([0.95, 0.55, 0.1, 1.0], dtype=np.float32)
SLOT = np.array([0.95, 0.8, 0.1, 1.0], dtype=np.float32)
TARGET = np.array([0.85, 0.1, 0.1, 1.0], dtype=np.float32)
OBSTACLE = np.array([0.2, 0.2, 0.25, 1.0], dtype=np.float32)
ARROW_LENGTH = 0.05  # of the frame's width
ARROW_SECTORS = 16  # robots outside the frame share one arrow per sector of direction


def snapshot_name(time: float) -> str:
    """Contract: ``t{T:06.2f}.png``."""
    return f"t{time:06.2f}.png"


def camera_distance(frame: Frame, fovy_deg: float, aspect: float) -> float:
    """How high (m) a top-down camera of vertical field ``fovy_deg`` sits to show ``frame``."""
    half_height = frame.half_extents(aspect)[1]
    return float(half_height / np.tan(np.radians(fovy_deg) / 2))


def edge_arrows(frame: Frame, aspect: float, points: NDArray) -> list[tuple[NDArray, NDArray]]:
    """(tail, tip) on the frame's edge, pointing from its centre towards each point."""
    half = frame.half_extents(aspect)
    length = ARROW_LENGTH * frame.width
    arrows = []
    for point in np.asarray(points, dtype=float).reshape(-1, 2):
        direction = point - frame.center
        norm = float(np.hypot(*direction))
        if norm == 0:
            continue
        scale = min(half[axis] / abs(direction[axis]) for axis in (0, 1) if direction[axis])
        tip = frame.center + direction * scale - direction / norm * 0.3 * length
        arrows.append((tip - direction / norm * length, tip))
    return arrows


def by_sector(frame: Frame, points: NDArray, sectors: int = ARROW_SECTORS) -> NDArray:
    """The centroid of the points in each sector of direction seen from the frame's centre."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    if not len(points):
        return points
    offsets = points - frame.center
    sector = np.floor((np.arctan2(offsets[:, 1], offsets[:, 0]) + np.pi) / (2 * np.pi) * sectors)
    sector = np.minimum(sector.astype(int), sectors - 1)
    return np.array([points[sector == k].mean(axis=0) for k in np.unique(sector)])


class SnapshotRenderer:
    """Renders one model's frames to PNG files."""

    def __init__(
        self,
        model: mujoco.MjModel,
        width: int = SNAPSHOT_SIZE[0],
        height: int = SNAPSHOT_SIZE[1],
        obstacle_radii: NDArray | None = None,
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
        self.aspect = width / height
        self.obstacle_radii = np.zeros(0) if obstacle_radii is None else obstacle_radii
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self.camera.elevation = -90.0
        self.camera.azimuth = 90.0

    def render(self, data: mujoco.MjData, overlay: Overlay, frame: Frame) -> NDArray:
        distance = camera_distance(frame, self.model.vis.global_.fovy, self.aspect)
        self.camera.lookat[:] = [*frame.center, 0.0]
        self.camera.distance = distance
        marker = max(1.2 * BODY_RADIUS, 0.012 * distance)  # about 10 px whatever the frame
        self.renderer.update_scene(data, camera=self.camera)
        scene = self.renderer.scene
        for curve in overlay.curves:
            for start, end in zip(curve[:-1], curve[1:], strict=True):
                self._line(scene, start, end, CURVE, 0.25 * marker)
        for slot in overlay.slots:
            self._disc(scene, slot, 0.45 * marker, SLOT, 0.04)
        for index, position in enumerate(overlay.positions):
            colour = (
                STOPPED
                if not overlay.active[index]
                else (ORGANISING if overlay.organising[index] else FOLLOWING)
            )
            self._disc(scene, position, marker, colour, 0.08)
        for target in overlay.target_positions:
            self._disc(scene, target, 1.6 * marker, TARGET, 0.06)
        obstacles = overlay.obstacle_positions
        away = frame.outside(obstacles, self.aspect, self.obstacle_radii[: len(obstacles)])
        robots = frame.outside(overlay.positions, self.aspect)
        outside = by_sector(frame, overlay.positions[robots])
        for points, colour in ((obstacles[away], OBSTACLE), (outside, FOLLOWING)):
            for tail, tip in edge_arrows(frame, self.aspect, points):
                self._arrow(scene, tail, tip, colour, 0.35 * marker)
        return self.renderer.render()

    def save(self, data: mujoco.MjData, overlay: Overlay, frame: Frame, path: str | Path) -> None:
        write_png(path, self.render(data, overlay, frame))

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

    def _arrow(self, scene, tail, tip, rgba, width) -> None:
        """A flat arrow seen from above: a shaft and two barbs."""
        along = (tip - tail) / np.hypot(*(tip - tail))
        barb = 0.35 * np.hypot(*(tip - tail))
        for angle in (np.radians(150), np.radians(-150)):
            rotated = np.array(
                [
                    along[0] * np.cos(angle) - along[1] * np.sin(angle),
                    along[0] * np.sin(angle) + along[1] * np.cos(angle),
                ]
            )
            self._line(scene, tip, tip + barb * rotated, rgba, width)
        self._line(scene, tail, tip, rgba, width)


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
