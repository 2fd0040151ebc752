import numpy as np
import pytest

from ehgrn.errors import InputError
from ehgrn.scene import load_scene, parse_scene

from .conftest import MINIMAL_SCENE, SCENES


def test_minimal_scene_takes_documented_defaults():
    scene = parse_scene(MINIMAL_SCENE)
    assert scene.seed == 0 and scene.max_speed == 0.8
    assert scene.sensing_range == 10.0 and scene.comm_range == 5.0
    assert scene.requirement.d_min == 2.0 and scene.params == "default"
    assert scene.obstacles == () and scene.obstacles_in_upper_layer
    assert scene.physics.base == "planar" and scene.rates.physics == 100.0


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
    ],
)
def test_invalid_scenes_name_field_and_problem(edit, field, problem):
    with pytest.raises(InputError) as caught:
        parse_scene(edit(MINIMAL_SCENE), "bad.toml")
    assert caught.value.field == field
    assert problem in caught.value.problem
    assert str(caught.value).startswith("bad.toml: ")
