"""Run artifacts: the MCAP log, snapshots, replay and metrics from the log."""

import base64
import json
import os
import shutil
import signal
import subprocess
import sys
from pathlib import Path

import jsonschema
import matplotlib.image
import mujoco
import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.stream_reader import StreamReader

import ehgrn
from ehgrn.jobs import metrics_job, replay_job
from ehgrn.observers.mcap_log import McapLogger
from ehgrn.scene import load_scene, parse_scene
from ehgrn.sim.simulation import Simulation
from ehgrn.upper.genome import resolve_genome
from tests.conftest import SHORT_SCENE, inside_a_kernel, start_cli, wait_for

NODE = Path(__file__).parent / "node"

#: Long enough (10 h of sim time) that no loaded machine finishes it before the signal lands.
LONG_SCENE = SHORT_SCENE.replace("duration = 4.0", "duration = 36000.0").replace(
    "count = 6", "count = 12"
)


class _Recorder:
    """Observer that keeps every sample it is given."""

    def __init__(self):
        self.samples = []

    def start(self, simulation):
        pass

    def sample(self, sample):
        self.samples.append(sample)

    def finish(self, simulation):
        pass


@pytest.fixture(scope="session")
def node_readers():
    """@mcap/core and @foxglove/schemas under Node, installed here from the npm registry."""
    if not (NODE / "node_modules" / "@mcap" / "core").exists():
        subprocess.run(
            ["npm", "install", "--no-audit", "--no-fund", "--silent"], cwd=NODE, check=True
        )
    return NODE


@pytest.fixture(scope="module")
def logged_samples(tmp_path_factory):
    """A run's log and the samples the simulator handed the logger, to compare field by field."""
    folder = tmp_path_factory.mktemp("samples")
    scene_path = folder / "short.toml"
    scene_path.write_text(SHORT_SCENE)
    scene = load_scene(scene_path)
    genome = resolve_genome(scene.params)
    simulation = Simulation(scene, genome)
    logger = McapLogger(
        folder / "run.mcap",
        scene.text,
        str(scene_path),
        genome.to_dict(),
        simulation.start_poses,
        scene.seed,
    )
    recorder = _Recorder()
    simulation.observers += [recorder, logger]
    simulation.run()
    return folder / "run.mcap", recorder.samples, simulation, genome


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
    values = np.frombuffer(base64.b64decode(grid["data"]), dtype="<f4")
    assert grid["row_stride"] == 4 * grid["column_count"] and grid["cell_stride"] == 4
    rows = len(values) // grid["column_count"]
    assert rows * grid["column_count"] == len(values) and rows > 10
    # The band of M peaks 2-4 m from the target at the origin (the paper's d_min, d_max):
    # the cell centre of the largest value, placed by the grid's pose and cell size, lies there.
    row, column = divmod(int(np.argmax(values)), grid["column_count"])
    origin = grid["pose"]["position"]
    centre = np.array(
        [
            origin["x"] + (column + 0.5) * grid["cell_size"]["x"],
            origin["y"] + (row + 0.5) * grid["cell_size"]["y"],
        ]
    )
    assert 1.5 < np.linalg.norm(centre) < 4.5
    assert values.min() >= 0.0 and values.max() > 3 * np.median(values)


def _state_messages(path):
    return [(stamp, data) for topic, _, stamp, data in _messages(path) if topic == "/swarm/state"]


def _rows(values):
    """A logged list of rows, ``None`` (JSON's stand-in for NaN rows) back to NaN."""
    return np.array([[np.nan, np.nan] if row is None else row for row in values], dtype=float)


def test_every_field_of_the_swarm_state_reads_back_as_the_simulator_gave_it(logged_samples):
    path, samples, _, _ = logged_samples
    states = _state_messages(path)
    assert len(states) == len(samples) == 41
    for (stamp, data), sample in zip(states, samples, strict=True):
        assert stamp == round(sample.time * 1e9)
        assert data["time"] == sample.time
        for key in ("positions", "internal_state", "target_positions", "obstacle_positions"):
            assert np.array_equal(np.array(data[key]).reshape(-1, 2), getattr(sample, key)), key
        for key in ("headings", "speeds", "obstacle_radii"):
            assert np.array_equal(data[key], getattr(sample, key)), key
        for key in ("organising", "has_pattern", "active"):
            assert data[key] == getattr(sample, key).tolist(), key
        assert np.array_equal(_rows(data["steering_to"]), sample.steering_to, equal_nan=True)
        for key in (
            "pattern_count",
            "new_robot_contacts",
            "max_speed_since_last",
            "min_clearance_since_last",
        ):
            assert data[key] == getattr(sample, key), key
        if sample.curves is None:
            assert data["pattern"] is None
        else:
            assert len(data["pattern"]) == len(sample.curves)
            for logged, pattern in zip(data["pattern"], sample.curves, strict=True):
                assert logged["closed"] == pattern.closed
                assert np.allclose(logged["slots"], pattern.slots, atol=1e-4)
    moving = [np.abs(s.internal_state).max() for s in samples]
    assert max(moving) > 0.01, "P is not all zeros, so dropping it would show"
    assert samples[-1].min_clearance_since_last is not None


