"""Sensors: truth in, estimates out (the only place that draws sensing noise).

Each control step every robot gets an estimate of its own pose (the true pose plus Gaussian
localisation and heading errors, drawn afresh each step: a global localisation system such
as an overhead tracker) and detections of the targets, obstacles (by their surface) and
robots within reach. A detection is measured in the robot's body frame with Gaussian
error ``sensing`` per axis and turned into a world-frame estimate through the robot's
*estimated* pose, so localisation error and sensing error both reach the estimate.
Neighbour queries use a KD-tree: no N x N array.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import chain

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from ehgrn.lower.messages import Detections
from ehgrn.scene import Noise


@dataclass(frozen=True)
class Estimate:
    """Every robot's own pose estimate: positions (N, 2, m), headings (N,, rad)."""

    positions: NDArray
    headings: NDArray


class Sensors:
    """The swarm's sensors, with noise drawn from ``rng`` (seeded by the scene's seed)."""

    def __init__(
        self,
        noise: Noise,
        sensing_range: float,
        neighbour_range: float,
        rng: np.random.Generator,
    ) -> None:
        self.noise, self.sensing_range, self.neighbour_range = noise, sensing_range, neighbour_range
        self.rng = rng

    def _normal(self, scale: float, shape: tuple[int, ...]) -> NDArray:
        return self.rng.normal(0.0, scale, shape) if scale > 0 else np.zeros(shape)

    def own_pose(self, positions: NDArray, headings: NDArray) -> Estimate:
        count = len(positions)
        return Estimate(
            positions + self._normal(self.noise.localisation, (count, 2)),
            headings + self._normal(self.noise.heading, (count,)),
        )

    def detect(
        self,
        tree: cKDTree,
        positions: NDArray,
        headings: NDArray,
        estimate: Estimate,
        objects: NDArray,
        reach: NDArray,
        active: NDArray[np.bool_],
    ) -> Detections:
        """Which working robots see each object within ``reach`` (per object, m), and where.

        ``positions``/``headings`` are the truth, ``estimate`` the robots' own estimates.
        """
        if len(objects) == 0:
            return Detections.none(0)
        hits = tree.query_ball_point(objects, reach)
        items = np.repeat(np.arange(len(objects)), [len(h) for h in hits])
        observers = np.fromiter(chain.from_iterable(hits), dtype=np.int64, count=len(items))
        return self._seen_by_working(
            positions, headings, estimate, active, observers, items, objects
        )

    def neighbours(
        self,
        tree: cKDTree,
        positions: NDArray,
        headings: NDArray,
        estimate: Estimate,
        active: NDArray[np.bool_],
    ) -> Detections:
        """Robots within r_n of each working robot (stopped ones included: they are still
        there), both directions of every pair."""
        pairs = tree.query_pairs(self.neighbour_range, output_type="ndarray")
        observers = np.concatenate([pairs[:, 0], pairs[:, 1]]).astype(np.int64)
        items = np.concatenate([pairs[:, 1], pairs[:, 0]]).astype(np.int64)
        return self._seen_by_working(
            positions, headings, estimate, active, observers, items, positions
        )

    def _seen_by_working(
        self,
        positions: NDArray,
        headings: NDArray,
        estimate: Estimate,
        active: NDArray[np.bool_],
        observers: NDArray[np.int64],
        items: NDArray[np.int64],
        objects: NDArray,
    ) -> Detections:
        """The (observer, item) sightings of working observers, with their measurements."""
        if not active.all():
            keep = active[observers]
            observers, items = observers[keep], items[keep]
        return Detections(
            observers,
            items,
            self._measure(positions, headings, estimate, observers, objects[items]),
            len(objects),
        )

    def _measure(
        self,
        positions: NDArray,
        headings: NDArray,
        estimate: Estimate,
        observers: NDArray[np.int64],
        truth: NDArray,
    ) -> NDArray:
        """World-frame estimates of ``truth`` (E, 2) seen by ``observers`` (E,)."""
        offsets = truth - positions[observers]
        if self.noise == Noise():
            return estimate.positions[observers] + offsets
        body = _rotate(offsets, -headings[observers])
        body = body + self._normal(self.noise.sensing, body.shape)
        return estimate.positions[observers] + _rotate(body, estimate.headings[observers])


def _rotate(vectors: NDArray, angles: NDArray) -> NDArray:
    cos, sin = np.cos(angles), np.sin(angles)
    return np.column_stack(
        [cos * vectors[:, 0] - sin * vectors[:, 1], sin * vectors[:, 0] + cos * vectors[:, 1]]
    )
