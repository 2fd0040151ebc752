"""Continuity of regenerated patterns (issue 9, item 2): as an obstacle passes a target, the
pattern regenerated every second turns smoothly around the target, away from the obstacle;
it changes side only while the obstacle covers the target (the scene-only ring bridges it)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from ehgrn.upper.genome import preset
from ehgrn.upper.pattern import generate_patterns

DEFAULT = preset("default")
SPEED = 0.45  # m/s, the family's fastest obstacle


def _pass(miss: float) -> list[tuple[np.ndarray, np.ndarray]]:
    """(obstacle position, slots) once a second while an obstacle drives along y = miss (m)
    past a target at the origin, from x = -9 m to 8.6 m."""
    steps = []
    for time in range(40):
        obstacle = np.array([-9.0 + SPEED * time, miss])
        steps.append((obstacle, generate_patterns([[0.0, 0.0]], [obstacle], DEFAULT, 30).slots))
    return steps


def _median_move(new: np.ndarray, old: np.ndarray) -> float:
    return float(np.median(cKDTree(old).query(new)[0]))


@pytest.mark.slow
@pytest.mark.parametrize("miss", [1.5, 3.0])
def test_a_passing_obstacle_turns_the_pattern_smoothly_without_a_jump(miss):
    steps = _pass(miss)
    bearings = []
    for (_, before), (obstacle, after) in zip(steps, steps[1:], strict=False):
        assert _median_move(after, before) < 0.5  # m per second: no jump across the target
        centroid = after.mean(axis=0)
        if np.linalg.norm(centroid) > 0.2:  # an open arc: it lies away from the obstacle
            assert np.dot(centroid, obstacle) < 0
            bearings.append(np.degrees(np.arctan2(centroid[1], centroid[0])))
    turns = np.abs((np.diff(bearings) + 180.0) % 360.0 - 180.0)
    assert len(bearings) > 10 and turns.max() < 30.0


@pytest.mark.slow
def test_an_obstacle_through_the_target_switches_sides_only_while_it_covers_it():
    steps = _pass(0.0)
    for (_, before), (obstacle, after) in zip(steps, steps[1:], strict=False):
        if _median_move(after, before) >= 0.5:
            assert np.linalg.norm(obstacle) < 1.0
        centroid = after.mean(axis=0)
        if np.linalg.norm(centroid) > 0.2:
            assert np.dot(centroid, obstacle) < 0
    first_open = next(s for o, s in steps if np.linalg.norm(s.mean(axis=0)) > 0.2)
    last_open = next(s for o, s in reversed(steps) if np.linalg.norm(s.mean(axis=0)) > 0.2)
    assert first_open.mean(axis=0)[0] > 0 > last_open.mean(axis=0)[0]  # it did change side