def test_message_stamps_hold_the_sample_time_in_seconds_and_nanoseconds(logged_samples):
    """At t = 3.7 s the stamp is {sec: 3, nsec: 700000000}, in every Foxglove message."""
    path, samples, _, _ = logged_samples
    stamps = {}
    for topic, _, log_time, data in _messages(path):
        if topic == "/tf":
            stamps.setdefault(log_time, []).extend(t["timestamp"] for t in data["transforms"])
        elif topic == "/scene":
            stamps.setdefault(log_time, []).extend(e["timestamp"] for e in data["entities"])
        elif topic == "/morphogen":
            stamps.setdefault(log_time, []).append(data["timestamp"])
    at_3_7 = stamps[3_700_000_000]
    assert at_3_7 and all(stamp == {"sec": 3, "nsec": 700_000_000} for stamp in at_3_7)
    for log_time, found in stamps.items():
        sec, nsec = divmod(log_time, 1_000_000_000)
        assert all(stamp == {"sec": sec, "nsec": nsec} for stamp in found)
    assert len(stamps) == len(samples)


def test_the_transforms_and_scene_place_every_robot_where_the_state_does(logged_samples):
    path, samples, _, _ = logged_samples
    transforms = [data for topic, _, _, data in _messages(path) if topic == "/tf"]
    scenes = [data for topic, _, _, data in _messages(path) if topic == "/scene"]
    for tf, scene, sample in zip(transforms, scenes, samples, strict=True):
        for transform, (x, y), heading in zip(
            tf["transforms"], sample.positions, sample.headings, strict=True
        ):
            assert transform["translation"]["x"] == x and transform["translation"]["y"] == y
            rotation = transform["rotation"]
            assert rotation["z"] == pytest.approx(np.sin(heading / 2), abs=1e-12)
            assert rotation["w"] == pytest.approx(np.cos(heading / 2), abs=1e-12)
        robots = next(e for e in scene["entities"] if e["id"] == "robots")["cylinders"]
        placed = [[r["pose"]["position"]["x"], r["pose"]["position"]["y"]] for r in robots]
        assert np.array_equal(placed, sample.positions)
        targets = next(e for e in scene["entities"] if e["id"] == "targets")["cylinders"]
        assert [[t["pose"]["position"]["x"], t["pose"]["position"]["y"]] for t in targets] == (
            sample.target_positions.tolist()
        )


def test_metadata_holds_what_reruns_the_log(logged_samples):
    """The metadata carry the exact start poses, parameters, seed and versions of the run."""
    path, _, simulation, genome = logged_samples
    with open(path, "rb") as stream:
        reader = make_reader(stream)
        run = {record.name: record.metadata for record in reader.iter_metadata()}["ehgrn.run"]
    assert np.array_equal(json.loads(run["start_poses"]), simulation.start_poses)
    assert json.loads(run["params"]) == genome.to_dict()
    assert run["seed"] == "3" and run["scene_source"].endswith("short.toml")
    assert run["ehgrn_version"] == ehgrn.__version__
    assert run["mujoco_version"] == mujoco.__version__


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


@pytest.mark.slow  # Node and the published schemas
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


@pytest.mark.slow  # Node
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
    assert topics == {"/tf": 41, "/scene": 41, "/swarm/state": 41, "/morphogen": 7, "/metrics": 41}


def test_metrics_from_the_log_equal_the_runs(logged_run):
    folder, metrics = logged_run
    again = metrics_job(folder / "run.mcap")
    for key in ("wall_time", "real_time_factor"):
        metrics = {k: v for k, v in metrics.items() if k != key}
    assert again == metrics


def test_the_metrics_channel_plots_the_runs_metrics_over_time(logged_run):
    folder, metrics = logged_run
    messages = [m for m in _messages(folder / "run.mcap") if m[0] == "/metrics"]
    assert [name for _, name, _, _ in messages] == ["ehgrn.Metrics"] * 41
    assert [stamp for _, _, stamp, _ in messages] == [
        stamp for topic, _, stamp, _ in _messages(folder / "run.mcap") if topic == "/tf"
    ]
    rows = [data for _, _, _, data in messages]
    for row in rows:
        assert {"entrapment_ratio", "max_gap_deg", "tracking_error", "pattern_count"} <= set(row)
        assert {"min_obstacle_clearance"} <= set(row)
    final = [row for row in rows if row["time"] >= 0.75 * 4.0 - 1e-9]
    assert np.mean([row["entrapment_ratio"] for row in final]) == pytest.approx(
        metrics["entrapment_ratio"]
    )
    assert np.nanmean(
        [np.nan if row["tracking_error"] is None else row["tracking_error"] for row in final]
    ) == pytest.approx(metrics["tracking_error"])
    assert rows[-1]["max_gap_deg"] == pytest.approx(metrics["max_gap_deg"])
    assert rows[-1]["pattern_count"] == metrics["pattern_count"]
    clearances = [row["min_obstacle_clearance"] for row in rows]
    assert min(c for c in clearances if c is not None) == pytest.approx(
        metrics["min_obstacle_clearance"]
    )
    assert max(row["max_speed"] for row in rows) == pytest.approx(metrics["max_speed"])
    assert sum(row["robot_contacts"] for row in rows) == metrics["robot_collisions"]
    spacings = [row["min_slot_spacing"] for row in rows if row["min_slot_spacing"] is not None]
    assert min(spacings) == pytest.approx(metrics["min_slot_spacing"])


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
    """Start a 10-hour run and return once its log holds 600 kB (a state, not a delay)."""
    scene = tmp_path / "long.toml"
    scene.write_text(LONG_SCENE)
    log = tmp_path / "long.mcap"
    process = start_cli("run", scene, "--log", log)
    wait_for(lambda: log.exists() and log.stat().st_size >= 600_000, process, "a 600 kB log")
    return process, log


