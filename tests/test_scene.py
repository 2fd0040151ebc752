import numpy as np
import pytest

from ehgrn.errors import InputError
from ehgrn.scene import load_scene, parse_scene

from .conftest import MINIMAL_SCENE, SCENES

ROWS = "[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [3.0, 0.0, 0.0]]"


def test_minimal_scene_takes_documented_defaults():
    scene = parse_scene(MINIMAL_SCENE)
    assert scene.seed == 0 and scene.max_speed == 0.8
    assert scene.sensing_range == 10.0 and scene.comm_range == 5.0
    assert scene.requirement.d_min == 2.0 and scene.params == "default"
    assert scene.obstacles == () and scene.obstacles_in_upper_layer
    assert scene.physics.base == "planar" and scene.rates.physics == 80.0


def test_path_interpolates_and_holds_its_last_point():
    scene = parse_scene(
        MINIMAL_SCENE.replace(
            "position = [0.0, 0.0]", "path = [[0.0, 0.0, 0.0], [10.0, 10.0, -10.0]]"
        )
    )
    assert np.allclose(scene.target_positions(5.0), [[5.0, -5.0]])
    assert np.allclose(scene.target_positions(99.0), [[10.0, -10.0]])


def test_every_shipped_scene_is_valid():
    paths = sorted(SCENES.glob("*.toml"))
    assert paths
    for path in paths:
        load_scene(path)


