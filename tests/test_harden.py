"""Hardening (issue 13): full disk, killed runs, missing extras, the blow-up check, limits."""

import errno
import json
import math
import os
import signal
import subprocess
import sys
import time

import mujoco
import numpy as np
import pytest
from mcap.reader import make_reader

import ehgrn.cli
from ehgrn.cli import main
from ehgrn.errors import MAX_INPUT_BYTES, InputError, read_input
from ehgrn.outputs import write_json
from ehgrn.scene import BODY_DIAMETER, MAX_ROBOTS, parse_scene
from ehgrn.sim.arena import BODY_RADIUS

from .conftest import MINIMAL_SCENE, SCENES


def _one_line(capsys) -> str:
    error = capsys.readouterr().err
    lines = [line for line in error.splitlines() if line.strip()]
    assert len(lines) == 1, error
    return lines[0]


class _FillingStream:
    """A file that takes ``room`` bytes and then fails as a full disk does."""

    def __init__(self, stream, room: int) -> None:
        self.stream, self.room = stream, room

    def write(self, data) -> int:
        if len(data) > self.room:
            self.stream.write(bytes(data[: self.room]))
            self.room = 0
            self.stream.flush()
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        self.room -= len(data)
        return self.stream.write(data)

    def __getattr__(self, name):
        return getattr(self.stream, name)


def test_a_full_disk_finishes_the_log_as_far_as_it_got(tmp_path, monkeypatch, capsys):
    import ehgrn.observers.mcap_log as mcap_log

    monkeypatch.setattr(mcap_log, "CHUNK_SIZE", 4096)
    monkeypatch.setattr(
        mcap_log,
        "open",
        lambda path, mode: _FillingStream(open(path, mode), 60_000),  # noqa: SIM115
        raising=False,
    )
    scene = tmp_path / "scene.toml"
    scene.write_text(MINIMAL_SCENE.replace("duration = 2.0", "duration = 20.0"))
    log, metrics = tmp_path / "run.mcap", tmp_path / "metrics.json"
    assert main(["run", str(scene), "--log", str(log), "--metrics", str(metrics)]) == 1
    line = _one_line(capsys)
    assert "disk full" in line and str(log) in line
    assert not metrics.exists()
    assert main(["metrics", str(log)]) == 0
    recomputed = json.loads(capsys.readouterr().out)
    assert recomputed["complete"] is False and 0 < recomputed["duration"] < 20.0


