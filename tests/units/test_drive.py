"""The drive's slot holding and safety hand-over (``lower/drive.wheel_speeds``), on cases
worked out by hand from its docstring.

Geometry chosen for round numbers: cap 0.2 m/s, axle 0.1 m (half 0.05 m), turn gain 6 /s.
The rims are ``forward -/+ 0.05 x yaw_rate`` (m/s), divided by a common factor when one
would pass the cap. Holding: ``slot_distance / hold_distance``, clipped to [0, 1].
"""

import numpy as np
import pytest

from ehgrn.lower.drive import wheel_speeds

CAP = 0.2  # m/s
AXLE = 0.1  # m
WHEEL = 0.02  # m
GAIN = 6.0  # 1/s, the default turn gain


def _rims(angle, speed=0.1, **keywords):
    """Rim speeds (m/s) of one robot heading along +x, commanded ``speed`` at ``angle``."""
    command = speed * np.array([[np.cos(angle), np.sin(angle)]])
    left, right = wheel_speeds(command, np.zeros(1), CAP, AXLE, WHEEL, **keywords)
    return float(left[0] * WHEEL), float(right[0] * WHEEL)


def _limits(low, high):
    return np.array([low]), np.array([high])


# holding a slot ----------------------------------------------------------------------------
def test_without_a_hold_distance_a_slot_distance_changes_nothing():
    # 0.2 rad left: forward 0.1 cos 0.2 = 0.09801, yaw 1.2 rad/s, rims -/+ 0.06
    free = _rims(0.2)
    assert free == pytest.approx((0.1 * np.cos(0.2) - 0.06, 0.1 * np.cos(0.2) + 0.06))
    on_slot = np.array([0.0])  # on the slot: 0 / 0 if a hold distance of 0 were used
    assert _rims(0.2, slot_distance=on_slot) == pytest.approx(free)
    assert _rims(0.2, slot_distance=on_slot, hold_distance=0.0) == pytest.approx(free)
    assert _rims(0.2, hold_distance=0.5) == pytest.approx(free)  # no slot distances given


def test_near_its_slot_a_robot_turns_in_proportion_to_the_distance():
    # 0.25 m from the slot, hold distance 0.5 m: half the yaw rate, forward unchanged
    forward = 0.1 * np.cos(0.2)
    half = _rims(0.2, slot_distance=np.array([0.25]), hold_distance=0.5)
    assert half == pytest.approx((forward - 0.03, forward + 0.03))
    # beyond the hold distance it turns fully, and no more than fully
    beyond = _rims(0.2, slot_distance=np.array([0.75]), hold_distance=0.5)
    assert beyond == pytest.approx((forward - 0.06, forward + 0.06))
    # no slot (NaN) is as far as can be
    none = _rims(0.2, slot_distance=np.array([np.nan]), hold_distance=0.5)
    assert none == pytest.approx(beyond)


def test_on_its_slot_a_robot_backs_up_toward_a_command_behind_it_without_spinning():
    # holding 0: the command straight behind gives forward -0.1 m/s and no turn
    assert _rims(np.pi, slot_distance=np.array([0.0]), hold_distance=0.5) == pytest.approx(
        (-0.1, -0.1)
    )
    # half way in, a command straight ahead keeps its own forward speed (holding only adds
    # the backward part of a command behind)
    ahead = _rims(0.0, slot_distance=np.array([0.25]), hold_distance=0.5)
    assert ahead == pytest.approx((0.1, 0.1))


# the safety layer's forward limits ---------------------------------------------------------
def test_a_stopped_robot_stays_stopped_at_a_limit_of_zero():
    # a command below the arrival speed stops the wheels; a limit of 0 on either side does
    # not hold a robot whose (zero) forward speed is within it
    for low, high in ((0.0, CAP), (-CAP, 0.0)):
        rims = _rims(0.5, speed=0.01, arrival_speed=0.02, forward_limits=_limits(low, high))
        assert rims == (0.0, 0.0)


def test_a_stopped_robot_is_not_held_by_the_speed_it_was_commanded():
    # 0.01 m/s ahead, below the 0.02 m/s arrival speed: stopped, although 0.01 > the limit
    rims = _rims(0.0, speed=0.01, arrival_speed=0.02, forward_limits=_limits(-CAP, 0.005))
    assert rims == (0.0, 0.0)


