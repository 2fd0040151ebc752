"""The pinch constraint (``safety.pinch_constraint``) off the x axis, with unequal obstacles
and with obstacles moving at different speeds, and the neighbour brake for a robot that
crosses in front of its neighbour or senses it alone: each case worked out by hand."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from ehgrn.lower.messages import Detections
from ehgrn.lower.safety import SafetyOptions, neighbour_brake, pinch_constraint

BODY = 0.037  # m, the e-puck's body radius
MARGIN = SafetyOptions().margin
GAMMA = SafetyOptions().gamma


def _pinch(robot, centres, radii=(0.4, 0.4), velocities=((0.0, 0.0), (0.0, 0.0))):
    return pinch_constraint(
        np.array([robot], float),
        np.array([centres], float),
        np.array([radii], float),
        np.array([velocities], float),
        np.array([True]),
        BODY,
        dataclasses.replace(SafetyOptions()),
    )


def _rotation(angle):
    return np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])


def test_the_pinch_turns_with_the_frame():
    """The lens case of ``test_pinch.py`` (centres 1 m apart on the x axis, the robot 5 cm
    above the line) turned by 30 degrees: the normal turns with it, the bound stays."""
    centres, robot = np.array([[-0.5, 0.0], [0.5, 0.0]]), np.array([0.0, 0.05])
    normal, bound, binds = _pinch(robot, centres)
    turn = _rotation(np.pi / 6)
    turned, turned_bound, turned_binds = _pinch(turn @ robot, centres @ turn.T)
    assert binds[0] and turned_binds[0]
    assert turned[0] == pytest.approx(turn @ normal[0])
    assert turned_bound[0] == pytest.approx(bound[0])


def test_two_unequal_obstacles_bar_the_lens_of_their_own_clearances():
    """Radii 0.3 and 0.5 m, centres 1 m apart: grown discs of a = 0.3 + r_b + margin and
    b = 0.5 + r_b + margin. Their common chord lies (1 + a^2 - b^2) / 2 from centre 0 with
    half-height sqrt(a^2 - foot^2); the robot 5 cm off the line there has
    h = 0.05 - half-height."""
    a, b = 0.3 + BODY + MARGIN, 0.5 + BODY + MARGIN
    foot = (1.0 + a**2 - b**2) / 2.0
    half_height = np.sqrt(a**2 - foot**2)
    robot = (-0.5 + foot, 0.05)
    normal, bound, binds = _pinch(robot, ((-0.5, 0.0), (0.5, 0.0)), radii=(0.3, 0.5))
    assert binds[0] and normal[0] == pytest.approx([0.0, 1.0])
    assert bound[0] == pytest.approx(-GAMMA * (0.05 - half_height))


def test_the_line_moves_at_the_speed_interpolated_between_the_obstacles():
    """Centres 1.2 m apart (radii 0.55 m, so their clearances overlap); obstacle 0 drifts
    sideways at 0.2 m/s, obstacle 1 stands. The robot, a quarter of the way from centre 0,
    must keep up with the line there: 0.75 * 0.2 = 0.15 m/s more than at rest."""
    centres, radii = ((-0.6, 0.0), (0.6, 0.0)), (0.55, 0.55)
    _, still, binds = _pinch((-0.3, 0.05), centres, radii)
    drifting = ((0.0, 0.2), (0.0, 0.0))
    _, moving, _ = _pinch((-0.3, 0.05), centres, radii, drifting)
    assert binds[0] and moving[0] == pytest.approx(still[0] + 0.15)


def test_the_brake_leaves_a_robot_crossing_in_front_of_its_neighbour_and_brakes_a_lone_edge():
    """Robot 0 senses robot 1 0.3 m east. Heading north it crosses in front of it: no cap.
    Heading east it drives at it: the cap gamma * (gap less both bodies and the margin),
    also when robot 1 does not sense robot 0 (one detection)."""
    positions = np.array([[0.0, 0.0], [0.3, 0.0]])
    one_way = Detections(np.array([0]), np.array([1]), np.array([[0.3, 0.0]]), 2)
    _, high = neighbour_brake(positions, np.array([np.pi / 2, 0.0]), one_way, BODY, 0.02, 2.0, None)
    assert np.isinf(high).all()
    _, high = neighbour_brake(positions, np.zeros(2), one_way, BODY, 0.02, 2.0, None)
    assert high[0] == pytest.approx(2.0 * (0.3 - 2 * BODY - 0.02)) and np.isinf(high[1])