@pytest.mark.parametrize(
    ("edit", "field", "problem"),
    [
        (lambda t: t.replace('name = "minimal"\n', ""), "name", "required"),
        (lambda t: t.replace("duration = 2.0", "duration = -1.0"), "duration", "> 0"),
        (lambda t: t.replace("duration = 2.0", 'duration = "long"'), "duration", "number"),
        (lambda t: t.replace("duration = 2.0", "duration = nan"), "duration", "finite"),
        (lambda t: t.replace("duration = 2.0", "duration = inf"), "duration", "finite"),
        (lambda t: t.replace("count = 4", "count = 0"), "swarm.count", ">= 1"),
        (lambda t: "colour = 3\n" + t, "colour", "not a known key"),
        (lambda t: t + "colour = 3\n", "targets[0].colour", "not a known key"),
        (
            lambda t: t.replace("position = [0.0, 0.0]", "position = [0.0]"),
            "targets[0].position",
            "[x, y]",
        ),
        (
            lambda t: t.replace(
                "position = [0.0, 0.0]", "path = [[1.0, 0.0, 0.0], [1.0, 2.0, 0.0]]"
            ),
            "targets[0].path",
            "increasing",
        ),
        (
            lambda t: t.replace(
                "spawn = { center = [0.0, -6.0], radius = 1.0 }", "positions = [[0.0, 0.0, 0.0]]"
            ),
            "swarm.positions",
            "count is 4",
        ),
        (lambda t: t + "[pattern]\nd_min = 5.0\n", "pattern.d_max", "exceed"),
        (
            lambda t: t + "[[obstacles]]\nradius = 0.0\nposition = [1.0, 1.0]\n",
            "obstacles[0].radius",
            "> 0",
        ),
        (lambda t: t + "[rates]\ncontrol_hz = 30.0\n", "rates.control_hz", "whole number"),
        (lambda t: t + '[physics]\nbase = "wheeled"\n', "physics.base", "planar, free"),
        (lambda t: t + "[physics]\nbase = 3\n", "physics.base", "non-empty string"),
        (lambda t: t + "[physics]\nsolver = 1\n", "physics.solver", "not a known key"),
        (lambda t: t.replace("[[targets]]\nposition = [0.0, 0.0]\n", ""), "targets", "at least 1"),
        (lambda t: t.replace("count = 4", "count = 2.5"), "swarm.count", "integer"),
        (lambda t: t.replace("count = 4", "count = true"), "swarm.count", "integer"),
        (lambda t: "seed = -1\n" + t, "seed", ">= 0"),
        (lambda t: t.replace('name = "minimal"', 'name = ""'), "name", "non-empty"),
        (
            lambda t: t.replace("[swarm]", "[swarm]\nsensing_range = 0.0"),
            "swarm.sensing_range",
            "> 0",
        ),
        (lambda t: t.replace("[swarm]", "[swarm]\ncomm_range = -5.0"), "swarm.comm_range", "> 0"),
        (lambda t: t.replace("[swarm]", "[swarm]\nmax_speed = nan"), "swarm.max_speed", "finite"),
        (lambda t: t.replace("[swarm]", "[swarm]\nlegs = 6"), "swarm.legs", "not a known key"),
        (
            lambda t: t.replace("radius = 1.0 }", "radius = 1.0, height = 2 }"),
            "swarm.spawn.height",
            "not a known key",
        ),
        (lambda t: t.replace("radius = 1.0 }", "radius = 0.0 }"), "swarm.spawn.radius", "> 0"),
        (
            lambda t: t.replace("center = [0.0, -6.0]", "center = [0.0, -6.0, 1.0]"),
            "swarm.spawn.center",
            "[x, y]",
        ),
        (
            lambda t: t.replace("spawn = { center = [0.0, -6.0], radius = 1.0 }\n", ""),
            "swarm.spawn",
            "required",
        ),
        (lambda t: t.replace("[swarm]", "[swarm]\npositions = " + ROWS), "swarm.spawn", "not both"),
        (
            lambda t: t.replace(
                "spawn = { center = [0.0, -6.0], radius = 1.0 }",
                "positions = [[0.0, 0.0, 0.0], [1.0, 0.0], [2.0, 0.0, 0.0], [3, 0, 0]]",
            ),
            "swarm.positions[1]",
            "3 numbers",
        ),
        (
            lambda t: t.replace(
                "spawn = { center = [0.0, -6.0], radius = 1.0 }",
                "positions = [[0.0, 0.0, 0.0], [1.0, inf, 0.0], [2, 0, 0], [3, 0, 0]]",
            ),
            "swarm.positions[1]",
            "finite",
        ),
        (
            lambda t: t.replace(
                "position = [0.0, 0.0]", "position = [0.0, 0.0]\npath = [[0.0, 1.0, 1.0]]"
            ),
            "targets[0].position",
            "exactly one",
        ),
        (lambda t: t.replace("position = [0.0, 0.0]", ""), "targets[0].position", "exactly one"),
        (
            lambda t: t.replace("position = [0.0, 0.0]", 'position = [0.0, "north"]'),
            "targets[0].position",
            "number",
        ),
        (
            lambda t: t + "[pattern]\nobstacles_in_upper_layer = 1\n",
            "pattern.obstacles_in_upper_layer",
            "true or false",
        ),
        (lambda t: t + "[pattern]\nd_obs_min = -4.0\n", "pattern.d_obs_min", "> 0"),
        (lambda t: t + "[rates]\nupper_hz = 3.0\n", "rates.upper_hz", "whole number"),
        (lambda t: t + "[rates]\nlog_hz = 7.0\n", "rates.log_hz", "whole number"),
        (lambda t: t + "[[failures]]\ntime = 1.0\nrobots = [4]\n", "failures[0].robots", "[0, 4)"),
        (lambda t: t + "[[failures]]\ntime = 1.0\nrobots = [-1]\n", "failures[0].robots", "[0, 4)"),
        (
            lambda t: t + "[[failures]]\ntime = 1.0\nrobots = []\n",
            "failures[0].robots",
            "non-empty",
        ),
        (
            lambda t: t + "[[failures]]\ntime = 1.0\nrobots = [true]\n",
            "failures[0].robots",
            "indices",
        ),
        (lambda t: t + "[[failures]]\ntime = -1.0\nrobots = [0]\n", "failures[0].time", ">= 0"),
        (lambda t: t + "[[failures]]\nrobots = [0]\n", "failures[0].time", "required"),
        (lambda t: t.replace('name = "minimal"', 'name = "minimal'), "toml", "not valid TOML"),
        (lambda t: t.replace("[swarm]", "[crowd]"), "swarm", "required"),
    ],
)
def test_invalid_scenes_name_field_and_problem(edit, field, problem):
    with pytest.raises(InputError) as caught:
        parse_scene(edit(MINIMAL_SCENE), "bad.toml")
    assert caught.value.field == field
    assert problem in caught.value.problem
    assert str(caught.value).startswith("bad.toml: ")


def test_the_last_robot_index_is_a_valid_failure_and_positions_alone_are_accepted():
    """The bounds of the rules above, on the accepting side."""
    scene = parse_scene(MINIMAL_SCENE + "[[failures]]\ntime = 0.0\nrobots = [0, 3]\n")
    assert scene.failures[0].robots == (0, 3) and scene.failures[0].time == 0.0
    placed = parse_scene(
        MINIMAL_SCENE.replace(
            "spawn = { center = [0.0, -6.0], radius = 1.0 }", "positions = " + ROWS
        )
    )
    assert placed.spawn_center is None and placed.positions[3].tolist() == [3.0, 0.0, 0.0]
    assert parse_scene(MINIMAL_SCENE.replace("count = 4", "count = 1")).robot_count == 1