def test_held_backwards_a_robot_turns_its_back_toward_the_command_within_the_cap():
    """Limits (-0.2, -0.05): the obstacle ahead makes it back up at 0.05 m/s. The command
    0.3 rad left is then turned into 0.3 - pi = -2.842 rad, a yaw of -17 rad/s, cut to the
    room left under the cap: (0.2 - 0.05) / 0.05 = 3 rad/s. Rims -0.05 +/- 0.15."""
    rims = _rims(0.3, forward_limits=_limits(-CAP, -0.05))
    assert rims == pytest.approx((0.1, -0.2))


def test_held_backwards_straight_a_robot_does_not_turn():
    assert _rims(0.0, forward_limits=_limits(-CAP, -0.05)) == pytest.approx((-0.05, -0.05))


def test_slowed_by_a_limit_ahead_a_robot_turns_toward_the_command():
    """Limits (-0.2, 0.05): forward 0.0955 held at 0.05; yaw 6 x 0.3 = 1.8 rad/s, within
    the room of 3 rad/s. Rims 0.05 -/+ 0.09. At a limit of exactly 0 (the obstacle right
    ahead) it turns in place toward the command, within 0.2 / 0.05 = 4 rad/s."""
    assert _rims(0.3, forward_limits=_limits(-CAP, 0.05)) == pytest.approx((-0.04, 0.14))
    assert _rims(0.3, forward_limits=_limits(-CAP, 0.0)) == pytest.approx((-0.09, 0.09))


def test_held_below_a_limit_inside_ninety_degrees_a_robot_turns_toward_the_command():
    """1.2 rad left (inside 90 degrees): forward 0.1 cos 1.2 = 0.0362 held at 0.01; yaw
    6 x 1.2 = 7.2 rad/s cut to (0.2 - 0.01) / 0.05 = 3.8 rad/s. Rims 0.01 -/+ 0.19."""
    assert _rims(1.2, forward_limits=_limits(-CAP, 0.01)) == pytest.approx((-0.18, 0.2))


def test_pushed_forward_by_an_obstacle_behind_a_robot_turns_toward_a_command_behind():
    """Limits (0.05, 0.2): a command 2.5 rad left gives forward 0, held at 0.05; the turn,
    6 x 2.5 = 15 rad/s, is cut to (0.2 - 0.05) / 0.05 = 3 rad/s. Rims 0.05 -/+ 0.15."""
    assert _rims(2.5, forward_limits=_limits(0.05, CAP)) == pytest.approx((-0.1, 0.2))


def test_a_holding_robot_backing_into_a_limit_turns_its_back_toward_the_command():
    """Half way in to its slot (holding 0.5), a command 2.0 rad left: forward
    0.1 x 0.5 x cos 2.0 = -0.0208, held at -0.01 by an obstacle behind. Backing, it turns
    toward 2.0 - pi = -1.1416 rad: yaw 6 x -1.1416 x 0.5 = -3.425 rad/s, within the room
    (0.2 - 0.01) / 0.05 = 3.8 rad/s. Rims -0.01 +/- 0.1712."""
    rims = _rims(
        2.0, slot_distance=np.array([0.25]), hold_distance=0.5, forward_limits=_limits(-0.01, CAP)
    )
    yaw = GAIN * (2.0 - np.pi) * 0.5
    assert rims == pytest.approx((-0.01 - 0.05 * yaw, -0.01 + 0.05 * yaw))


def test_held_at_the_cap_a_robot_turns_first():
    """Limits (0.2, 0.2): forward held at the cap leaves no room to turn, so the turn is not
    cut: a command 90 degrees left asks yaw 6 x pi/2 = 9.425 rad/s, rims 0.2 -/+ 0.4712,
    both divided by 0.6712 / 0.2 so that the right rim sits at the cap."""
    left, right = _rims(np.pi / 2, forward_limits=_limits(CAP, CAP))
    half_turn = 0.05 * GAIN * np.pi / 2
    scale = (CAP + half_turn) / CAP
    assert (left, right) == pytest.approx(((CAP - half_turn) / scale, CAP))


def test_a_holding_robot_stopped_from_backing_turns_its_back_toward_the_command():
    """As above, but the obstacle behind allows no backing at all (low limit 0): held at
    0 m/s, it turns toward 2.0 - pi rad, -3.425 rad/s, within 0.2 / 0.05 = 4 rad/s."""
    rims = _rims(
        2.0, slot_distance=np.array([0.25]), hold_distance=0.5, forward_limits=_limits(0.0, CAP)
    )
    yaw = GAIN * (2.0 - np.pi) * 0.5
    assert rims == pytest.approx((-0.05 * yaw, 0.05 * yaw))
