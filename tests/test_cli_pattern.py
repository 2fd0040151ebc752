import json
import subprocess
import sys

import pytest

from ehgrn.cli import main

from .conftest import MINIMAL_SCENE, SCENES


def test_pattern_writes_the_contract_json_and_three_panel_png(tmp_path):
    out, png = tmp_path / "p.json", tmp_path / "p.png"
    scene = SCENES / "fig4_two_targets_moving_obstacle.toml"
    assert main(["pattern", str(scene), "--time", "18", "--json", str(out), "--png", str(png)]) == 0
    data = json.loads(out.read_text())
    assert {"patterns", "candidate_points", "fitness", "elapsed_ms"} <= set(data)
    pattern = data["patterns"][0]
    assert {"points", "closed", "slots"} <= set(pattern)
    assert sum(len(p["slots"]) for p in data["patterns"]) == 20
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_scene_exits_2_with_one_line_and_writes_nothing(write_scene, tmp_path):
    scene = write_scene(MINIMAL_SCENE.replace("count = 4", "count = -3"))
    out = tmp_path / "never.json"
    process = subprocess.run(
        [sys.executable, "-m", "ehgrn.cli", "pattern", str(scene), "--json", str(out)],
        capture_output=True,
        text=True,
    )
    assert process.returncode == 2
    lines = process.stderr.strip().splitlines()
    assert len(lines) == 1 and "swarm.count" in lines[0] and str(scene) in lines[0]
    assert "Traceback" not in process.stderr
    assert not out.exists() and list(tmp_path.glob(".never*")) == []


@pytest.mark.parametrize("params", ["paper", "default"])
def test_presets_are_accepted(write_scene, params, capsys):
    assert main(["pattern", str(write_scene(MINIMAL_SCENE)), "--params", params]) == 0
    assert json.loads(capsys.readouterr().out)["patterns"] == 1


def test_missing_parameter_file_exits_2(write_scene, capsys):
    assert main(["pattern", str(write_scene(MINIMAL_SCENE)), "--params", "nope.json"]) == 2
    assert "params" in capsys.readouterr().err
