"""Targets as part of the world: they follow their paths, or flee (``evade``).

A fleeing target looks at the robots within its ``range`` (true positions: the world, not a
robot, moves it). Once any is there it flees for good (its path is ignored from then on):
each control step it moves at ``speed`` toward the middle of the largest angular gap between
those robots (straight away from a single robot), and stands while none is within range.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from ehgrn.scene import Scene


def escape_direction(target: NDArray, robots: NDArray) -> NDArray:
    """Unit vector from ``target`` (2,) through the largest angular gap of ``robots`` (K, 2)."""
    offsets = robots - target
    angles = np.sort(np.arctan2(offsets[:, 1], offsets[:, 0]))
    if len(angles) == 1:
        heading = angles[0] + np.pi
    else:
        gaps = np.diff(np.concatenate([angles, [angles[0] + 2 * np.pi]]))
        widest = int(np.argmax(gaps))
        heading = angles[widest] + 0.5 * gaps[widest]
    return np.array([np.cos(heading), np.sin(heading)])


class TargetMotion:
    """The targets' true positions through a run."""

    def __init__(self, scene: Scene) -> None:
        self.scene = scene
        self.evade = scene.evade or (None,) * len(scene.targets)
        self.reset()

    def reset(self) -> None:
        self.fleeing = np.zeros(len(self.scene.targets), dtype=bool)
        self.positions = np.array(self.scene.target_positions(0.0), dtype=float)

    @cached_property
    def static(self) -> bool:
        """Whether the targets never move (then a step would write the same positions)."""
        return not any(self.evade) and all(len(t.times) == 1 for t in self.scene.targets)

    def step(self, time: float, period: float, robots: NDArray, active: NDArray) -> None:
        """Advance to ``time`` (s) over one control ``period`` (s) given the robots' truth."""
        if self.static:
            return
        planned = self.scene.target_positions(time)
        tree = cKDTree(robots[active]) if any(self.evade) and active.any() else None
        for index, evade in enumerate(self.evade):
            if evade is None or tree is None:
                if not self.fleeing[index]:
                    self.positions[index] = planned[index]
                continue
            near = tree.query_ball_point(self.positions[index], evade.range)
            if near:
                self.fleeing[index] = True
                direction = escape_direction(self.positions[index], robots[active][near])
                self.positions[index] = self.positions[index] + evade.speed * period * direction
            elif not self.fleeing[index]:
                self.positions[index] = planned[index]
