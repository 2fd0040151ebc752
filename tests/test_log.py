"""Run artifacts: the MCAP log, snapshots, replay and metrics from the log."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import jsonschema
import matplotlib.image
import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader

from ehgrn.jobs import metrics_job, replay_job, run_job

NODE = Path(__file__).parent / "node"

SHORT_SCENE = """
name = "short"
duration = 4.0
seed = 3
[swarm]
count = 6
spawn = { center = [0.0, -5.0], radius = 1.0 }
[[targets]]
position = [0.0, 0.0]
[[obstacles]]
radius = 0.4
path = [[0.0, 6.0, 4.0], [4.0, 3.0, 4.0]]
"""

LONG_SCENE = SHORT_SCENE.replace("duration = 4.0", "duration = 600.0").replace(
    "count = 6", "count = 12"
)


@pytest.fixture(scope="session")
def node_readers():
    """@mcap/core and @foxglove/schemas under Node, installed here from the npm registry."""
    if not (NODE / "node_modules" / "@mcap" / "core").exists():
        subprocess.run(
            ["npm", "install", "--no-audit", "--no-fund", "--silent"], cwd=NODE, check=True
        )
    return NODE


@pytest.fixture(scope="module")
def logged_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("run")
    scene = folder / "short.toml"
    scene.write_text(SHORT_SCENE)
    metrics = run_job(
        scene, folder / "metrics.json", folder / "run.mcap", [1.0, 3.5], folder / "snapshots"
    )
    return folder, metrics


def _messages(path):
    with open(path, "rb") as stream:
        reader = make_reader(stream)
        return [
            (channel.topic, schema.name, message.log_time, json.loads(message.data))
            for schema, channel, message in reader.iter_messages()
        ]


def test_every_channel_round_trips_with_counts_times_and_content(logged_run):
    folder, _ = logged_run
    messages = _messages(folder / "run.mcap")
    by_topic = {}
    for topic, _, stamp, data in messages:
        by_topic.setdefault(topic, []).append((stamp, data))
    samples = int(4.0 * 10) + 1
    for topic in ("/tf", "/scene", "/swarm/state"):
        stamps = [stamp for stamp, _ in by_topic[topic]]
        assert len(stamps) == samples
        assert stamps == sorted(stamps) and stamps[0] == 0
        assert stamps[-1] == pytest.approx(4e9, abs=1e6)
    # upper layer at 2 Hz over 4 s; none at t = 0: the robot count travels by radio first
    assert len(by_topic["/morphogen"]) == 7
    last_tf = by_topic["/tf"][-1][1]["transforms"]
    last_state = by_topic["/swarm/state"][-1][1]
    assert len(last_tf) == 6
    for transform, position in zip(last_tf, last_state["positions"], strict=True):
        assert transform["translation"]["x"] == pytest.approx(position[0])
    grid = by_topic["/morphogen"][0][1]
    assert grid["column_count"] * grid["row_stride"] // 4 >= grid["column_count"]


def test_metadata_makes_the_log_self_describing(logged_run):
    folder, _ = logged_run
    with open(folder / "run.mcap", "rb") as stream:
        reader = make_reader(stream)
        metadata = {record.name: record.metadata for record in reader.iter_metadata()}
        attachments = list(reader.iter_attachments())
    run = metadata["ehgrn.run"]
    assert run["scene_text"] == SHORT_SCENE and run["seed"] == "3"
    assert {"params", "ehgrn_version", "mujoco_version", "start_poses"} <= set(run)
    assert attachments[0].data.decode() == SHORT_SCENE


def test_every_message_validates_against_the_published_foxglove_schema(logged_run, node_readers):
    folder, _ = logged_run
    printed = subprocess.run(
        ["node", "schemas.mjs"], cwd=node_readers, check=True, capture_output=True, text=True
    ).stdout
    schemas = json.loads(printed)
    checked = 0
    for _, schema_name, _, data in _messages(folder / "run.mcap"):
        if schema_name.startswith("foxglove."):
            jsonschema.validate(data, schemas[schema_name])
            checked += 1
    assert checked == 3 * 41 - 41 + 7  # /morphogen: no pattern at t = 0 (see above)


def test_an_independent_reader_reads_the_file_with_crc_checks(logged_run, node_readers):
    folder, _ = logged_run
    printed = subprocess.run(
        ["node", "read_mcap.mjs", str(folder / "run.mcap")],
        cwd=node_readers,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    topics = json.loads(printed)["topics"]
    assert topics == {"/tf": 41, "/scene": 41, "/swarm/state": 41, "/morphogen": 7}


def test_metrics_from_the_log_equal_the_runs(logged_run):
    folder, metrics = logged_run
    again = metrics_job(folder / "run.mcap")
    for key in ("wall_time", "real_time_factor"):
        metrics = {k: v for k, v in metrics.items() if k != key}
    assert again == metrics


def test_replay_snapshots_match_the_runs(logged_run, tmp_path):
    folder, _ = logged_run
    written = replay_job(folder / "run.mcap", [1.0, 3.5], tmp_path)
    assert [path.name for path in written] == ["t001.00.png", "t003.50.png"]
    for path in written:
        replayed = matplotlib.image.imread(path)
        original = matplotlib.image.imread(folder / "snapshots" / path.name)
        assert replayed.shape == original.shape
        difference = np.abs(replayed - original)
        assert difference.mean() < 0.002 and np.quantile(difference, 0.999) < 0.2


def test_snapshot_shows_the_scene(logged_run):
    folder, _ = logged_run
    image = matplotlib.image.imread(folder / "snapshots" / "t003.50.png")
    assert image.shape == (720, 960, 3)
    reddish = (image[..., 0] > 0.7) & (image[..., 1] < 0.4) & (image[..., 2] < 0.4)
    assert reddish.sum() > 50, "the target marker is visible"
    assert image.std() > 0.02


def _start_long_run(tmp_path):
    scene = tmp_path / "long.toml"
    scene.write_text(LONG_SCENE)
    log = tmp_path / "long.mcap"
    process = subprocess.Popen(
        [sys.executable, "-m", "ehgrn.cli", "run", str(scene), "--log", str(log)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and (not log.exists() or log.stat().st_size < 600_000):
        time.sleep(0.2)
    return process, log


def test_sigkill_leaves_a_file_readable_up_to_the_kill(tmp_path):
    process, log = _start_long_run(tmp_path)
    process.send_signal(signal.SIGKILL)
    process.wait()
    times = []
    with open(log, "rb") as stream:
        try:
            for record in StreamReader(stream, skip_magic=False).records:
                if type(record).__name__ == "Message":
                    times.append(record.log_time)
        except Exception:  # noqa: BLE001 - the file ends mid-record after a kill, as expected
            pass
    assert len(times) > 50
    assert times == sorted(times)


def test_sigint_finishes_the_file_and_exits_non_zero(tmp_path):
    process, log = _start_long_run(tmp_path)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130
    assert "interrupted" in stderr.decode()
    with open(log, "rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics.message_count > 50


def test_sigterm_finishes_the_file_too(tmp_path):
    process, log = _start_long_run(tmp_path)
    process.send_signal(signal.SIGTERM)
    process.communicate(timeout=60)
    assert process.returncode != 0
    with open(log, "rb") as stream:
        assert make_reader(stream).get_summary() is not None


def test_a_log_that_is_not_mcap_is_refused_with_exit_2(tmp_path):
    bogus = tmp_path / "bogus.mcap"
    bogus.write_text("not a log")
    process = subprocess.run(
        [sys.executable, "-m", "ehgrn.cli", "metrics", str(bogus)], capture_output=True, text=True
    )
    assert process.returncode == 2 and str(bogus) in process.stderr
    assert len(process.stderr.strip().splitlines()) == 1


def test_node_is_available_for_the_independent_reader():
    assert shutil.which("node") and os.access(shutil.which("node"), os.X_OK)


def test_replay_writes_a_video_of_every_logged_state(logged_run, tmp_path):
    import imageio.v3 as iio

    folder, _ = logged_run
    video = tmp_path / "run.mp4"
    replay_job(folder / "run.mcap", [], tmp_path, video)
    frames = iio.imread(video)
    assert len(frames) == 41 and frames.shape[1:] == (720, 960, 3)
