"""The compiled safety-layer loops (``lower/safety_kernels.py``) give bit for bit what the
array code they replaced gave (main 3c834c4): the sightings' tables, the obstacle-velocity
estimates over broken runs of sightings, and the robots near an obstacle."""

import numpy as np
import pytest

from ehgrn.lower.messages import Detections
from ehgrn.lower.safety import ObstacleVelocityEstimator, neighbour_brake
from ehgrn.lower.safety_kernels import near_obstacles, obstacle_tables, scatter_sightings


def _array_scatter(observers, items, positions, robots, obstacles):
    sensed = np.zeros((robots, obstacles, 2))
    visible = np.zeros((robots, obstacles), dtype=bool)
    sensed[observers, items] = positions
    visible[observers, items] = True
    return sensed, visible


def _array_update(history, steps, positions, visible, period):
    """``ObstacleVelocityEstimator.update`` before the kernel, on its own ``history``."""
    slots = len(history)
    now = steps % slots
    history[now] = np.where(visible[..., None], positions, np.nan)
    order = (now - np.arange(1, slots)) % slots
    seen = np.isfinite(history[order, ..., 0])
    lag = np.cumprod(seen, axis=0).sum(axis=0)
    oldest = np.take_along_axis(history[order], np.maximum(lag - 1, 0)[None, ..., None], axis=0)[0]
    velocity = (history[now] - oldest) / (np.maximum(lag, 1)[..., None] * period)
    return np.where(((lag > 0) & visible)[..., None], velocity, 0.0)


def _array_near(positions, sensed, visible, estimates, radii, body, route, cap, gamma, margin):
    offsets = positions[:, None, :] - sensed
    gaps = np.hypot(offsets[..., 0], offsets[..., 1]) - radii - body
    speeds = np.hypot(estimates[..., 0], estimates[..., 1])
    reach = np.maximum(route, (speeds + cap) / gamma)
    return np.flatnonzero(np.any(visible & (gaps < reach + margin), 1))


@pytest.mark.parametrize("seed", range(3))
def test_scattered_sightings_match_with_repeats_and_none(seed):
    rng = np.random.default_rng(seed)
    for robots, obstacles, sightings in ((30, 4, 80), (5, 1, 0), (0, 3, 0)):
        observers = rng.integers(0, max(robots, 1), sightings)
        items = rng.integers(0, obstacles, sightings)
        positions = rng.normal(0.0, 1.0, (sightings, 2))
        positions[::9] = np.nan
        got = scatter_sightings(observers, items, positions, robots, obstacles)
        expected = _array_scatter(observers, items, positions, robots, obstacles)
        for mine, theirs in zip(got, expected, strict=True):
            assert mine.dtype == theirs.dtype
            assert np.array_equal(mine, theirs, equal_nan=True)


@pytest.mark.parametrize("window", [1, 2, 5])
def test_the_estimator_matches_over_broken_runs_of_sightings(window):
    rng = np.random.default_rng(window)
    robots, obstacles = 25, 3
    estimator = ObstacleVelocityEstimator(robots, obstacles, window)
    history = estimator.history.copy()
    positions = rng.normal(0.0, 1.0, (robots, obstacles, 2))
    for step in range(1, 30):
        positions = positions + rng.normal(0.0, 0.01, positions.shape)
        visible = rng.random((robots, obstacles)) < 0.7
        visible[0] = True  # an unbroken run
        visible[1] = step % 3 != 0
        got = estimator.update(positions, visible, 0.05)
        expected = _array_update(history, step, positions, visible, 0.05)
        assert np.array_equal(got, expected)
        assert np.array_equal(estimator.history, history, equal_nan=True)