def test_load_scene_names_the_file_in_every_error(tmp_path):
    missing = tmp_path / "nowhere.toml"
    with pytest.raises(InputError) as caught:
        load_scene(missing)
    assert caught.value.field == "scene" and str(caught.value).startswith(f"{missing}: ")
    bad = tmp_path / "bad.toml"
    bad.write_text(MINIMAL_SCENE.replace("count = 4", "count = 0"))
    with pytest.raises(InputError) as caught:
        load_scene(bad)
    assert str(caught.value).startswith(f"{bad}: swarm.count: ")
    good = tmp_path / "good.toml"
    good.write_text(MINIMAL_SCENE)
    scene = load_scene(good)
    assert scene.source == str(good) and scene.text == MINIMAL_SCENE


def test_loop_rates_divide_into_whole_steps_or_are_refused():
    from ehgrn.scene import Rates, whole_ratio

    assert Rates().steps("control", "physics") == 4, "80 Hz physics under 20 Hz control"
    rates = Rates(physics=200.0)
    assert rates.steps("control", "physics") == 10 and rates.steps("upper", "control") == 10
    assert rates.steps("log", "physics") == 20
    assert Rates(physics=300.0, control=30.0).steps("control", "physics") == 10
    with pytest.raises(ValueError, match="control rate 30 Hz does not divide physics rate 200 Hz"):
        Rates(physics=200.0, control=30.0).steps("control", "physics")
    assert whole_ratio(200.0, 20.0) == 10 and whole_ratio(20.0, 20.0) == 1
    assert whole_ratio(200.0, 30.0) is None and whole_ratio(20.0, 200.0) is None


def test_obstacles_move_along_their_paths_and_static_ones_stay():
    scene = parse_scene(
        MINIMAL_SCENE
        + "[[obstacles]]\nradius = 0.3\npath = [[0.0, 0.0, 4.0], [4.0, 8.0, 4.0]]\n"
        + "[[obstacles]]\nposition = [-2.0, 1.0]\n"
    )
    assert scene.obstacle_positions(1.0).tolist() == [[2.0, 4.0], [-2.0, 1.0]]
    assert scene.obstacle_positions(9.0).tolist() == [[8.0, 4.0], [-2.0, 1.0]]
    assert scene.obstacle_radii.tolist() == [0.3, 0.5]
    assert parse_scene(MINIMAL_SCENE).obstacle_positions(0.0).shape == (0, 2)


@pytest.mark.parametrize(
    ("edit", "field", "problem"),
    [
        (lambda t: t + "colour = 3\n", "targets[0].colour", "is not a known key"),
        (
            lambda t: t.replace("position = [0.0, 0.0]", ""),
            "targets[0].position",
            "give exactly one of position = [x, y] or path = [[t, x, y], ...]",
        ),
        (
            lambda t: t.replace(
                "position = [0.0, 0.0]", "path = [[1.0, 0.0, 0.0], [1.0, 2.0, 0.0]]"
            ),
            "targets[0].path",
            "times must be strictly increasing",
        ),
        (
            lambda t: t.replace("spawn = { center = [0.0, -6.0], radius = 1.0 }", "positions = 3"),
            "swarm.positions",
            "must be a list of at least 1 rows of 3 numbers",
        ),
        (
            lambda t: t.replace("spawn = { center = [0.0, -6.0], radius = 1.0 }", "positions = []"),
            "swarm.positions",
            "must be a list of at least 1 rows of 3 numbers",
        ),
        (
            lambda t: t.replace("center = [0.0, -6.0], ", ""),
            "swarm.spawn.center",
            "is required",
        ),
    ],
)
def test_validation_messages_are_exact(edit, field, problem):
    with pytest.raises(InputError) as caught:
        parse_scene(edit(MINIMAL_SCENE), "bad.toml")
    assert caught.value.field == field and caught.value.problem == problem


def test_a_path_may_step_by_less_than_a_second():
    scene = parse_scene(
        MINIMAL_SCENE.replace("position = [0.0, 0.0]", "path = [[0.0, 0.0, 0.0], [0.5, 1.0, 0.0]]")
    )
    assert scene.target_positions(0.25).tolist() == [[0.5, 0.0]]


_POSITIVE = [
    (
        "swarm.neighbourhood_radius",
        lambda t, v: t.replace("[swarm]", f"[swarm]\nneighbourhood_radius = {v}"),
    ),
    ("swarm.max_speed", lambda t, v: t.replace("[swarm]", f"[swarm]\nmax_speed = {v}")),
    ("swarm.sensing_range", lambda t, v: t.replace("[swarm]", f"[swarm]\nsensing_range = {v}")),
    ("swarm.spawn.radius", lambda t, v: t.replace("radius = 1.0 }", f"radius = {v} }}")),
    ("pattern.d_min", lambda t, v: t + f"[pattern]\nd_min = {v}\n"),
    ("pattern.d_max", lambda t, v: t + f"[pattern]\nd_max = {v}\n"),
    ("pattern.d_obs_min", lambda t, v: t + f"[pattern]\nd_obs_min = {v}\n"),
    ("rates.physics_hz", lambda t, v: t + f"[rates]\nphysics_hz = {v}\n"),
    ("rates.control_hz", lambda t, v: t + f"[rates]\ncontrol_hz = {v}\n"),
    ("rates.upper_hz", lambda t, v: t + f"[rates]\nupper_hz = {v}\n"),
    ("rates.log_hz", lambda t, v: t + f"[rates]\nlog_hz = {v}\n"),
]


