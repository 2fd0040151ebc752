"""``obstacle_contacts``: robot-obstacle touches, checked at every physics step."""

from __future__ import annotations

import pytest

from ehgrn.jobs import metrics_job, run_job
from ehgrn.sim.simulation import Simulation

RAM = """
name = "ram"
duration = 8.0
[swarm]
count = 1
positions = [[0.0, 0.0, 0.0]]
sensing_range = 1.0
{safety}
[[targets]]
position = [20.0, 0.0]
[[obstacles]]
radius = 0.5
path = [[0.0, -8.0, 0.1], [8.0, 8.0, 0.1]]
"""


def _scene(tmp_path, text: str):
    path = tmp_path / "scene.toml"
    path.write_text(text)
    return path


def test_an_obstacle_faster_than_the_robot_touches_it_once(tmp_path):
    """2 m/s against a 0.8 m/s robot: it is hit, and shoved along (one lasting contact)."""
    path = _scene(tmp_path, RAM.format(safety="safety = false"))
    metrics = run_job(path, log_path=tmp_path / "run.mcap")
    assert metrics["obstacle_contacts"] == 1
    assert metrics["min_obstacle_clearance"] < 0
    assert metrics_job(tmp_path / "run.mcap")["obstacle_contacts"] == 1


def test_skipping_single_steps_far_from_obstacles_is_exact(tmp_path, monkeypatch):
    path = _scene(tmp_path, RAM.format(safety="safety = false"))
    skipping = run_job(path)
    monkeypatch.setattr(Simulation, "_obstacle_within_reach", lambda self: True)
    stepping = run_job(path)
    for key in ("obstacle_contacts", "min_obstacle_clearance", "max_speed", "robot_collisions"):
        assert skipping[key] == pytest.approx(stepping[key], abs=1e-4), key


def test_no_obstacle_no_contact(tmp_path):
    text = RAM.format(safety="").split("[[obstacles]]")[0]
    assert run_job(_scene(tmp_path, text))["obstacle_contacts"] == 0
