"""The pinch constraint of the safety layer: two obstacles closing on a robot from opposite
sides (the case where the two barriers face each other and cannot both hold)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ehgrn.lower.messages import Detections
from ehgrn.lower.safety import SafetyLayer, SafetyOptions, pinch_constraint

BODY = 0.037  # m, the e-puck's body radius
GROWN = 0.4 + BODY + 0.08  # an obstacle of radius 0.4 grown by the default clearance (m)


def _pinch(robot, centres, velocities=((0.0, 0.0), (0.0, 0.0)), **options):
    return pinch_constraint(
        np.array([robot], float),
        np.array([centres], float),
        np.array([[0.4, 0.4]]),
        np.array([velocities], float),
        np.array([True]),
        BODY,
        dataclasses.replace(SafetyOptions(), **options),
    )


def test_a_robot_in_the_lens_of_two_overlapping_clearances_is_sent_sideways():
    # centres 1.0 m apart, both grown discs of radius 0.517 m: their overlap's half-height
    # is sqrt(0.517^2 - 0.5^2) = 0.1315 m; the robot 0.05 m off the line has h = -0.0815 m
    normal, bound, binds = _pinch((0.0, 0.05), ((-0.5, 0.0), (0.5, 0.0)))
    half_height = np.sqrt(GROWN**2 - 0.5**2)
    assert binds[0]
    assert normal[0] == pytest.approx([0.0, 1.0])
    assert bound[0] == pytest.approx(-2.0 * (0.05 - half_height))
    below, bound_below, _ = _pinch((0.0, -0.05), ((-0.5, 0.0), (0.5, 0.0)))
    assert below[0] == pytest.approx([0.0, -1.0]) and bound_below[0] == pytest.approx(bound[0])


def test_a_robot_beside_the_lens_or_beyond_the_centres_is_not_pushed():
    _, bound, binds = _pinch((0.0, 0.5), ((-0.5, 0.0), (0.5, 0.0)))
    assert binds[0] and bound[0] < 0.0  # bound, but any velocity away from the lens keeps it
    _, bound, binds = _pinch((0.8, 0.0), ((-0.5, 0.0), (0.5, 0.0)))
    assert not binds[0] and bound[0] == -np.inf


def test_two_obstacles_closing_are_seen_a_horizon_ahead():
    # 2 m apart, closing at 0.6 m/s: in 3 s they would be 0.2 m apart, in 1 s 1.4 m (> 1.034)
    closing = ((0.3, 0.0), (-0.3, 0.0))
    normal, bound, binds = _pinch((0.0, 0.1), ((-1.0, 0.0), (1.0, 0.0)), closing)
    assert binds[0]
    half_height = np.sqrt(GROWN**2 - 0.1**2)  # the widest lens within the horizon, at 0.2 m
    assert bound[0] == pytest.approx(-2.0 * (0.1 - half_height))
    assert not _pinch((0.0, 0.1), ((-1.0, 0.0), (1.0, 0.0)), closing, pinch_horizon=1.0)[2][0]
    parting = ((-0.3, 0.0), (0.3, 0.0))
    assert not _pinch((0.0, 0.1), ((-1.0, 0.0), (1.0, 0.0)), parting)[2][0]
    assert not _pinch((0.0, 0.1), ((-1.0, 0.0), (1.0, 0.0)), closing, pinch_horizon=0.0)[2][0]


def test_the_line_velocity_is_carried_into_the_bound():
    # the pair drifting sideways at 0.2 m/s: the robot must keep up with the line, too
    drifting = ((0.0, 0.2), (0.0, 0.2))
    _, still, _ = _pinch((0.0, 0.05), ((-0.5, 0.0), (0.5, 0.0)))
    _, moving, _ = _pinch((0.0, 0.05), ((-0.5, 0.0), (0.5, 0.0)), drifting)
    assert moving[0] == pytest.approx(still[0] + 0.2)


def _squeeze(options: SafetyOptions) -> float:
    """A robot at rest 0.05 m off the path of two obstacles (radius 0.4 m) that drive
    through each other at 0.4 m/s each, the robot between them: its smallest true
    clearance (m) to either, moving as the filter commands (holonomic, cap 0.77 m/s)."""
    layer = SafetyLayer(1, BODY, options)
    robot = np.array([[0.0, 0.05]])
    centres = np.array([[-3.0, 0.0], [3.0, 0.0]])
    speeds = np.array([[0.4, 0.0], [-0.4, 0.0]])
    closest = np.inf
    for _ in range(200):
        centres = centres + 0.05 * speeds
        seen = Detections(np.array([0, 0]), np.array([0, 1]), centres.copy(), 2)
        velocity, _ = layer.filter(
            np.zeros((1, 2)), robot, np.zeros(1), seen, np.array([0.4, 0.4]), 0.77, 0.05
        )
        robot = robot + 0.05 * velocity
        gaps = np.linalg.norm(robot[0] - centres, axis=1) - 0.4 - BODY
        closest = min(closest, float(gaps.min()))
    return closest


def test_a_robot_between_obstacles_that_drive_through_each_other_gets_out_untouched():
    assert _squeeze(SafetyOptions()) > 0.05
    assert _squeeze(dataclasses.replace(SafetyOptions(), pinch_horizon=0.0)) < 0.0


def _closing_pair(robot, options, steps=6, speed=0.3, start=1.0, radius=0.4):
    """The filter's command for a robot at rest at ``robot`` after ``steps`` control steps
    (0.05 s) of two obstacles on the x axis closing at ``speed`` (m/s) each, from +-start."""
    layer = SafetyLayer(1, BODY, options)
    for step in range(1, steps + 1):
        offset = start - speed * 0.05 * step
        centres = np.array([[-offset, 0.0], [offset, 0.0]])
        seen = Detections(np.array([0, 0]), np.array([0, 1]), centres, 2)
        velocity, limits = layer.filter(
            np.zeros((1, 2)),
            np.array([robot], float),
            np.zeros(1),
            seen,
            np.array([radius, radius]),
            0.77,
            0.05,
        )
    return velocity[0], limits


def test_the_pinch_asks_at_most_its_share_of_the_cap_and_stays_out_of_the_wheel_limits():
    # 1.7 m apart after six steps, closing at 0.6 m/s: far from both barriers, but 3 s ahead
    # the lens is 0.5 m high and the robot 0.02 m off the line: it leaves at half the cap
    velocity, limits = _closing_pair((0.0, 0.02), SafetyOptions())
    assert velocity == pytest.approx([0.0, 0.5 * 0.77])
    off, off_limits = _closing_pair(
        (0.0, 0.02), dataclasses.replace(SafetyOptions(), pinch_horizon=0.0)
    )
    assert off == pytest.approx([0.0, 0.0])
    assert limits[0] == pytest.approx(off_limits[0]) and limits[1] == pytest.approx(off_limits[1])
    quarter, _ = _closing_pair((0.0, 0.02), dataclasses.replace(SafetyOptions(), pinch_share=0.25))
    assert quarter == pytest.approx([0.0, 0.25 * 0.77])


def test_where_the_pinch_and_a_barrier_cannot_both_hold_the_barriers_alone_decide():
    # a robot 0.02 m beyond the barrier of the right one of a pair closing at 0.75 m/s each
    # (centres at +-1 m after four steps): that barrier asks 0.75 - 2 x 0.02 = 0.71 m/s away
    # from it, the pinch (capped) 0.385 m/s sideways; together more than the 0.77 m/s cap
    robot = (1.0 - GROWN - 0.02, 0.02)
    _, bound, binds = _pinch(robot, ((-1.0, 0.0), (1.0, 0.0)), ((0.75, 0.0), (-0.75, 0.0)))
    assert binds[0] and bound[0] > 0.5 * 0.77
    options = dataclasses.replace(SafetyOptions(), route_distance=1e-6)
    start = 1.0 + 0.75 * 0.05 * 4
    pinched, _ = _closing_pair(robot, options, steps=4, speed=0.75, start=start)
    alone, _ = _closing_pair(
        robot, dataclasses.replace(options, pinch_horizon=0.0), steps=4, speed=0.75, start=start
    )
    assert alone[0] < -0.7  # the barrier binds
    assert pinched == pytest.approx(alone)


def _filter_steps(robots, centres_at, radii, seen_by, steps=6):
    """The filter's commands (N, 2) for robots at rest at ``robots`` after ``steps`` control
    steps; ``centres_at(step)`` gives the obstacles' centres (O, 2), ``seen_by`` (N, O) which
    robot senses which obstacle."""
    robots, seen_by = np.array(robots, float), np.array(seen_by, bool)
    layer = SafetyLayer(len(robots), BODY, SafetyOptions())
    for step in range(1, steps + 1):
        observers, items = np.nonzero(seen_by)
        centres = centres_at(step)
        detections = Detections(observers, items, centres[items], len(centres))
        velocity, _ = layer.filter(
            np.zeros_like(robots),
            robots,
            np.zeros(len(robots)),
            detections,
            np.array(radii, float),
            0.77,
            0.05,
        )
    return velocity


def _closing_with_a_far_third(step):
    offset = 1.0 - 0.3 * 0.05 * step
    return np.array([[0.0, 6.0], [-offset, 0.0], [offset, 0.0]])


def test_the_pinch_takes_the_two_nearest_of_three_sensed_obstacles():
    # the far, still obstacle comes first in the list: the pair is the two closing ones
    velocity = _filter_steps([(0.0, 0.02)], _closing_with_a_far_third, [0.4] * 3, [[1, 1, 1]])
    assert velocity[0] == pytest.approx([0.0, 0.5 * 0.77])


def test_each_robot_is_pinched_only_if_it_senses_both_obstacles():
    # robot 0 senses the closing pair, robot 1 (as placed) only one of them
    velocity = _filter_steps(
        [(0.0, 0.02), (0.0, -0.02)],
        _closing_with_a_far_third,
        [0.4] * 3,
        [[0, 1, 1], [0, 1, 0]],
    )
    assert velocity[0] == pytest.approx([0.0, 0.5 * 0.77])
    assert velocity[1] == pytest.approx([0.0, 0.0])