@pytest.mark.parametrize("seed", range(3))
def test_near_robots_match_with_ties_and_nans(seed):
    rng = np.random.default_rng(seed)
    robots, obstacles = 60, 4
    positions = rng.uniform(-1.0, 1.0, (robots, 2))
    sensed = rng.uniform(-1.0, 1.0, (robots, obstacles, 2))
    visible = rng.random((robots, obstacles)) < 0.6
    estimates = rng.normal(0.0, 0.1, (robots, obstacles, 2))
    estimates[::7, 0] = np.nan
    sensed[5::11, 1] = np.nan
    sensed[3, 0] = positions[3] + [0.3 + 0.02 + 0.1, 0.0]  # a gap exactly at the reach
    visible[3, 0] = True
    estimates[3, 0] = 0.0
    radii = np.array([0.3, 0.1, 0.2, 0.25])
    arguments = (positions, sensed, visible, estimates, radii, 0.02, 0.1, 0.1, 2.0, 0.0)
    assert np.array_equal(near_obstacles(*arguments), _array_near(*arguments))
    empty = (np.zeros((0, 2)), np.zeros((0, 4, 2)), np.zeros((0, 4), bool), np.zeros((0, 4, 2)))
    assert len(near_obstacles(*empty, *arguments[4:])) == 0


def _array_brake(positions, headings, observers, sources, body, margin, gamma, limits):
    """``lower.safety.neighbour_brake`` before the kernel."""
    count = len(positions)
    low = np.full(count, -np.inf) if limits is None else limits[0].copy()
    high = np.full(count, np.inf) if limits is None else limits[1].copy()
    if len(observers) == 0:
        return low, high
    offsets = positions[observers] - sources
    distances = np.maximum(np.hypot(offsets[:, 0], offsets[:, 1]), 1e-9)
    gaps = distances - 2.0 * body - margin
    facing = np.stack([np.cos(headings[observers]), np.sin(headings[observers])], axis=1)
    along = np.einsum("ed,ed->e", offsets / distances[:, None], facing)
    ahead = along < -1e-3
    bound = np.maximum(gamma * gaps[ahead], 0.0) / -along[ahead]
    braked = high.copy()
    with np.errstate(invalid="ignore"):  # NaN limits propagate
        np.minimum.at(braked, observers[ahead], bound)
    return low, np.maximum(braked, np.minimum(low, high))


@pytest.mark.parametrize("seed", range(4))
def test_the_neighbour_brake_matches_the_array_version(seed):
    rng = np.random.default_rng(seed)
    count, pairs = 50, 200
    positions = rng.uniform(-0.3, 0.3, (count, 2))
    headings = rng.uniform(-np.pi, np.pi, count)
    observers = rng.integers(0, count, pairs)
    sources = positions[observers] + rng.normal(0.0, 0.05, (pairs, 2))
    sources[::17] = positions[observers[::17]]  # on top of it: the distance floor
    low = rng.uniform(-0.1, 0.05, count)
    high = low + rng.uniform(-0.05, 0.2, count)
    low[::4], high[::5] = -np.inf, np.inf
    high[::23] = np.nan
    for limits in (None, (low, high)):
        for chosen in (slice(None), slice(0)):
            sighted = Detections(observers[chosen], observers[chosen], sources[chosen], count)
            arguments = (positions, headings)
            got = neighbour_brake(*arguments, sighted, 0.035, 0.01, 2.0, limits)
            expected = _array_brake(
                *arguments, observers[chosen], sources[chosen], 0.035, 0.01, 2.0, limits
            )
            for mine, theirs in zip(got, expected, strict=True):
                assert np.array_equal(mine, theirs, equal_nan=True)


def test_the_obstacle_tables_in_one_call_match_the_array_version():
    rng = np.random.default_rng(7)
    robots, obstacles, window = 30, 2, 3
    history = np.full((window + 1, robots, obstacles, 2), np.nan)
    reference = history.copy()
    radii = np.array([0.3, 0.1])
    for step in range(1, 12):
        sightings = 40
        observers = rng.integers(0, robots, sightings)
        items = rng.integers(0, obstacles, sightings)
        sighted_at = rng.uniform(-1.0, 1.0, (sightings, 2))
        positions = rng.uniform(-1.0, 1.0, (robots, 2))
        arguments = (0.02, 0.1, 0.1, 2.0, 0.01)
        got = obstacle_tables(
            observers, items, sighted_at, history, step % len(history), 0.05, positions, radii,
            *arguments,
        )  # fmt: skip
        sensed, visible = _array_scatter(observers, items, sighted_at, robots, obstacles)
        estimates = _array_update(reference, step, sensed, visible, 0.05)
        near = _array_near(positions, sensed, visible, estimates, radii, *arguments)
        for mine, theirs in zip(got, (sensed, visible, estimates, near), strict=True):
            assert np.array_equal(mine, theirs)
        assert np.array_equal(history, reference, equal_nan=True)