def test_a_full_disk_leaves_no_half_written_metrics(tmp_path, monkeypatch, capsys):
    from pathlib import Path

    def full(self, *args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(Path, "write_text", full)
    scene = tmp_path / "scene.toml"
    with open(scene, "w") as stream:
        stream.write(MINIMAL_SCENE)
    metrics = tmp_path / "out" / "metrics.json"
    assert main(["run", str(scene), "--metrics", str(metrics)]) == 1
    assert "disk full" in _one_line(capsys)
    assert not metrics.exists()
    assert not list(metrics.parent.glob(".*")) if metrics.parent.exists() else True


@pytest.mark.slow  # a CLI in a subprocess or a pool of workers
def test_sigkill_then_metrics_and_recover(tmp_path, capsys):
    scene = tmp_path / "long.toml"
    scene.write_text(
        MINIMAL_SCENE.replace("duration = 2.0", "duration = 600.0").replace(
            "count = 4", "count = 12"
        )
    )
    log = tmp_path / "killed.mcap"
    process = subprocess.Popen(
        [sys.executable, "-m", "ehgrn.cli", "run", str(scene), "--log", str(log)],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 300
    while process.poll() is None and time.monotonic() < deadline:
        if log.exists() and log.stat().st_size > 600_000:  # a few whole chunks on disk
            break
        time.sleep(0.1)
    process.send_signal(signal.SIGKILL)
    process.wait()
    assert main(["metrics", str(log)]) == 0
    metrics = json.loads(capsys.readouterr().out)
    assert metrics["complete"] is False and 0 < metrics["duration"] < 600
    fixed = tmp_path / "fixed.mcap"
    assert main(["recover", str(log), str(fixed)]) == 0
    capsys.readouterr()
    with open(fixed, "rb") as stream:
        summary = make_reader(stream).get_summary()
    assert summary is not None and summary.statistics.message_count > 50
    assert main(["metrics", str(fixed)]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["complete"] is False and again["duration"] == metrics["duration"]
    assert again["entrapment_ratio"] == metrics["entrapment_ratio"]


def test_a_finished_log_stays_complete_through_recover(tmp_path, capsys):
    scene = tmp_path / "scene.toml"
    scene.write_text(MINIMAL_SCENE)
    log, fixed = tmp_path / "run.mcap", tmp_path / "fixed.mcap"
    assert main(["run", str(scene), "--log", str(log)]) == 0
    assert main(["recover", str(log), str(fixed)]) == 0
    capsys.readouterr()
    assert main(["metrics", str(fixed)]) == 0
    metrics = json.loads(capsys.readouterr().out)
    assert metrics["complete"] is True and metrics["duration"] == 2.0


def _without(module: str, monkeypatch) -> None:
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util, "find_spec", lambda name, *a: None if name == module else real(name, *a)
    )


def test_pattern_png_without_matplotlib_writes_nothing(tmp_path, monkeypatch, capsys):
    _without("matplotlib", monkeypatch)
    out = tmp_path / "out"
    code = main(
        ["pattern", str(SCENES / "single_target.toml"), "--json", str(out / "p.json"), "--png",
         str(out / "p.png")]
    )  # fmt: skip
    assert code == 2 and "matplotlib" in _one_line(capsys)
    assert not out.exists()


def test_replay_video_without_imageio_writes_no_snapshot(tmp_path, monkeypatch, capsys):
    scene = tmp_path / "scene.toml"
    scene.write_text(MINIMAL_SCENE)
    log = tmp_path / "run.mcap"
    assert main(["run", str(scene), "--log", str(log)]) == 0
    _without("imageio", monkeypatch)
    out = tmp_path / "out"
    code = main(
        ["replay", str(log), "--snapshots", "0,1", "--snapshot-dir", str(out), "--video",
         str(out / "v.mp4")]
    )  # fmt: skip
    assert code == 2 and "imageio" in _one_line(capsys)
    assert not out.exists()


def test_sigterm_at_the_very_start_exits_130(monkeypatch, capsys):
    real = ehgrn.cli.build_parser

    def terminated_while_parsing():
        os.kill(os.getpid(), signal.SIGTERM)
        return real()

    monkeypatch.setattr(ehgrn.cli, "build_parser", terminated_while_parsing)
    assert main(["run", "x.toml"]) == 130
    assert "interrupted" in _one_line(capsys)


def _simulation(text: str):
    from ehgrn.sim.simulation import Simulation

    return Simulation(parse_scene(text, "scene.toml"))


def test_the_blow_up_check_catches_a_robot_far_past_the_speed_cap():
    from ehgrn.errors import SimulationError

    simulation = _simulation(MINIMAL_SCENE)
    simulation._check_physics()  # a fresh state passes
    simulation.data.qvel[simulation.arena.robot_qvel[0]] = 3.5 * simulation.scene.max_speed
    with pytest.raises(SimulationError, match="m/s"):
        simulation._check_physics()


def test_the_blow_up_check_allows_a_robot_shoved_by_a_fast_obstacle():
    slow = MINIMAL_SCENE.replace("radius = 1.0 }", "radius = 1.0 }\nmax_speed = 0.1")
    slow += "[[obstacles]]\nradius = 0.3\npath = [[0.0, 5.0, 5.0], [2.0, -5.0, 5.0]]\n"
    simulation = _simulation(slow)  # the obstacle moves at 5 m/s
    simulation.data.qvel[simulation.arena.robot_qvel[0]] = 4.0
    simulation._check_physics()


def test_the_blow_up_check_catches_robots_inside_each_other():
    from ehgrn.errors import SimulationError

    simulation = _simulation(MINIMAL_SCENE)
    first, second = simulation.arena.robot_qpos[:2]
    simulation.data.qpos[second : second + 3] = simulation.data.qpos[first : first + 3]
    simulation.data.qpos[second] += 0.01
    mujoco.mj_forward(simulation.model, simulation.data)
    with pytest.raises(SimulationError, match="inside each other"):
        simulation._check_physics()


def _positions(rows: list[list[float]]) -> str:
    return MINIMAL_SCENE.replace(
        "count = 4\nspawn = { center = [0.0, -6.0], radius = 1.0 }",
        f"count = {len(rows)}\npositions = {rows}",
    )


@pytest.mark.parametrize(
    "text, field, limit",
    [
        (MINIMAL_SCENE.replace("count = 4", "count = 30000"), "swarm.count", str(MAX_ROBOTS)),
        (MINIMAL_SCENE.replace("count = 4", "count = 50"), "swarm.spawn.radius", "at most 32"),
        (MINIMAL_SCENE.replace("radius = 1.0", "radius = 1e300"), "swarm.spawn.radius", "10000 m"),
        (MINIMAL_SCENE.replace("[0.0, 0.0]", "[2e4, 0.0]"), "targets[0]", "10000 m"),
        (MINIMAL_SCENE.replace("duration = 2.0", "duration = 0.01"), "duration", "0.05 s"),
        (MINIMAL_SCENE + "[rates]\ncontrol_hz = 10.0\nupper_hz = 1.0\nlog_hz = 10.0\n",
         "rates.control_hz", "0.074 m"),
        (_positions([[0, -6, 0], [0.05, -6, 0], [1, -6, 0]]), "swarm.positions", "robots 0 and 1"),
        (_positions([[0, -6, 0], [0, -6, 0]]), "swarm.positions", "body diameter"),
    ],
)  # fmt: skip
def test_scene_limits_are_refused_with_the_limit_named(text, field, limit):
    with pytest.raises(InputError) as error:
        parse_scene(text, "scene.toml")
    assert error.value.field == field and limit in error.value.problem


def test_scenes_at_the_limits_are_accepted():
    parse_scene(MINIMAL_SCENE.replace("count = 4", "count = 32"), "scene.toml")
    parse_scene(_positions([[0, -6, 0], [0.075, -6, 0]]), "scene.toml")
    parse_scene(MINIMAL_SCENE.replace("duration = 2.0", "duration = 0.05"), "scene.toml")


def test_the_scene_body_diameter_is_the_robot_model_s():
    assert pytest.approx(2 * BODY_RADIUS) == BODY_DIAMETER


def test_the_cli_snapshot_size_default_is_the_renderer_s():
    from ehgrn.observers.overlay import SNAPSHOT_SIZE

    assert ehgrn.cli.SNAPSHOT_SIZE == SNAPSHOT_SIZE


def test_brackets_in_strings_and_comments_do_not_count_as_nesting(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text(MINIMAL_SCENE.replace('"minimal"', '"' + "[" * 500 + '"') + "# " + "[" * 500)
    assert parse_scene(read_input(path, "scene"), str(path)).name == "[" * 500


def test_a_file_just_over_the_size_limit_is_refused_unread(tmp_path):
    path = tmp_path / "big.toml"
    with open(path, "wb") as stream:
        stream.truncate(MAX_INPUT_BYTES + 1)
    with pytest.raises(InputError, match="limit"):
        read_input(path, "scene")


def test_relative_params_are_found_beside_the_scene(tmp_path, monkeypatch, capsys):
    folder = tmp_path / "scenes"
    folder.mkdir()
    (folder / "mine.json").write_text((SCENES.parent / "ehgrn/params/paper.json").read_text())
    scene = folder / "scene.toml"
    scene.write_text(MINIMAL_SCENE + '[pattern]\nparams = "mine.json"\n')
    monkeypatch.chdir(tmp_path)
    assert main(["pattern", str(scene)]) == 0


def test_json_outputs_are_valid_json_without_nan(tmp_path):
    path = tmp_path / "m.json"
    write_json(path, {"a": math.nan, "b": [math.inf, 1.0]})
    assert json.loads(path.read_text(), parse_constant=lambda name: pytest.fail(name)) == {
        "a": None,
        "b": [None, 1.0],
    }


def test_snapshot_times_with_one_name_render_once(tmp_path, capsys):
    scene = tmp_path / "scene.toml"
    scene.write_text(MINIMAL_SCENE)
    out = tmp_path / "snaps"
    assert main(["run", str(scene), "--snapshots", "1,1.001,1", "--snapshot-dir", str(out)]) == 0
    assert sorted(p.name for p in out.iterdir()) == ["t001.00.png"]


def test_a_huge_scene_is_not_attached_to_the_log_a_second_time(tmp_path):
    from ehgrn.observers.mcap_log import ATTACH_SCENE_LIMIT

    padding = "# " + "x" * 100 + "\n"
    text = MINIMAL_SCENE + padding * (ATTACH_SCENE_LIMIT // len(padding) + 1)
    scene = tmp_path / "scene.toml"
    scene.write_text(text)
    log = tmp_path / "run.mcap"
    assert main(["run", str(scene), "--log", str(log)]) == 0
    with open(log, "rb") as stream:
        reader = make_reader(stream)
        assert list(reader.iter_attachments()) == []
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    assert metadata["ehgrn.run"]["scene_text"] == text
    assert np.isfinite(float(metadata["ehgrn.end"]["sim_time"]))
