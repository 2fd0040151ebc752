"""The compiled sightings (``sim/sensors_kernels.py``), the one-query ``detect_groups`` and
the pose estimates give what the array code they replaced gave (main 3c834c4): the same
sightings in the same order, the same measurements and the same noise draws, with stopped
robots, noise and nothing in reach."""

from itertools import chain

import numpy as np
import pytest
from scipy.spatial import cKDTree

from ehgrn.lower.messages import Detections
from ehgrn.scene import Noise
from ehgrn.sim.sensors import Sensors, _rotate


class _ArraySensors:
    """``Sensors.detect`` and ``Sensors.neighbours`` before the kernels."""

    def __init__(self, noise, neighbour_range, rng):
        self.noise, self.neighbour_range, self.rng = noise, neighbour_range, rng

    def _normal(self, scale, shape):
        return self.rng.normal(0.0, scale, shape) if scale > 0 else np.zeros(shape)

    def detect(self, tree, positions, headings, estimate, objects, reach, active):
        if len(objects) == 0:
            return Detections.none(0)
        hits = tree.query_ball_point(objects, reach)
        items = np.repeat(np.arange(len(objects)), [len(h) for h in hits])
        observers = np.fromiter(chain.from_iterable(hits), dtype=np.int64, count=len(items))
        return self._seen(positions, headings, estimate, active, observers, items, objects)

    def neighbours(self, tree, positions, headings, estimate, active):
        pairs = tree.query_pairs(self.neighbour_range, output_type="ndarray")
        observers = np.concatenate([pairs[:, 0], pairs[:, 1]]).astype(np.int64)
        items = np.concatenate([pairs[:, 1], pairs[:, 0]]).astype(np.int64)
        return self._seen(positions, headings, estimate, active, observers, items, positions)

    def _seen(self, positions, headings, estimate, active, observers, items, objects):
        if not active.all():
            keep = active[observers]
            observers, items = observers[keep], items[keep]
        truth = objects[items]
        offsets = truth - positions[observers]
        if self.noise == Noise():
            measured = estimate.positions[observers] + offsets
        else:
            body = _rotate(offsets, -headings[observers])
            body = body + self._normal(self.noise.sensing, body.shape)
            measured = estimate.positions[observers] + _rotate(body, estimate.headings[observers])
        return Detections(observers, items, measured, len(objects))


def _same(mine: Detections, theirs: Detections) -> None:
    assert mine.count == theirs.count
    for field in ("observers", "items", "positions"):
        got, expected = getattr(mine, field), getattr(theirs, field)
        assert got.dtype == expected.dtype
        assert np.array_equal(got, expected)


@pytest.mark.parametrize("seed", range(3))
@pytest.mark.parametrize("noise", [Noise(), Noise(localisation=0.01, heading=0.02, sensing=0.01)])
def test_sightings_match_the_array_version(seed, noise):
    rng = np.random.default_rng(seed)
    count = 60
    positions = rng.uniform(-1.5, 1.5, (count, 2))
    headings = rng.uniform(-np.pi, np.pi, count)
    tree = cKDTree(positions)
    for active in (np.ones(count, bool), rng.random(count) < 0.7, np.zeros(count, bool)):
        new = Sensors(noise, 1.0, 0.4, np.random.default_rng(seed))
        old = _ArraySensors(noise, 0.4, np.random.default_rng(seed))
        estimate = new.own_pose(positions, headings)
        assert np.array_equal(
            estimate.positions, positions + old._normal(noise.localisation, (count, 2))
        )
        assert np.array_equal(estimate.headings, headings + old._normal(noise.heading, (count,)))
        targets = rng.uniform(-2.0, 2.0, (3, 2))
        targets[1] = [50.0, 50.0]  # out of everyone's reach
        obstacles = rng.uniform(-2.0, 2.0, (2, 2))
        target_reach, obstacle_reach = np.full(3, 1.0), np.array([1.2, 0.3])
        for groups in (
            [(targets, target_reach), (obstacles, obstacle_reach)],
            [(targets[:0], target_reach[:0]), (obstacles, obstacle_reach)],
            [(targets, target_reach), (obstacles[:0], obstacle_reach[:0])],
            [(targets[:0], target_reach[:0])],
        ):
            got = new.detect_groups(tree, positions, headings, estimate, groups, active)
            for mine, (objects, reach) in zip(got, groups, strict=True):
                _same(mine, old.detect(tree, positions, headings, estimate, objects, reach, active))
            (alone,) = groups[:1]
            if len(alone[0]):
                _same(
                    new.detect(tree, positions, headings, estimate, alone[0], 1.0, active),
                    old.detect(tree, positions, headings, estimate, alone[0], 1.0, active),
                )
            _same(
                new.detect(tree, positions, headings, estimate, *alone, active),
                old.detect(tree, positions, headings, estimate, *alone, active),
            )
            _same(
                new.neighbours(tree, positions, headings, estimate, active),
                old.neighbours(tree, positions, headings, estimate, active),
            )
        assert new.rng.bit_generator.state == old.rng.bit_generator.state
