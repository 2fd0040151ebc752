"""Scene validation of given start positions (``scene._check_positions``): no two robots
closer than the e-puck's body diameter (0.074 m, ``scene.BODY_DIAMETER``), and none whose
body overlaps an obstacle at t = 0. The refusals are whole one-line messages."""

import pytest

from ehgrn.errors import InputError
from ehgrn.scene import parse_scene

BASE = """
name = "positions"
duration = 2.0
[swarm]
count = {count}
positions = {rows}
[[targets]]
position = [0.0, 0.0]
"""

# an obstacle that starts at (2, -6) and moves 10 m away by t = 1 s
MOVING = "[[obstacles]]\nradius = 0.5\npath = [[0.0, 2.0, -6.0], [1.0, 12.0, -6.0]]\n"
STILL = "[[obstacles]]\nradius = 0.3\nposition = [-3.0, -6.0]\n"


def _scene(rows, obstacles=""):
    return BASE.format(count=len(rows), rows=rows) + obstacles


def _refusal(text):
    with pytest.raises(InputError) as error:
        parse_scene(text, "s.toml")
    return str(error.value)


def test_two_robots_closer_than_a_body_diameter_are_named_smaller_index_first():
    rows = [[0.0, -6.0, 0.0], [1.0, -6.0, 0.0], [0.0, -5.95, 0.0]]
    assert _refusal(_scene(rows)) == (
        "s.toml: swarm.positions: robots 0 and 2 are closer than a body diameter (0.074 m)"
    )


def test_robots_at_one_point_are_refused_whatever_their_headings():
    # the heading (third column, rad) is no coordinate: 3 rad apart is still one point
    rows = [[0.0, -6.0, 0.0], [0.0, -6.0, 3.0]]
    assert "robots 0 and 1 are closer" in _refusal(_scene(rows))


def test_robots_a_body_diameter_apart_and_more_are_accepted():
    scene = parse_scene(_scene([[0.0, -6.0, 0.0], [0.075, -6.0, 0.0], [0.0, -5.92, 1.0]]))
    assert scene.robot_count == 3


def test_a_robot_whose_body_overlaps_an_obstacle_at_the_start_is_named_with_it():
    # obstacles[1] at (2, -6), radius 0.5: centres nearer than 0.5 + 0.037 m overlap
    rows = [[0.0, -6.0, 0.0], [2.536, -6.0, 0.0]]
    assert _refusal(_scene(rows, STILL + MOVING)) == (
        "s.toml: swarm.positions: robot 1 starts inside obstacles[1]"
    )


def test_of_several_robots_inside_an_obstacle_the_first_is_named():
    rows = [[0.0, -6.0, 0.0], [-3.2, -6.0, 0.0], [-2.8, -6.0, 0.0]]
    assert _refusal(_scene(rows, STILL + MOVING)).endswith("robot 1 starts inside obstacles[0]")


def test_a_robot_just_clear_of_an_obstacle_or_where_it_only_passes_later_is_accepted():
    clear = [[0.0, -6.0, 0.0], [2.538, -6.0, 0.0]]
    assert parse_scene(_scene(clear, STILL + MOVING)).robot_count == 2
    # (7, -6) is on the moving obstacle's path at t = 0.5 s, not at t = 0
    later = [[0.0, -6.0, 0.0], [7.0, -6.0, 0.0]]
    assert parse_scene(_scene(later, MOVING)).robot_count == 2
