"""Dotted scene-field overrides (``ehgrn run --set``, a sweep's grid)."""

import json
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

from ehgrn.errors import InputError
from ehgrn.jobs import scene_pattern
from ehgrn.overrides import apply_overrides, overridden_scene, parse_assignment, parse_value
from ehgrn.scene import load_scene
from tests.conftest import MINIMAL_SCENE

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.parametrize(
    ("text", "value"),
    [
        ("40", 40),
        ("0.2", 0.2),
        ("true", True),
        ('"paper"', "paper"),
        ("paper", "paper"),
        ("[1.0, 2.0]", [1.0, 2.0]),
        ("a/b.json", "a/b.json"),
    ],
)
def test_values_are_read_as_toml_or_else_as_bare_strings(text, value):
    assert parse_value(text) == value and type(parse_value(text)) is type(value)


def test_assignment_needs_an_equals_sign():
    assert parse_assignment("swarm.count = 7") == ("swarm.count", 7)
    with pytest.raises(InputError, match="FIELD=VALUE"):
        parse_assignment("swarm.count")


def test_overrides_set_nested_fields_create_tables_and_index_arrays():
    text = apply_overrides(
        MINIMAL_SCENE,
        {"swarm.count": 7, "seed": 3, "rates.log_hz": 5.0, "targets[0].position": [1.0, 2.0]},
    )
    data = tomllib.loads(text)
    assert data["swarm"]["count"] == 7 and data["seed"] == 3
    assert data["rates"] == {"log_hz": 5.0}
    assert data["targets"][0]["position"] == [1.0, 2.0]
    assert data["swarm"]["spawn"] == {"center": [0.0, -6.0], "radius": 1.0}
    scene = overridden_scene(MINIMAL_SCENE, {"swarm.count": 7, "rates.log_hz": 5.0}, "s.toml")
    assert scene.robot_count == 7 and scene.rates.log == 5.0


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"swarm.colour": "red"}, "s.toml: swarm.colour: is not a known key"),
        ({"swarm.count": "many"}, "s.toml: swarm.count: must be an integer"),
        ({"name.first": "x"}, "s.toml: name.first: name is not a table"),
        ({"targets[3].position": [0.0, 0.0]}, "the scene has no targets[3]"),
        ({"swarm..count": 1}, "is not a dotted field path"),
    ],
)
def test_a_bad_override_names_the_file_and_the_field(overrides, message):
    with pytest.raises(InputError) as caught:
        overridden_scene(MINIMAL_SCENE, overrides, "s.toml")
    assert message in str(caught.value)


def ehgrn(*arguments, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "ehgrn.cli", *map(str, arguments)],
        capture_output=True,
        text=True,
        cwd=cwd,
    )


@pytest.mark.slow  # a CLI in a subprocess or a pool of workers
def test_run_set_overrides_the_scene_and_refuses_unknown_fields(write_scene, tmp_path):
    scene = write_scene(MINIMAL_SCENE)
    metrics = tmp_path / "m.json"
    result = ehgrn(
        "run", scene, "--set", "swarm.count=6", "--set", "duration=1", "--metrics", metrics
    )
    assert result.returncode == 0, result.stderr
    assert json.loads(metrics.read_text())["robots"] == 6
    assert json.loads(metrics.read_text())["duration"] == 1.0
    bad = tmp_path / "bad.json"
    result = ehgrn("run", scene, "--set", "swarm.colour=red", "--metrics", bad)
    assert result.returncode == 2 and not bad.exists()
    assert result.stderr.strip() == f"ehgrn: {scene}: swarm.colour: is not a known key"


@pytest.mark.slow  # a CLI in a subprocess or a pool of workers
def test_a_relative_params_path_resolves_from_the_scene_folder(tmp_path):
    folder = tmp_path / "family"
    folder.mkdir()
    (folder / "mine.json").write_text((ROOT / "ehgrn" / "params" / "paper.json").read_text())
    scene = folder / "s.toml"
    scene.write_text(MINIMAL_SCENE + '[pattern]\nparams = "mine.json"\n')
    assert scene_pattern(load_scene(scene)).patterns  # from any working folder
    result = ehgrn("pattern", scene, "--params", "mine.json", cwd=tmp_path)
    assert result.returncode == 2 and "--params" in result.stderr  # a CLI path is from cwd


def test_an_override_creates_the_noise_table_and_the_scene_judges_its_values():
    scene = overridden_scene(MINIMAL_SCENE, {"noise.packet_loss": 0.2}, "s.toml")
    assert scene.noise.packet_loss == 0.2
    with pytest.raises(InputError, match="noise.packet_loss"):
        overridden_scene(MINIMAL_SCENE, {"noise.packet_loss": 1.5}, "s.toml")
