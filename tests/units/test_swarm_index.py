"""``SwarmIndex``: cKDTree's answers, remembered only while every position stays the same."""

import numpy as np
import pytest
from scipy.spatial import cKDTree

from ehgrn.sim.swarm_index import SwarmIndex


def _swarm(seed: int, count: int = 200) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-5.0, 5.0, (count, 2))


def _same_balls(one, other) -> None:
    assert [list(hits) for hits in one] == [list(hits) for hits in other]


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_answers_are_the_trees_and_repeat_while_nothing_moves(seed):
    positions = _swarm(seed)
    points, radii = _swarm(seed + 10, 5), np.full(5, 1.5)
    tree, index = cKDTree(positions), SwarmIndex()
    for _ in range(3):
        index.update(positions.copy())
        np.testing.assert_array_equal(
            index.query_pairs(0.8), tree.query_pairs(0.8, output_type="ndarray"), strict=True
        )
        _same_balls(index.query_ball_point(points, radii), tree.query_ball_point(points, radii))
    assert index.recalled == 4


def test_one_changed_bit_rebuilds_the_tree():
    positions = _swarm(4)
    index = SwarmIndex().update(positions)
    index.query_pairs(0.8)
    moved = positions.copy()
    moved[7, 1] = np.nextafter(moved[7, 1], np.inf)
    moved[3] = moved[8] + 0.01  # a new close pair
    index.update(moved)
    np.testing.assert_array_equal(
        index.query_pairs(0.8), cKDTree(moved).query_pairs(0.8, output_type="ndarray")
    )
    assert index.recalled == 0


def test_other_radii_and_points_are_other_questions():
    positions = _swarm(5)
    tree, index = cKDTree(positions), SwarmIndex().update(positions)
    for radius in (0.3, 0.9):
        np.testing.assert_array_equal(
            index.query_pairs(radius), tree.query_pairs(radius, output_type="ndarray")
        )
    points = _swarm(6, 3)
    for radius in (0.5, 2.0):
        radii = np.full(3, radius)
        _same_balls(index.query_ball_point(points, radii), tree.query_ball_point(points, radii))
    assert index.recalled == 0


def test_returned_pairs_are_the_callers():
    positions = _swarm(7)
    index = SwarmIndex().update(positions)
    index.query_pairs(0.8)[:] = -1
    np.testing.assert_array_equal(
        index.query_pairs(0.8), cKDTree(positions).query_pairs(0.8, output_type="ndarray")
    )


def test_only_the_latest_ball_answers_are_kept():
    positions = _swarm(8)
    index = SwarmIndex().update(positions)
    radii = np.ones(1)
    first = np.zeros((1, 2))
    index.query_ball_point(first, radii)
    for step in range(1, 6):  # a target on the move
        index.query_ball_point(np.full((1, 2), 0.1 * step), radii)
    index.query_ball_point(first, radii)
    assert index.recalled == 0, "the first answer was let go"
    index.query_ball_point(first, radii)
    assert index.recalled == 1
