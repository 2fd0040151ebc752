"""Environment configurations the upper layer is evolved on, and others it never sees.

Each is a set of target and obstacle positions (m). The training set spans one to three
targets, near and far apart, with and without an obstacle on different sides; the held-out
set varies the same factors to values the training never used.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Environment:
    name: str
    targets: tuple[tuple[float, float], ...]
    obstacles: tuple[tuple[float, float], ...] = ()

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "targets": [list(t) for t in self.targets],
            "obstacles": [list(o) for o in self.obstacles],
        }

    @property
    def target_array(self) -> np.ndarray:
        return np.array(self.targets, dtype=float).reshape(-1, 2)

    @property
    def obstacle_array(self) -> np.ndarray:
        return np.array(self.obstacles, dtype=float).reshape(-1, 2)


TRAINING_SET: tuple[Environment, ...] = (
    Environment("one target", ((0.0, 0.0),)),
    Environment("two targets 3 m apart", ((-1.5, 0.0), (1.5, 0.0))),
    Environment("two targets 6 m apart", ((-3.0, 0.0), (3.0, 0.0))),
    Environment("two targets 16 m apart", ((-8.0, 0.0), (8.0, 0.0))),
    Environment("three targets in a triangle", ((-2.0, 0.0), (2.0, 0.0), (0.0, 3.0))),
    Environment("one target, obstacle east 5 m", ((0.0, 0.0),), ((5.0, 0.0),)),
    Environment("one target, obstacle south-west 7 m", ((0.0, 0.0),), ((-5.0, -5.0),)),
    Environment("two targets, obstacle north 4 m", ((-1.5, 0.0), (1.5, 0.0)), ((0.0, 4.0),)),
    Environment("two targets, obstacle west 6 m", ((-1.5, 0.0), (1.5, 0.0)), ((-7.5, 0.0),)),
    Environment(
        "three targets, obstacle south", ((-2.0, 0.0), (2.0, 0.0), (0.0, 3.0)), ((0.0, -5.0),)
    ),
)

HELD_OUT_SET: tuple[Environment, ...] = (
    Environment("two targets 4 m apart", ((-2.0, 0.0), (2.0, 0.0))),
    Environment("two targets 11 m apart", ((-5.5, 0.0), (5.5, 0.0))),
    Environment("three targets in a row 5 m apart", ((-5.0, 0.0), (0.0, 0.0), (5.0, 0.0))),
    Environment("one target, obstacle north-east 4.5 m", ((0.0, 0.0),), ((3.2, 3.2),)),
    Environment("one target, obstacle south 6 m", ((0.0, 0.0),), ((0.0, -6.0),)),
    Environment("two targets, obstacle east 5.5 m", ((-1.5, 0.0), (1.5, 0.0)), ((7.0, 0.0),)),
    Environment("two targets, obstacle south 3.5 m", ((-1.5, 0.0), (1.5, 0.0)), ((0.5, -3.5),)),
    Environment(
        "two targets 10 m apart, obstacle between", ((-5.0, 0.0), (5.0, 0.0)), ((0.0, 1.0),)
    ),
    Environment(
        "three targets, two obstacles",
        ((-2.0, 0.0), (2.0, 0.0), (0.0, 3.0)),
        ((6.0, 1.0), (-6.0, 1.0)),
    ),
    Environment("four targets in a square", ((-2.0, -2.0), (2.0, -2.0), (2.0, 2.0), (-2.0, 2.0))),
)
