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
from ehgrn.sim.sensors_kernels import hit_sightings, pair_sightings
from ehgrn.sim.swarm_index import SwarmIndex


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
        self._noise_checked: Noise | None = None
        self._no_noise = False

    def _normal(self, scale: float, shape: tuple[int, ...]) -> NDArray:
        return self.rng.normal(0.0, scale, shape) if scale > 0 else np.zeros(shape)

    def own_pose(self, positions: NDArray, headings: NDArray) -> Estimate:
        count, noise = len(positions), self.noise
        return Estimate(
            positions + self._error(noise.localisation, (count, 2)),
            headings + self._error(noise.heading, (count,)),
        )

    def _error(self, scale: float, shape: tuple[int, ...]) -> NDArray | float:
        """``_normal``, or a plain 0.0 (adds as its array of zeros would) without noise."""
        return self._normal(scale, shape) if scale > 0 else 0.0

    def detect(
        self,
        tree: cKDTree | SwarmIndex,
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
        reach = np.broadcast_to(np.asarray(reach, dtype=float), (len(objects),))
        (found,) = self.detect_groups(
            tree, positions, headings, estimate, [(objects, reach)], active
        )
        return found

    def detect_groups(
        self,
        tree: cKDTree | SwarmIndex,
        positions: NDArray,
        headings: NDArray,
        estimate: Estimate,
        groups: list[tuple[NDArray, NDArray]],
        active: NDArray[np.bool_],
    ) -> list[Detections]:
        """``detect`` for each group of ``(objects, reach)`` in turn, with one query of the
        tree for all of them (each object's hits are its own either way)."""
        queried = [group for group in groups if len(group[0])]
        hits = (
            tree.query_ball_point(
                np.concatenate([objects for objects, _ in queried]),
                np.concatenate([reach for _, reach in queried]),
            )
            if queried
            else []
        )
        counts = np.fromiter(map(len, hits), dtype=np.int64, count=len(hits))
        flat = np.fromiter(chain.from_iterable(hits), dtype=np.int64, count=int(counts.sum()))
        found, first_item, first_hit = [], 0, 0
        for objects, _ in groups:
            if len(objects) == 0:
                found.append(Detections.none(0))
                continue
            own = counts[first_item : first_item + len(objects)]
            last_hit = first_hit + int(own.sum())
            sightings = hit_sightings(
                flat[first_hit:last_hit],
                own,
                active,
                self._noiseless(),
                positions,
                estimate.positions,
                objects,
            )
            found.append(self._measured(positions, headings, estimate, sightings, objects))
            first_item, first_hit = first_item + len(objects), last_hit
        return found

    def neighbours(
        self,
        tree: cKDTree | SwarmIndex,
        positions: NDArray,
        headings: NDArray,
        estimate: Estimate,
        active: NDArray[np.bool_],
    ) -> Detections:
        """Robots within r_n of each working robot (stopped ones included: they are still
        there), both directions of every pair."""
        pairs = tree.query_pairs(self.neighbour_range, output_type="ndarray")
        sightings = pair_sightings(pairs, active, self._noiseless(), positions, estimate.positions)
        return self._measured(positions, headings, estimate, sightings, positions)

    def _measured(
        self,
        positions: NDArray,
        headings: NDArray,
        estimate: Estimate,
        sightings: tuple[NDArray[np.int64], NDArray[np.int64], NDArray],
        objects: NDArray,
    ) -> Detections:
        """The (observer, item, noiseless estimate) ``sightings`` of working observers as
        detections, measured with noise if there is any."""
        observers, items, measured = sightings
        if not self._noiseless():
            measured = self._measure(positions, headings, estimate, observers, objects[items])
        return Detections(observers, items, measured, len(objects))

    def _noiseless(self) -> bool:
        """Whether ``noise`` is none at all (compared once per ``noise`` object)."""
        if self._noise_checked is not self.noise:
            self._noise_checked, self._no_noise = self.noise, self.noise == Noise()
        return self._no_noise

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
        body = _rotate(offsets, -headings[observers])
        body = body + self._normal(self.noise.sensing, body.shape)
        return estimate.positions[observers] + _rotate(body, estimate.headings[observers])


def _rotate(vectors: NDArray, angles: NDArray) -> NDArray:
    cos, sin = np.cos(angles), np.sin(angles)
    return np.column_stack(
        [cos * vectors[:, 0] - sin * vectors[:, 1], sin * vectors[:, 0] + cos * vectors[:, 1]]
    )
