import json
import subprocess
import sys

import matplotlib.image
import numpy as np
import pytest

from ehgrn.cli import main
from ehgrn.scene import load_scene

from .conftest import MINIMAL_SCENE, SCENES


def test_pattern_writes_the_contract_json_and_three_panel_png(tmp_path):
    out, png = tmp_path / "p.json", tmp_path / "p.png"
    scene = SCENES / "fig4_two_targets_moving_obstacle.toml"
    assert main(["pattern", str(scene), "--time", "18", "--json", str(out), "--png", str(png)]) == 0
    data = json.loads(out.read_text())
    assert {"patterns", "candidate_points", "fitness", "elapsed_ms"} <= set(data)
    assert [p["closed"] for p in data["patterns"]] == [True], "one ring round both targets"
    pattern = data["patterns"][0]
    points, slots = np.array(pattern["points"]), np.array(pattern["slots"])
    assert len(slots) == 20 and len(points) > 20
    assert np.allclose(points[0], points[-1]), "a closed curve ends where it starts"
    targets = load_scene(scene).target_positions(18.0)
    nearest = np.linalg.norm(slots[:, None] - targets[None], axis=2).min(axis=1)
    assert np.all((nearest > 1.5) & (nearest < 4.5)), "slots lie in the d_min..d_max band"
    assert data["candidate_points"] > 100 and -1.0 < data["fitness"] < 3.0
    assert data["elapsed_ms"] > 0
    _panels_show_field_candidates_and_curve(matplotlib.image.imread(png)[..., :3])


def _panels_show_field_candidates_and_curve(image):
    """Fig. 2's three panels, told apart by colour: (a) the morphogen image covers its panel,
    (b) holds the candidate points (tab:blue dots) but no slot, (c) the curve's orange slots;
    each shows the red target stars."""
    panels = np.array_split(image, 3, axis=1)
    filled = [(~np.all(panel > 0.95, axis=2)).mean() for panel in panels]
    orange = [
        int(np.sum((p[..., 0] > 0.9) & (np.abs(p[..., 1] - 0.5) < 0.12) & (p[..., 2] < 0.2)))
        for p in panels
    ]
    blue = [int(np.sum(np.all(np.abs(p - [0.12, 0.47, 0.71]) < 0.08, axis=2))) for p in panels]
    red = [int(np.sum((p[..., 0] > 0.9) & (p[..., 1] < 0.15) & (p[..., 2] < 0.15))) for p in panels]
    assert filled[0] > 0.3 and filled[1] < 0.15 and filled[2] < 0.15
    assert orange[0] == orange[1] == 0 and orange[2] > 100
    assert blue[1] > 500 and blue[1] > 3 * blue[2] and blue[0] == 0
    assert min(red) > 20


@pytest.mark.slow  # a CLI in a subprocess or a pool of workers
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
