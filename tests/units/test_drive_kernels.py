"""The compiled wheel drive (``lower/drive_kernels.py``) gives bit for bit what the array
version it replaced gave, on random commands, holds and forward limits."""

import numpy as np
import pytest

from ehgrn.lower.drive import wheel_speeds
from ehgrn.lower.drive_kernels import hold_stopped, slot_distances


def _array_wheel_speeds(
    velocity, headings, max_speed, axle_length, wheel_radius, turn_gain=6.0,
    arrival_speed=0.0, forward_limits=None, slot_distance=None, hold_distance=0.0,
):  # fmt: skip
    """The numpy version of ``wheel_speeds`` before the kernel (main 3c834c4)."""
    speed = np.hypot(velocity[:, 0], velocity[:, 1])
    error = np.arctan2(velocity[:, 1], velocity[:, 0]) - headings
    error = (error + np.pi) % (2 * np.pi) - np.pi
    holding = np.ones_like(speed)
    if slot_distance is not None and hold_distance > 0:
        holding = np.clip(np.nan_to_num(slot_distance, nan=np.inf) / hold_distance, 0.0, 1.0)
    along = np.cos(error)
    forward = np.minimum(speed, max_speed) * (
        np.maximum(along, 0.0) + (1.0 - holding) * np.minimum(along, 0.0)
    )
    stopped = (speed < arrival_speed) | ((holding < 1) & (np.abs(forward) < arrival_speed))
    held = np.zeros_like(stopped)
    if forward_limits is not None:
        low, high = forward_limits
        nominal = np.where(stopped, 0.0, forward)
        held = (nominal < low - 1e-12) | (nominal > high + 1e-12)
        forward = np.where(held, np.clip(nominal, low, high), forward)
        backwards = held & (high < 0) | held & (low <= 0) & (np.abs(error) > np.pi / 2)
        error = np.where(backwards, error - np.pi * np.sign(error), error)
        stopped &= ~held
    yaw_rate = turn_gain * error * holding
    turn_room = np.maximum(max_speed - np.abs(forward), 0.0) / (0.5 * axle_length)
    kept = held & (np.abs(forward) < max_speed * (1 - 1e-9))
    yaw_rate = np.where(kept, np.clip(yaw_rate, -turn_room, turn_room), yaw_rate)
    left = forward - 0.5 * axle_length * yaw_rate
    right = forward + 0.5 * axle_length * yaw_rate
    scale = np.maximum(1.0, np.maximum(np.abs(left), np.abs(right)) / max_speed)
    left = np.where(stopped, 0.0, left / scale)
    right = np.where(stopped, 0.0, right / scale)
    return left / wheel_radius, right / wheel_radius


@pytest.mark.parametrize("seed", range(4))
def test_the_kernel_matches_the_array_version_bit_for_bit(seed):
    rng = np.random.default_rng(seed)
    count = 400
    velocity = rng.normal(0.0, 0.1, (count, 2))
    velocity[:20] = 0.0  # no command at all
    velocity[20:23] = np.nan
    headings = rng.uniform(-np.pi, np.pi, count)
    slot_distance = rng.uniform(0.0, 0.1, count)
    slot_distance[::7] = np.nan
    low = rng.uniform(-0.15, 0.05, count)
    high = low + rng.uniform(-0.02, 0.2, count)
    low[::5], high[::3] = -np.inf, np.inf
    for keywords in (
        {},
        {"arrival_speed": 0.02},
        {"arrival_speed": 0.02, "slot_distance": slot_distance, "hold_distance": 0.05},
        {"forward_limits": (low, high), "arrival_speed": 0.02},
        {
            "forward_limits": (low, high),
            "arrival_speed": 0.02,
            "slot_distance": slot_distance,
            "hold_distance": 0.05,
        },
    ):
        arguments = (velocity, headings, 0.12, 0.053, 0.0205)
        expected = _array_wheel_speeds(*arguments, **keywords)
        got = wheel_speeds(*arguments, **keywords)
        for mine, theirs in zip(got, expected, strict=True):
            assert np.array_equal(mine, theirs, equal_nan=True)


def test_no_robots_give_no_wheel_speeds():
    none = np.zeros((0, 2)), np.zeros(0), 0.12, 0.053, 0.0205
    limits = (np.zeros(0), np.zeros(0))
    for mine, theirs in zip(
        wheel_speeds(*none, forward_limits=limits),
        _array_wheel_speeds(*none, forward_limits=limits),
        strict=True,
    ):
        assert mine.shape == theirs.shape == (0,)


def test_slot_distances_and_stopped_robots_match_the_array_version():
    rng = np.random.default_rng(3)
    count = 50
    positions = rng.normal(0.0, 1.0, (count, 2))
    slots = rng.normal(0.0, 1.0, (count, 2))
    slots[::4] = np.nan
    slots[1::9, 1] = np.inf
    expected = np.hypot(*(positions - slots).T)
    assert np.array_equal(slot_distances(positions, slots), expected, equal_nan=True)
    assert slot_distances(np.zeros((0, 2)), np.zeros((0, 2))).shape == (0,)
    active = rng.random(count) < 0.6
    state, left, right = (
        rng.normal(0.0, 1.0, (count, 2)),
        rng.normal(size=count),
        rng.normal(size=count),
    )
    expected = [state.copy(), left.copy(), right.copy()]
    for array in expected:
        array[~active] = 0.0
    hold_stopped(active, state, left, right)
    for mine, theirs in zip((state, left, right), expected, strict=True):
        assert np.array_equal(mine, theirs)
