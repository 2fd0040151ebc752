"""Scene fields of issue 10: [noise], [swarm] profile, evade."""

import re

import pytest

from ehgrn.errors import InputError
from ehgrn.scene import PROFILES, Noise, parse_scene

from .conftest import MINIMAL_SCENE


def test_defaults_are_the_ideal_paper_robots():
    scene = parse_scene(MINIMAL_SCENE)
    assert scene.noise == Noise() and scene.profile == "paper" and scene.evade == ()


def test_epuck_profile_sets_limits_and_noise_and_explicit_fields_override():
    text = MINIMAL_SCENE.replace("count = 4", 'count = 4\nprofile = "epuck"\ncomm_range = 0.5')
    scene = parse_scene(text + "[noise]\npacket_loss = 0.3\n")
    epuck = PROFILES["epuck"]
    assert scene.max_speed == epuck.max_speed == 0.129
    assert scene.sensing_range == epuck.sensing_range and scene.comm_range == 0.5
    assert scene.noise.packet_loss == 0.3
    assert scene.noise.sensing == epuck.noise.sensing > 0


def test_noise_and_evade_are_read():
    text = MINIMAL_SCENE.replace(
        "position = [0.0, 0.0]", "position = [0.0, 0.0]\nevade = { speed = 0.2, range = 3.0 }"
    )
    scene = parse_scene(text + "[noise]\nlocalisation = 0.02\nlatency = 0.1\n")
    assert scene.noise.localisation == 0.02 and scene.noise.latency == 0.1
    assert scene.evade[0].speed == 0.2 and scene.evade[0].range == 3.0


@pytest.mark.parametrize(
    ("addition", "field", "problem"),
    [
        ("[noise]\nlocalisation = -0.1\n", "noise.localisation", ">= 0"),
        ("[noise]\npacket_loss = 1.0\n", "noise.packet_loss", "[0, 1)"),
        ("[noise]\nlatency = nan\n", "noise.latency", "finite"),
        ("[noise]\nsensing = 'a'\n", "noise.sensing", "number"),
        ("[noise]\ndrift = 0.1\n", "noise.drift", "not a known key"),
    ],
)
def test_bad_noise_values_are_refused(addition, field, problem):
    with pytest.raises(InputError, match=f"{re.escape(field)}.*{re.escape(problem)}"):
        parse_scene(MINIMAL_SCENE + addition, "s.toml")


@pytest.mark.parametrize(
    ("evade", "field", "problem"),
    [
        ("{ speed = 0.0, range = 1.0 }", "targets[0].evade.speed", "> 0"),
        ("{ speed = 0.1 }", "targets[0].evade.range", "required"),
        ("{ speed = 0.1, range = 1.0, turn = 2 }", "targets[0].evade.turn", "not a known key"),
        ("3", "targets[0].evade", "table"),
    ],
)
def test_bad_evade_values_are_refused(evade, field, problem):
    text = MINIMAL_SCENE.replace("position = [0.0, 0.0]", f"position = [0.0, 0.0]\nevade = {evade}")
    with pytest.raises(InputError, match=f"{re.escape(field)}.*{re.escape(problem)}"):
        parse_scene(text, "s.toml")


def test_unknown_profile_is_refused():
    text = MINIMAL_SCENE.replace("count = 4", 'count = 4\nprofile = "kilobot"')
    with pytest.raises(InputError, match=r"swarm\.profile.*one of"):
        parse_scene(text, "s.toml")
