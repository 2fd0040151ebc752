"""Scene limits (``scene.check_limits``, issue 13) and ``[view]``, through ``parse_scene``:
each refusal as its whole one-line message, and each limit itself accepted.

The limits are the module's documented constants: 20,000 robots, 1e6 s, |coordinate| and
radii up to 1e4 m, a duration of at least one control step, and a robot moving less than
its 0.074 m body diameter per control step (at the default 20 Hz: below 1.48 m/s).
"""

import pytest

from ehgrn.errors import InputError
from ehgrn.scene import parse_scene

HEAD = 'name = "limits"\nduration = {duration}\n'
SWARM = "[swarm]\ncount = {count}\nspawn = {{ center = {center}, radius = {radius} }}\n{extra}"
TARGETS = "[[targets]]\nposition = [0.0, 0.0]\n[[targets]]\nposition = {target}\n"


def _text(
    duration=2.0,
    count=4,
    center="[0.0, -6.0]",
    radius=1.0,
    extra="",
    target="[3.0, 0.0]",
    tail="",
):
    return (
        HEAD.format(duration=duration)
        + SWARM.format(count=count, center=center, radius=radius, extra=extra)
        + TARGETS.format(target=target)
        + tail
    )


def _refusal(**fields):
    with pytest.raises(InputError) as caught:
        parse_scene(_text(**fields), "s.toml")
    return str(caught.value)


def test_the_robot_limit():
    # a 30 m disc holds 0.4 x (30.125 / 0.125) ** 2 = 23,232 robots: only the limit refuses
    assert parse_scene(_text(count=20_000, radius=30.0)).robot_count == 20_000
    assert _refusal(count=20_001, radius=30.0) == (
        "s.toml: swarm.count: 20001 robots; the limit is 20000"
    )


def test_the_longest_duration():
    assert parse_scene(_text(duration=1e6)).duration == 1e6
    assert _refusal(duration=1.5e6) == "s.toml: duration: 1.5e+06 s; the limit is 1e+06 s"


def test_the_shortest_duration_is_one_control_step():
    assert parse_scene(_text(duration=0.05)).duration == 0.05  # 20 Hz
    assert _refusal(duration=0.049) == (
        "s.toml: duration: 0.049 s is shorter than one control step (0.05 s)"
    )


def test_a_robot_may_not_move_a_body_diameter_in_one_control_step():
    assert parse_scene(_text(extra="max_speed = 1.47\n")).max_speed == 1.47
    # 1.48 m/s x 0.05 s is 0.074 m exactly (also in floating point): refused
    assert _refusal(extra="max_speed = 1.48\n") == (
        "s.toml: rates.control_hz: at 20 Hz a robot at max_speed 1.48 m/s moves 0.074 m per "
        "control step, not less than its 0.074 m diameter; raise control_hz above 20 Hz or "
        "lower max_speed"
    )


@pytest.mark.parametrize(
    ("fields", "field"),
    [
        ({"center": "[0.0, -10000.5]"}, "swarm.spawn.center"),
        ({"target": "[10000.5, 0.0]"}, "targets[1]"),
        ({"target": "[0.0, -10000.5]"}, "targets[1]"),
        (
            {"tail": "[[obstacles]]\nradius = 0.5\npath = [[0.0, 5.0, 5.0], [9.0, -1e5, 5.0]]\n"},
            "obstacles[0]",
        ),
    ],
)
def test_a_coordinate_beyond_ten_kilometres_is_refused_with_its_field(fields, field):
    assert _refusal(**fields) == f"s.toml: {field}: a coordinate beyond +-10000 m (the limit)"


def test_given_positions_beyond_ten_kilometres_are_refused():
    rows = "positions = [[0.0, 0.0, 0.0], [-10000.5, 0.0, 0.0]]\n"
    text = _text().replace("spawn = { center = [0.0, -6.0], radius = 1.0 }\n", rows)
    text = text.replace("count = 4", "count = 2")
    with pytest.raises(InputError) as caught:
        parse_scene(text, "s.toml")
    assert str(caught.value) == (
        "s.toml: swarm.positions: a coordinate beyond +-10000 m (the limit)"
    )


def test_coordinates_and_radii_at_ten_kilometres_are_accepted():
    obstacle = "[[obstacles]]\nradius = 10000.0\nposition = [10000.0, 10000.0]\n"
    scene = parse_scene(_text(center="[-10000.0, 0.0]", radius=1e4, tail=obstacle))
    assert scene.spawn_radius == 1e4 and scene.obstacle_radii[0] == 1e4


def test_a_spawn_or_an_obstacle_radius_beyond_ten_kilometres_is_refused():
    assert _refusal(radius=2e4) == "s.toml: swarm.spawn.radius: 20000 m; the limit is 10000 m"
    obstacles = "[[obstacles]]\nradius = 0.5\nposition = [20.0, 0.0]\n" * 2
    big = obstacles + "[[obstacles]]\nradius = 20000.0\nposition = [30.0, 0.0]\n"
    assert _refusal(tail=big) == "s.toml: obstacles[2].radius: the limit is 10000 m"


VIEW = "[view]\n"


@pytest.mark.parametrize(
    ("lines", "missing"), [("center = [1.0, 2.0]\n", "width"), ("width = 8.0\n", "center")]
)
def test_a_view_needs_its_centre_and_width_together(lines, missing):
    assert _refusal(tail=VIEW + lines) == (
        f"s.toml: view.{missing}: is required with center and width together"
    )


def test_a_view_with_both_is_kept_and_without_either_is_free():
    view = parse_scene(_text(tail=VIEW + "center = [1.0, 2.0]\nwidth = 8.0\n")).view
    assert view.center == (1.0, 2.0) and view.width == 8.0
    free = parse_scene(_text(tail=VIEW)).view
    assert free.center is None and free.width is None


def test_a_view_width_must_be_positive():
    assert _refusal(tail=VIEW + "center = [1.0, 2.0]\nwidth = 0.0\n") == (
        "s.toml: view.width: must be > 0, got 0.0"
    )


def test_a_start_heading_is_no_coordinate_and_has_no_ten_kilometre_limit():
    rows = "positions = [[0.0, 0.0, 0.0], [1.0, 0.0, 12000.0]]\n"
    text = _text().replace("spawn = { center = [0.0, -6.0], radius = 1.0 }\n", rows)
    assert parse_scene(text.replace("count = 4", "count = 2")).robot_count == 2