@pytest.mark.slow  # a long CLI run in a subprocess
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


@pytest.mark.slow  # a long CLI run in a subprocess
def test_sigint_finishes_the_file_and_exits_130(tmp_path):
    process, log = _start_long_run(tmp_path)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130
    assert "interrupted" in stderr.decode()
    with open(log, "rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics.message_count > 50


def test_an_interrupt_inside_a_compiled_kernel_is_an_interrupt(tmp_path, monkeypatch):
    """A KeyboardInterrupt that lands inside a kernel's call back into Python comes out of
    numba as a chain of SystemErrors; the run raises the interrupt itself, and its log is
    still finished."""
    scene_path = tmp_path / "short.toml"
    scene_path.write_text(SHORT_SCENE)
    scene = load_scene(scene_path)
    simulation = Simulation(scene)
    logger = McapLogger(
        tmp_path / "run.mcap", scene.text, str(scene_path), {}, simulation.start_poses, 0
    )
    simulation.observers.append(logger)
    step = simulation.control_step

    def interrupted_at_the_third_step(index: int) -> None:
        if index == 2:
            raise inside_a_kernel(KeyboardInterrupt())
        step(index)

    monkeypatch.setattr(simulation, "control_step", interrupted_at_the_third_step)
    with pytest.raises(KeyboardInterrupt):
        simulation.run()
    with open(tmp_path / "run.mcap", "rb") as stream:
        assert make_reader(stream).get_summary() is not None


def test_a_deadline_inside_a_compiled_kernel_is_the_deadline(monkeypatch):
    """A sweep's deadline (a ``Signalled``) that lands inside a kernel's call back into
    Python comes out of the run as itself, not as numba's SystemError."""
    from ehgrn.sweep.worker import RunTimeout

    simulation = Simulation(parse_scene(SHORT_SCENE))
    step = simulation.control_step

    def timed_out_at_the_third_step(index: int) -> None:
        if index == 2:
            raise inside_a_kernel(RunTimeout("run timed out after 0.2 s"))
        step(index)

    monkeypatch.setattr(simulation, "control_step", timed_out_at_the_third_step)
    with pytest.raises(RunTimeout, match="timed out after 0.2 s"):
        simulation.run()


def test_a_system_error_of_another_cause_stays_an_error(monkeypatch):
    simulation = Simulation(parse_scene(SHORT_SCENE))

    def broken(index: int) -> None:
        raise SystemError("something else")

    monkeypatch.setattr(simulation, "control_step", broken)
    with pytest.raises(SystemError, match="something else"):
        simulation.run()


@pytest.mark.slow  # a long CLI run in a subprocess
def test_sigterm_finishes_the_file_too(tmp_path):
    process, log = _start_long_run(tmp_path)
    process.send_signal(signal.SIGTERM)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, "SIGTERM ends a run like Ctrl-C (contract section 2)"
    assert "interrupted" in stderr.decode()
    with open(log, "rb") as stream:
        assert make_reader(stream).get_summary() is not None


@pytest.mark.slow  # a CLI in a subprocess or a pool of workers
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


@pytest.mark.slow  # renders and encodes 41 frames
def test_replay_writes_a_video_of_every_logged_state(logged_run, tmp_path):
    import imageio.v3 as iio

    folder, _ = logged_run
    video = tmp_path / "run.mp4"
    replay_job(folder / "run.mcap", [], tmp_path, video)
    frames = iio.imread(video).astype(float) / 255
    assert len(frames) == 41 and frames.shape[1:] == (720, 960, 3)
    # Frame k shows the state at k / 10 s: frame 10 looks like the 1 s snapshot, frame 35
    # like the 3.5 s one: each is nearer its own snapshot than the other's (frames in the
    # wrong order, or all the same, fail).
    snapshots = [
        matplotlib.image.imread(folder / "snapshots" / name)[..., :3]
        for name in ("t001.00.png", "t003.50.png")
    ]
    distance = [[np.abs(frames[k] - shot).mean() for shot in snapshots] for k in (10, 35)]
    assert distance[0][0] < distance[0][1] and distance[1][1] < distance[1][0]
    assert distance[0][0] < 0.01 and distance[1][1] < 0.01
