"""The compiled GRN (``lower/grn_kernels.py``) gives bit for bit what the array code it
replaced gave (main 3c834c4): Eqs. 13-14 with and without slots, D of Eqs. 15-16 over
robots and obstacles with repeated observers, coincident sources and none at all."""

import numpy as np
import pytest

from ehgrn.lower.grn import LowerLayerOptions, diffusion, grn_step
from ehgrn.lower.grn_kernels import organisers_heard, pushes


def _array_grn_step(positions, internal_state, slots, diffused, options, time_step):
    z = positions - slots
    has_slot = np.all(np.isfinite(z), axis=1, keepdims=True)
    z = np.where(has_slot, z, 0.0)
    length = np.hypot(z[:, :1], z[:, 1:])
    z = z * np.minimum(1.0, options.attraction_limit / np.maximum(length, 1e-12))
    shaped = np.where(has_slot, -np.tanh(0.5 * options.alpha * z), 0.0)
    velocity = -options.a * z + options.m * internal_state
    rate = -options.c * internal_state + options.r * shaped + options.b * diffused
    return velocity, internal_state + time_step * rate


def _array_diffusion(positions, observers, sources):
    offsets = positions[observers] - sources
    distances = np.hypot(offsets[:, 0], offsets[:, 1])
    apart = distances > 1e-9
    pushed = np.zeros_like(positions, dtype=float)
    np.add.at(pushed, observers[apart], offsets[apart] / distances[apart, None])
    return pushed


def _array_controller_diffusion(positions, robots, obstacles, radii, reach):
    """``SwarmController._diffusion`` before the kernel."""
    (robot_observers, robot_sources), (observers, items, sources) = robots, obstacles
    gaps = np.linalg.norm(sources - positions[observers], axis=1)
    near = gaps - radii[items] < reach
    return _array_diffusion(
        positions,
        np.concatenate([robot_observers, observers[near]]),
        np.vstack([robot_sources, sources[near]]),
    )


@pytest.mark.parametrize("seed", range(4))
def test_the_grn_step_matches_the_array_version(seed):
    rng = np.random.default_rng(seed)
    count = 300
    positions = rng.uniform(-1.0, 1.0, (count, 2))
    slots = positions + rng.normal(0.0, 0.2, (count, 2)) * rng.choice([1e-3, 1.0], (count, 1))
    slots[::6] = np.nan
    slots[1::9, 0] = np.nan
    slots[2::11] = positions[2::11]  # on the slot
    state = rng.normal(0.0, 0.05, (count, 2))
    diffused = rng.normal(0.0, 1.0, (count, 2))
    for options in (LowerLayerOptions(), LowerLayerOptions(attraction_limit=0.01, alpha=5.0)):
        got = grn_step(positions, state, slots, diffused, options, 0.05)
        expected = _array_grn_step(positions, state, slots, diffused, options, 0.05)
        for mine, theirs in zip(got, expected, strict=True):
            assert np.array_equal(mine, theirs)
    empty = np.zeros((0, 2))
    assert grn_step(empty, empty, empty, empty, LowerLayerOptions(), 0.05)[0].shape == (0, 2)


@pytest.mark.parametrize("seed", range(4))
def test_diffusion_matches_the_array_version(seed):
    rng = np.random.default_rng(seed)
    count, pairs, obstacles = 40, 150, 3
    positions = rng.uniform(-0.5, 0.5, (count, 2))
    observers = rng.integers(0, count, pairs)
    sources = positions[observers] + rng.normal(0.0, 0.1, (pairs, 2))
    sources[::13] = positions[observers[::13]]  # coincident: no push
    assert np.array_equal(
        diffusion(positions, observers, sources), _array_diffusion(positions, observers, sources)
    )
    seen_by = rng.integers(0, count, 50)
    items = rng.integers(0, obstacles, 50)
    seen_at = rng.uniform(-1.0, 1.0, (50, 2))
    radii = np.array([0.2, 0.05, 0.3])
    for robots in ((observers, sources), (observers[:0], sources[:0])):
        for sightings in ((seen_by, items, seen_at), (seen_by[:0], items[:0], seen_at[:0])):
            expected = _array_controller_diffusion(positions, robots, sightings, radii, 0.4)
            got = pushes(positions, *robots, *sightings, radii, 0.4)
            assert np.array_equal(got, expected)


def _array_follow(receivers, organising, positions, lost, steering_to):
    """``SwarmController._follow_organisers`` before the kernel, past its early return."""
    leads = organising & lost[receivers]
    heard = np.bincount(receivers[leads], minlength=len(lost))
    total = np.zeros((len(lost), 2))
    np.add.at(total, receivers[leads], positions[leads])
    follow = heard > 0
    steering_to[follow] = total[follow] / heard[follow, None]


@pytest.mark.parametrize("seed", range(3))
def test_following_organisers_matches_the_array_version(seed):
    rng = np.random.default_rng(seed)
    count = 40
    for edges in (0, 1, 200):
        receivers = rng.integers(0, count, edges)
        organising = rng.random(edges) < 0.4
        positions = rng.normal(0.0, 1.0, (edges, 2))
        lost = rng.random(count) < 0.5
        steering_to = np.where(rng.random((count, 1)) < 0.5, np.nan, rng.normal(size=(count, 2)))
        expected = steering_to.copy()
        _array_follow(receivers, organising, positions, lost, expected)
        organisers_heard(receivers, organising, positions, lost, steering_to)
        assert np.array_equal(steering_to, expected, equal_nan=True)
