"""Scene tables read by ``parse_scene``: a target's ``evade``, ``[noise]``, the swarm's
``slot_rule`` and ``profile``, ``[physics]``, and the nesting guard. Each refusal is checked
as its whole one-line message (``source: field: problem``), each accepted value as kept."""

import pytest

from ehgrn.errors import InputError
from ehgrn.scene import Evade, parse_scene

SWARM = "[swarm]\ncount = 4\nspawn = {{ center = [0.0, -6.0], radius = 1.0 }}\n{swarm}"
SCENE = (
    'name = "tables"\nduration = 2.0\n'
    + SWARM
    + (
        "[[targets]]\nposition = [0.0, 0.0]\n{first}"
        "[[targets]]\nposition = [4.0, 0.0]\n{second}{tail}"
    )
)


def _text(swarm="", first="", second="", tail=""):
    return SCENE.format(swarm=swarm, first=first, second=second, tail=tail)


def _refusal(**parts):
    with pytest.raises(InputError) as caught:
        parse_scene(_text(**parts), "s.toml")
    return str(caught.value)


def test_an_evading_target_keeps_its_speed_and_range_and_the_other_never_flees():
    scene = parse_scene(_text(second="evade = { speed = 0.05, range = 3.0 }\n"))
    assert scene.evade == (None, Evade(speed=0.05, range=3.0))
    assert parse_scene(_text()).evade == ()


@pytest.mark.parametrize(
    ("evade", "message"),
    [
        ("{ range = 3.0 }", "targets[1].evade.speed: is required"),
        ("{ speed = 0.05 }", "targets[1].evade.range: is required"),
        ("{ speed = 0.0, range = 3.0 }", "targets[1].evade.speed: must be > 0, got 0.0"),
        ("{ speed = 0.05, range = -1.0 }", "targets[1].evade.range: must be > 0, got -1.0"),
        ("{ speed = 0.05, range = 3.0, fast = true }", "targets[1].evade.fast: is not a known key"),
    ],
)
def test_an_evade_table_needs_a_positive_speed_and_range(evade, message):
    assert _refusal(second=f"evade = {evade}\n") == f"s.toml: {message}"


def test_a_noise_table_names_its_source_and_field():
    assert _refusal(tail="[noise]\nsensing = -0.1\n") == (
        "s.toml: noise.sensing: must be >= 0, got -0.1"
    )
    assert parse_scene(_text(tail="[noise]\nsensing = 0.1\n")).noise.sensing == 0.1


@pytest.mark.parametrize("rule", ["claims", "assignment", "nearest"])
def test_each_slot_rule_is_kept(rule):
    assert parse_scene(_text(swarm=f'slot_rule = "{rule}"\n')).slot_rule == rule


def test_an_unknown_slot_rule_is_refused():
    assert _refusal(swarm='slot_rule = "auction"\n') == (
        "s.toml: swarm.slot_rule: must be claims, assignment or nearest, got 'auction'"
    )


def test_the_profile_and_the_physics_base_are_kept():
    scene = parse_scene(_text(swarm='profile = "epuck"\n', tail='[physics]\nbase = "free"\n'))
    assert scene.profile == "epuck" and scene.physics.base == "free"
    assert scene.max_speed == 0.129  # the e-puck profile's default (models/README.md)


def test_a_scene_nesting_too_deep_is_refused_before_parsing():
    deep = _text() + "deep = " + "[" * 65 + "]" * 65 + "\n"
    with pytest.raises(InputError) as caught:
        parse_scene(deep, "s.toml")
    assert str(caught.value) == "s.toml: toml: nests brackets 65 deep; the limit is 64"
