"""What a snapshot frames: the targets and the swarm (robots and pattern), not every path.

Three rules, chosen per run by ``Framer``:

- ``[view] center, width`` in the scene: that frame, always;
- motion known in advance (static or path targets): one fixed frame for the whole run, so
  a series of snapshots compares like the paper's figures. It holds every target position
  over the run grown by where the converged robots sit (``ring_radius``), every obstacle
  position that comes within d_obs_min of them, and the start poses unless they would
  shrink the converged swarm below ``MIN_SWARM_SHARE`` of the width;
- otherwise (targets that flee, see ``motion_known_in_advance``): a frame that follows the
  robots, targets, pattern and the obstacles within d_obs_min of a robot, smoothed over
  ``FOLLOW_TIME`` s of sim time.

Whatever lies outside the frame is drawn at its edge as an arrow (``render.py``).
Pure numpy: the same frames come from a run (``snapshots.py``) and from its log
(``replay.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ehgrn.observers.overlay import Overlay

MARGIN = 0.5  # m, around everything framed (at most half the ring radius, for small scenes)
MIN_SWARM_SHARE = 0.35  # the converged swarm's least share of the width when the spawn is in
FOLLOW_TIME = 2.0  # s, time constant of a following frame
FIXED_SAMPLES = 121  # instants of the run at which a fixed frame checks the targets


@dataclass(frozen=True, eq=False)
class Frame:
    """The ground rectangle a snapshot shows: its centre (m) and horizontal width (m)."""

    center: NDArray  # (2,)
    width: float

    def half_extents(self, aspect: float) -> NDArray:
        """Half width and half height (m) for a picture of ``aspect`` = width / height."""
        return np.array([self.width / 2, self.width / aspect / 2])

    def outside(self, points: NDArray, aspect: float, radius: NDArray | float = 0.0) -> NDArray:
        """Which points (discs of ``radius``) lie wholly outside the frame."""
        offset = np.abs(np.asarray(points, dtype=float).reshape(-1, 2) - self.center)
        reach = self.half_extents(aspect) + np.asarray(radius, dtype=float).reshape(-1, 1)
        return np.any(offset > reach, axis=1)


def frame_around(points: NDArray, aspect: float, margin: float = MARGIN) -> Frame:
    """The smallest frame of this aspect that holds every point with ``margin`` (m)."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    low, high = points.min(axis=0) - margin, points.max(axis=0) + margin
    width = max(high[0] - low[0], (high[1] - low[1]) * aspect)
    return Frame((low + high) / 2, float(width))


def motion_known_in_advance(scene) -> bool:
    """False when a target may flee (contract section 5, ``[[targets]] evade``, read from
    ``scene.evade``, one entry or None per target): its path then depends on the robots,
    and the frame must follow. The one place that asks."""
    return all(evade is None for evade in getattr(scene, "evade", ()))


def ring_radius(scene) -> float:
    """How far (m) from its targets a converged swarm sits: in the inner half of the band
    (d_min + a quarter of the band; the shipped scenes' final patterns reach 2.46 m with
    d_min = 2, d_max = 4, docs/model.md), or further if that ring is too short to space
    every robot by r_n. Robots further out, on their way in, are drawn at the frame's edge."""
    requirement = scene.requirement
    spaced = scene.robot_count * scene.neighbourhood_radius / (2 * math.pi)
    return max(requirement.d_min + (requirement.d_max - requirement.d_min) / 4, spaced)


def margin(scene) -> float:
    """The margin (m) around a frame's content: ``MARGIN``, or half the ring radius if less."""
    return min(MARGIN, ring_radius(scene) / 2)


def _disc_extremes(centres: NDArray, radius: NDArray | float) -> NDArray:
    """The four axis extremes of every disc, as points."""
    centres = np.asarray(centres, dtype=float).reshape(-1, 2)
    radius = np.asarray(radius, dtype=float).reshape(-1, 1)
    steps = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    return (centres[:, None, :] + radius[:, None, :] * steps[None]).reshape(-1, 2)


def _run_times(scene) -> NDArray:
    times = [np.linspace(0.0, scene.duration, FIXED_SAMPLES)]
    for trajectory in scene.targets + tuple(o.trajectory for o in scene.obstacles):
        times.append(
            trajectory.times[(trajectory.times >= 0) & (trajectory.times <= scene.duration)]
        )
    return np.unique(np.concatenate(times))


def fixed_frame(scene, start_poses: NDArray, aspect: float) -> Frame:
    """One frame for a whole run whose targets move as the scene says (see module doc)."""
    reach = ring_radius(scene)
    closeness = reach + scene.requirement.d_obs_min
    swarm, close = [], []
    for time in _run_times(scene):
        targets = scene.target_positions(time)
        swarm.append(_disc_extremes(targets, reach))
        obstacles = scene.obstacle_positions(time)
        if len(obstacles):
            gaps = np.linalg.norm(obstacles[:, None, :] - targets[None], axis=2).min(axis=1)
            near = gaps <= closeness
            close.append(_disc_extremes(obstacles[near], scene.obstacle_radii[near]))
    core = np.vstack(swarm)
    room = margin(scene)
    frame = frame_around(np.vstack([core, *close]), aspect, room)
    with_spawn = frame_around(np.vstack([core, *close, start_poses[:, :2]]), aspect, room)
    converged_width = max(np.ptp(swarm_part[:, 0]) for swarm_part in swarm)
    return with_spawn if converged_width >= MIN_SWARM_SHARE * with_spawn.width else frame


def _followed_points(overlay: Overlay, d_obs_min: float, radii: NDArray) -> NDArray:
    robots = overlay.positions[overlay.active] if overlay.active.any() else overlay.positions
    parts = [robots, overlay.target_positions, overlay.slots, *overlay.curves]
    obstacles = overlay.obstacle_positions
    if len(obstacles) and len(robots):
        gaps = np.linalg.norm(obstacles[:, None, :] - robots[None], axis=2).min(axis=1)
        near = gaps - radii <= d_obs_min
        parts.append(_disc_extremes(obstacles[near], radii[near]))
    return np.vstack([np.asarray(p, dtype=float).reshape(-1, 2) for p in parts])


class Framer:
    """The frame of each snapshot of a run, fed every overlay of the run in time order."""

    def __init__(self, scene, start_poses: NDArray, aspect: float) -> None:
        self.scene, self.aspect = scene, aspect
        self.radii = scene.obstacle_radii
        self.frame: Frame | None = None
        self.fixed = True
        self._time: float | None = None
        view = getattr(scene, "view", None)
        if view is not None and view.width is not None:
            self.frame = Frame(np.array(view.center, dtype=float), float(view.width))
        elif motion_known_in_advance(scene):
            self.frame = fixed_frame(scene, np.asarray(start_poses), aspect)
        else:
            self.fixed = False

    def update(self, overlay: Overlay) -> Frame:
        """The frame at this overlay's time."""
        if self.fixed:
            return self.frame
        points = _followed_points(overlay, self.scene.requirement.d_obs_min, self.radii)
        room = margin(self.scene)
        least = 2 * (self.scene.requirement.d_max + room)
        wanted = frame_around(points, self.aspect, room)
        wanted = Frame(wanted.center, max(wanted.width, least))
        if self.frame is None or self._time is None:
            self.frame = wanted
        else:
            share = 1.0 - math.exp(-max(overlay.time - self._time, 0.0) / FOLLOW_TIME)
            self.frame = Frame(
                self.frame.center + share * (wanted.center - self.frame.center),
                self.frame.width + share * (wanted.width - self.frame.width),
            )
        self._time = overlay.time
        return self.frame