@pytest.mark.parametrize(("field", "edit"), _POSITIVE, ids=[f for f, _ in _POSITIVE])
@pytest.mark.parametrize("value", [0.0, -1.0])
def test_every_positive_number_refuses_zero_and_negatives(field, edit, value):
    with pytest.raises(InputError) as caught:
        parse_scene(edit(MINIMAL_SCENE, value), "bad.toml")
    assert caught.value.field == field and caught.value.problem == f"must be > 0, got {value}"


@pytest.mark.parametrize(
    ("edit", "field"),
    [
        (lambda t: t.replace("duration = 2.0\n", ""), "duration"),
        (lambda t: t.replace("count = 4\n", ""), "swarm.count"),
        (lambda t: t.replace(", radius = 1.0 }", " }"), "swarm.spawn.radius"),
        (lambda t: t + "[[failures]]\ntime = 1.0\n", "failures[0].robots"),
    ],
)
def test_every_required_field_says_it_is_required(edit, field):
    with pytest.raises(InputError) as caught:
        parse_scene(edit(MINIMAL_SCENE), "bad.toml")
    assert caught.value.field == field and caught.value.problem == "is required"


@pytest.mark.parametrize(
    ("edit", "field", "problem"),
    [
        (lambda t: "swarm = 3\n" + t.replace("[swarm]\n", "[crowd]\n"), "swarm", "must be a table"),
        (lambda t: "rates = 3\n" + t, "rates", "must be a table"),
        (
            lambda t: t + "[pattern]\nd_max = 2.0\n",
            "pattern.d_max",
            "must exceed d_min (2.0), got 2.0",
        ),
        (
            lambda t: t.replace("spawn = { center = [0.0, -6.0], radius = 1.0 }\n", ""),
            "swarm.spawn",
            "is required (or give positions)",
        ),
        (
            lambda t: t.replace("[swarm]", "[swarm]\npositions = " + ROWS),
            "swarm.spawn",
            "give spawn or positions, not both",
        ),
        (
            lambda t: t + "[rates]\ncontrol_hz = 30.0\n",
            "rates.control_hz",
            "30 Hz must divide 80 Hz a whole number of times",
        ),
    ],
)
def test_more_validation_messages_are_exact(edit, field, problem):
    with pytest.raises(InputError) as caught:
        parse_scene(edit(MINIMAL_SCENE), "bad.toml")
    assert caught.value.field == field and caught.value.problem == problem
    assert caught.value.source == "bad.toml"


def test_a_full_scene_keeps_every_value_it_was_given():
    scene = parse_scene(
        MINIMAL_SCENE.replace("[swarm]", "[swarm]\nneighbourhood_radius = 0.5\nmax_speed = 0.3")
        + "[pattern]\nd_min = 1.0\nd_max = 1.5\nd_obs_min = 3.0\n"
        + "[rates]\nphysics_hz = 400.0\ncontrol_hz = 40.0\nupper_hz = 4.0\nlog_hz = 20.0\n"
        + "[[failures]]\ntime = 0.0\nrobots = [1]\n",
        "full.toml",
    )
    assert scene.name == "minimal" and scene.duration == 2.0 and scene.source == "full.toml"
    assert scene.spawn_center.tolist() == [0.0, -6.0] and scene.spawn_radius == 1.0
    assert scene.positions is None and scene.max_speed == 0.3
    assert scene.neighbourhood_radius == 0.5
    assert (scene.requirement.d_min, scene.requirement.d_max) == (1.0, 1.5)
    assert scene.requirement.d_obs_min == 3.0
    assert (scene.rates.physics, scene.rates.control, scene.rates.upper, scene.rates.log) == (
        400.0,
        40.0,
        4.0,
        20.0,
    )
    assert scene.failures[0].time == 0.0
    placed = parse_scene(
        MINIMAL_SCENE.replace(
            "spawn = { center = [0.0, -6.0], radius = 1.0 }", "positions = " + ROWS
        )
    )
    assert placed.spawn_radius == 0.0 and placed.positions.dtype == np.float64
