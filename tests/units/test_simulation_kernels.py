"""The compiled per-step checks of the simulation (``sim/simulation_kernels.py``) give what
the array code they replaced gave (main 3c834c4), NaNs and empty inputs included."""

import numpy as np
import pytest

from ehgrn.geometry import pairwise_distances
from ehgrn.sim.simulation_kernels import (
    closest_approach,
    diverged,
    largest_speed,
    nearest_gap,
    physics_checks,
    robot_contacts,
)


def _same(mine: float, theirs: float) -> bool:
    return mine == theirs or (np.isnan(mine) and np.isnan(theirs))


@pytest.mark.parametrize("seed", range(3))
def test_divergence_and_the_largest_speed_match(seed):
    rng = np.random.default_rng(seed)
    for count in (0, 1, 7, 50):
        values = rng.normal(0.0, 1.0, count)
        velocity = rng.normal(0.0, 0.1, (count, 2))
        for spoil in (None, np.nan, np.inf):
            if spoil is not None and count:
                values[rng.integers(count)] = spoil
                velocity[rng.integers(count), rng.integers(2)] = spoil
            for warnings in (np.zeros(7, np.int32), np.array([0, 0, 3, 0, 0, 1, 0], np.int32)):
                for indices in (np.array([1, 3]), np.array([0, 2, 6]), np.zeros(0, np.int64)):
                    expected = bool(int(warnings[indices].sum())) or not np.all(np.isfinite(values))
                    assert diverged(warnings, indices, values) == expected
            speeds = np.hypot(velocity[:, 0], velocity[:, 1])
            assert _same(largest_speed(velocity), float(speeds.max(initial=0.0)))
            if count:
                assert _same(largest_speed(velocity), float(speeds.max()))


@pytest.mark.parametrize("seed", range(3))
def test_robot_contacts_match(seed):
    rng = np.random.default_rng(seed)
    shell_to_robot = np.full(40, -1, dtype=np.int64)
    shell_to_robot[rng.choice(40, 15, replace=False)] = np.arange(15)
    for count in (0, 1, 60):
        first, second = rng.integers(0, 40, count), rng.integers(0, 40, count)
        distances = rng.normal(0.0, 0.01, count)
        if count > 1:
            distances[1] = np.nan
        robots_first, robots_second = shell_to_robot[first], shell_to_robot[second]
        robots = (robots_first >= 0) & (robots_second >= 0)
        *got, depth = robot_contacts(first, second, distances, shell_to_robot)
        expected = robots_first[robots], robots_second[robots], distances[robots]
        for mine, theirs in zip(got, expected, strict=True):
            assert mine.dtype == theirs.dtype
            assert np.array_equal(mine, theirs, equal_nan=True)
        assert _same(depth, float(-expected[2].min(initial=0.0)))
        velocity = rng.normal(0.0, 0.1, (15, 2))
        qpos = rng.normal(0.0, 1.0, 30)
        warnings = np.array([0, 0, count % 2, 0, 0, 0, 0], np.int32)
        bad, speed, *robots, deepest = physics_checks(
            warnings, np.array([2, 5]), qpos, velocity, first, second, distances, shell_to_robot
        )
        assert bad == bool(count % 2)
        assert speed == float(np.hypot(velocity[:, 0], velocity[:, 1]).max(initial=0.0))
        for mine, theirs in zip(robots, expected, strict=True):
            assert np.array_equal(mine, theirs, equal_nan=True)
        assert _same(deepest, depth)


@pytest.mark.parametrize("seed", range(3))
def test_the_nearest_gap_matches(seed):
    rng = np.random.default_rng(seed)
    positions = rng.uniform(-1.0, 1.0, (30, 2))
    obstacles = rng.uniform(-1.0, 1.0, (3, 2))
    radii = np.array([0.1, 0.3, 0.05])
    for spoil in (False, True):
        if spoil:
            positions[4, 1] = np.nan
        gaps = pairwise_distances(positions, obstacles) - radii[None] - 0.035
        assert _same(nearest_gap(positions, obstacles, radii, 0.035), float(gaps.min()))
        gap, fastest = closest_approach(positions, obstacles, radii, 0.035, positions)
        assert _same(gap, float(gaps.min()))
        assert _same(fastest, float(np.hypot(positions[:, 0], positions[:, 1]).max()))
