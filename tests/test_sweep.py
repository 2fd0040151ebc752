"""ehgrn sweep (contract section 6): expansion, validation, executors, results, resume."""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from ehgrn.sweep.driver import LOCAL_RAY, run_sweep
from ehgrn.sweep.report import wilson_interval
from ehgrn.sweep.results import SCHEMA_VERSION, Results, read_metadata, read_rows
from ehgrn.sweep.spec import load_sweep
from ehgrn.sweep.worker import succeeded
from tests.conftest import interrupted_after_compiler_lock, start_cli, wait_for

ROOT = Path(__file__).resolve().parents[1]
#: Metrics that measure the machine, not the run.
TIMING = {"wall_time", "real_time_factor"}

TINY_SCENE = """
name = "tiny-{index}"
duration = {duration}
seed = {index}
[swarm]
count = {count}
spawn = {{ center = [0.0, -5.0], radius = 1.5 }}
[[targets]]
position = [0.0, 0.0]
"""

SWEEP = """
name = "twelve"
scenes = ["scenes/tiny*.toml"]
seeds = [0, 1]
[grid]
"pattern.params" = ["default", "paper"]
"""


def write_tiny_sweep(folder: Path, seeds=(0, 1), duration: float = 2.0) -> Path:
    """Three tiny scenes (4, 5, 6 robots) and a sweep of them x seeds x two parameter sets."""
    (folder / "scenes").mkdir(parents=True, exist_ok=True)
    for index in range(3):
        text = TINY_SCENE.format(index=index, count=4 + index, duration=duration)
        (folder / "scenes" / f"tiny{index}.toml").write_text(text)
    sweep = folder / "sweep.toml"
    sweep.write_text(SWEEP.replace("seeds = [0, 1]", f"seeds = {list(seeds)}"))
    return sweep


def ehgrn(*arguments, **options) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "ehgrn.cli", *map(str, arguments)],
        capture_output=True,
        text=True,
        **options,
    )


def comparable(row: dict) -> dict:
    return {key: value for key, value in row.items() if key not in TIMING}


@pytest.fixture(scope="module")
def local_sweep(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sweep")
    sweep = write_tiny_sweep(folder)
    result = ehgrn("sweep", sweep, "--out", folder / "out", "--workers", "2")
    assert result.returncode == 0, result.stderr
    return sweep, folder / "out"


@pytest.mark.slow  # a CLI in a subprocess or a pool of workers
def test_local_sweep_writes_one_row_per_run_with_the_contract_columns(local_sweep):
    sweep, out = local_sweep
    table = pq.read_table(out / "results.parquet")
    rows = table.to_pylist()
    assert len(rows) == 12 and len({row["run"] for row in rows}) == 12
    for column in ("run", "scene", "seed", "pattern.params", "success", "error", "scene_text"):
        assert column in table.column_names
    for key in ("entrapment_ratio", "max_gap_deg", "robot_collisions", "max_speed", "robots"):
        assert key in table.column_names
    assert {row["scene"] for row in rows} == {f"scenes/tiny{i}.toml" for i in range(3)}
    assert {(row["seed"], row["pattern.params"]) for row in rows} == {
        (seed, params) for seed in (0, 1) for params in ("default", "paper")
    }
    assert all(row["error"] is None for row in rows)
    assert all(row["success"] == (not row["failed_criteria"]) for row in rows)
    assert any("entrapment" in row["failed_criteria"] for row in rows)  # 2 s is too short
    assert read_metadata(out)["ehgrn_sweep_schema_version"] == SCHEMA_VERSION
    summary = json.loads((out / "summary.json").read_text())
    assert summary["runs"] == 12
    assert summary["succeeded"] == sum(row["success"] for row in rows)
    ratios = [row["entrapment_ratio"] for row in rows]
    assert summary["metrics"]["entrapment_ratio"]["min"] == min(ratios)
    assert summary["metrics"]["entrapment_ratio"]["max"] == max(ratios)


@pytest.mark.slow  # a CLI in a subprocess or a pool of workers
def test_a_row_equals_a_single_run_of_its_variant_with_set(local_sweep, tmp_path):
    sweep, out = local_sweep
    row = next(
        r
        for r in read_rows(out)
        if r["scene"] == "scenes/tiny2.toml" and r["seed"] == 1 and r["pattern.params"] == "paper"
    )
    metrics_path = tmp_path / "metrics.json"
    scene = sweep.parent / "scenes" / "tiny2.toml"
    result = ehgrn(
        "run", scene, "--set", "seed=1", "--set", "pattern.params=paper", "--metrics", metrics_path
    )
    assert result.returncode == 0, result.stderr
    single = json.loads(metrics_path.read_text())
    single["scene_name"] = single.pop("scene")
    assert {key: row[key] for key in comparable(single)} == comparable(single)
    assert single["robots"] == 6


@pytest.mark.slow  # a CLI in a subprocess or a pool of workers
def test_ray_local_instance_gives_the_same_rows_as_local_workers(local_sweep, tmp_path):
    sweep, out = local_sweep
    run_sweep(sweep, tmp_path / "ray", workers=1, ray=LOCAL_RAY, logs=True)
    local = {row["run"]: comparable(row) for row in read_rows(out)}
    remote = {row["run"]: comparable(row) for row in read_rows(tmp_path / "ray")}
    assert len(remote) == 12
    assert remote == local
    logs = sorted(path.stem for path in (tmp_path / "ray" / "logs").glob("*.mcap"))
    assert logs == sorted(local)


def test_run_id_changes_with_the_scene_text_and_is_stable_otherwise(tmp_path):
    sweep = write_tiny_sweep(tmp_path)
    first = [spec.run for spec in load_sweep(sweep).runs]
    assert first == [spec.run for spec in load_sweep(sweep).runs]
    scene = tmp_path / "scenes" / "tiny0.toml"
    scene.write_text(scene.read_text().replace("duration = 2.0", "duration = 2.5"))
    second = [spec.run for spec in load_sweep(sweep).runs]
    changed = {run for run in first if run not in second}
    assert len(changed) == 4  # the edited scene's 2 seeds x 2 parameter sets
    assert len(set(second)) == 12


def test_grid_path_values_resolve_from_the_sweep_file(tmp_path, monkeypatch):
    params = json.loads((ROOT / "ehgrn" / "params" / "paper.json").read_text())
    (tmp_path / "sets").mkdir()
    (tmp_path / "sets" / "mine.json").write_text(json.dumps(params))
    sweep = write_tiny_sweep(tmp_path)
    sweep.write_text(sweep.read_text().replace('"default", "paper"', '"sets/mine.json"'))
    monkeypatch.chdir(tmp_path / "scenes")  # not the sweep file's folder
    runs = load_sweep(sweep).runs
    assert len(runs) == 6
    assert all(run.grid == {"pattern.params": "sets/mine.json"} for run in runs)
    assert all(str((tmp_path / "sets" / "mine.json").resolve()) in run.scene_text for run in runs)
    paper = next(
        r for r in load_sweep(write_tiny_sweep(tmp_path / "b")).runs if "paper" in r.grid.values()
    )
    assert runs[0].genome == paper.genome


BAD_SWEEPS = {
    "unknown field path": (
        'scenes = ["scenes/*.toml"]\n[grid]\n"swarm.colour" = [1]\n',
        "swarm.colour",
    ),
    "wrong value type": (
        'scenes = ["scenes/*.toml"]\n[grid]\n"swarm.count" = ["many"]\n',
        "integer",
    ),
    "empty scene list": ("scenes = []\n", "scenes"),
    "glob matches nothing": ('scenes = ["family/*.toml"]\n', "matches no file"),
    "unknown sweep key": ('scenes = ["scenes/*.toml"]\nseed = [1]\n', "seed"),
    "bad seeds": ('scenes = ["scenes/*.toml"]\nseeds = [-1]\n', "seeds[0]"),
    "grid not a list": ('scenes = ["scenes/*.toml"]\n[grid]\n"swarm.count" = 5\n', "list"),
    "params file missing": (
        'scenes = ["scenes/*.toml"]\n[grid]\n"pattern.params" = ["nowhere.json"]\n',
        "pattern.params",
    ),
}


@pytest.mark.slow  # a CLI in a subprocess or a pool of workers
@pytest.mark.parametrize("case", sorted(BAD_SWEEPS))
def test_bad_sweep_files_are_refused_in_one_line_and_write_nothing(tmp_path, case):
    text, expected = BAD_SWEEPS[case]
    write_tiny_sweep(tmp_path)
    sweep = tmp_path / "bad.toml"
    sweep.write_text(text)
    result = ehgrn("sweep", sweep, "--out", tmp_path / "out")
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and str(sweep) in lines[0] and expected in lines[0], lines
    assert not (tmp_path / "out").exists()


def test_a_new_table_can_be_created_but_parse_scene_still_judges_it(tmp_path):
    """An override may create a table; the scene schema (not the override) decides."""
    sweep = write_tiny_sweep(tmp_path)
    sweep.write_text(sweep.read_text() + '"rates.log_hz" = [5.0]\n')
    runs = load_sweep(sweep).runs
    assert all("[rates]" in run.scene_text and "log_hz = 5.0" in run.scene_text for run in runs)


@pytest.mark.slow  # a CLI in a subprocess or a pool of workers
def test_an_existing_results_folder_needs_resume(local_sweep):
    sweep, out = local_sweep
    before = (out / "results.parquet").read_bytes()
    result = ehgrn("sweep", sweep, "--out", out)
    assert result.returncode == 2 and "--resume" in result.stderr
    assert (out / "results.parquet").read_bytes() == before


def test_rows_read_while_the_sweep_rewrites_its_results_are_one_whole_version(tmp_path):
    """A reader (a test waiting for rows, sweep-report, --resume) racing the sweep's atomic
    rewrites sees one version or the other, never the footer of one with the pages of the
    other (pq.read_table on a path opens it twice: "Couldn't deserialize thrift")."""

    def rows(count: int) -> list[dict]:
        return [
            {"run": f"{index:016x}", "seed": index, "error": None, "scene_text": "x" * 40 * count}
            for index in range(count)
        ]

    versions = [rows(3), rows(5)]
    results = Results(tmp_path, "race", (), versions[0])
    results.write()
    stop = threading.Event()

    def rewrite() -> None:
        index = 0
        while not stop.is_set():
            results.rows = versions[index % 2]
            results.write()
            index += 1

    keys = ("run", "seed", "error", "scene_text")
    expected = [[{key: row[key] for key in keys} for row in version] for version in versions]
    counts = {3: 0, 5: 0}
    writer = threading.Thread(target=rewrite)
    writer.start()
    try:
        deadline = time.monotonic() + 120.0  # a guard against a hang, not a timing
        while min(counts.values()) < 100 and time.monotonic() < deadline:
            read = [{key: row[key] for key in keys} for row in read_rows(tmp_path)]
            assert read in expected
            counts[len(read)] += 1
    finally:
        stop.set()
        writer.join()
    assert min(counts.values()) >= 100, counts


def wait_for_rows(out: Path, process: subprocess.Popen, deadline_s: float = 120.0) -> int:
    """Block until the sweep has recorded at least one row (a state, not a sleep)."""
    results = out / "results.parquet"
    return wait_for(
        lambda: results.exists() and len(read_rows(out)), process, "a recorded row", deadline_s
    )


def start_sweep(sweep: Path, out: Path, *extra) -> subprocess.Popen:
    return start_cli(
        "sweep", sweep, "--out", out, "--workers", "1", *extra, text=True, new_session=True
    )


@pytest.mark.slow  # a CLI in a subprocess or a pool of workers
def test_sigkill_mid_sweep_then_resume_runs_every_run_exactly_once(tmp_path):
    sweep = write_tiny_sweep(tmp_path, seeds=(0, 1, 2, 3))
    out = tmp_path / "out"
    process = start_sweep(sweep, out)
    wait_for_rows(out, process)
    os.killpg(process.pid, signal.SIGKILL)  # the driver and its workers, at once
    process.wait()
    kept = read_rows(out)
    assert 1 <= len(kept) < 24
    result = ehgrn("sweep", sweep, "--out", out, "--workers", "2", "--resume")
    assert result.returncode == 0, result.stderr
    runs = [row["run"] for row in read_rows(out)]
    assert sorted(runs) == sorted(spec.run for spec in load_sweep(sweep).runs)
    assert len(runs) == len(set(runs)) == 24
    assert {row["run"] for row in kept} <= set(runs)


@pytest.mark.slow  # a CLI in a subprocess or a pool of workers
def test_ctrl_c_stops_the_sweep_with_130_and_keeps_finished_rows(tmp_path):
    sweep = write_tiny_sweep(tmp_path, seeds=(0, 1, 2, 3))
    out = tmp_path / "out"
    process = start_sweep(sweep, out)
    wait_for_rows(out, process)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=60)
    assert process.returncode == 130, stderr
    rows = read_rows(out)
    assert 1 <= len(rows) < 24 and len({row["run"] for row in rows}) == len(rows)


def test_a_deadline_waits_while_numba_holds_its_compiler_lock():
    """The alarm falls due while the lock is held (as while a kernel compiles or loads from
    its cache, where llvmlite's ctypes callbacks would swallow the exception and break
    LLVM): nothing is raised there, and the deadline raises soon after the lock is free."""
    from ehgrn.sweep.worker import RunTimeout, _deadline

    with _deadline(0.05):
        delay, raised = interrupted_after_compiler_lock(0.3, lambda: None)
    assert isinstance(raised, RunTimeout)
    assert str(raised) == "run timed out after 0.05 s"
    assert delay < 1.0


@pytest.mark.slow  # a CLI in a subprocess or a pool of workers
def test_a_run_over_its_timeout_becomes_an_error_row(tmp_path):
    # 1000 s of simulation: at least 3 s of wall time even with warm kernels and a reused
    # world (30 s took 0.09 s warm, under the 0.2 s deadline: docs/testing.md)
    sweep = write_tiny_sweep(tmp_path, seeds=(0,), duration=1000.0)
    sweep.write_text(sweep.read_text().replace("tiny*.toml", "tiny0.toml"))
    results = run_sweep(sweep, tmp_path / "out", workers=1, run_timeout=0.2)
    rows = results.rows
    assert len(rows) == 2
    errors = [row["error"] for row in rows]
    assert all("timed out after 0.2 s" in (e or "") for e in errors), errors
    assert not any(row["success"] for row in rows)
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["succeeded"] == 0


@pytest.mark.slow  # a CLI in a subprocess or a pool of workers
def test_sweep_report_groups_by_a_grid_field_and_plots(local_sweep, tmp_path):
    _, out = local_sweep
    plot = tmp_path / "report.png"
    result = ehgrn("sweep-report", out, "--by", "pattern.params", "--plot", plot)
    assert result.returncode == 0, result.stderr
    lines = result.stdout.strip().splitlines()
    assert lines[0].startswith("| pattern.params | runs |")
    body = {line.split("|")[1].strip(): line for line in lines[2:]}
    assert set(body) == {"default", "paper"}
    assert all(line.split("|")[2].strip() == "6" for line in body.values())
    assert plot.stat().st_size > 0
    both = ehgrn("sweep-report", out, "--by", "scene,pattern.params").stdout.strip().splitlines()
    assert both[0].startswith("| scene / pattern.params |")
    assert len(both) == 2 + 6 and all(line.split("|")[2].strip() == "2" for line in both[2:])
    bad = ehgrn("sweep-report", out, "--by", "swarm.colour")
    assert bad.returncode == 2 and "swarm.colour" in bad.stderr


def test_wilson_interval_matches_its_closed_form():
    low, high = wilson_interval(5, 10)
    assert low == pytest.approx(0.2366, abs=1e-4) and high == pytest.approx(0.7634, abs=1e-4)
    assert wilson_interval(0, 6) == (0.0, pytest.approx(0.3903, abs=1e-4))
    assert wilson_interval(6, 6) == (pytest.approx(0.6097, abs=1e-4), 1.0)
    low, high = wilson_interval(95, 100)
    assert low == pytest.approx(0.8882, abs=1e-4) and high == pytest.approx(0.9785, abs=1e-4)


GOOD = {
    "entrapment_ratio": 0.9,
    "max_gap_deg": 60.0,
    "robots": 20,
    "robot_collisions": 3,
    "max_speed": 0.8,
    "min_obstacle_clearance": None,
}


@pytest.mark.parametrize(
    ("change", "expected"),
    [
        ({}, True),
        ({"complete": True, "obstacle_contacts": 0, "min_obstacle_clearance": 0.5}, True),
        ({"complete": False}, False),
        ({"entrapment_ratio": 0.849}, False),
        ({"max_gap_deg": 90.5}, False),
        ({"obstacle_contacts": 1}, False),
        ({"min_obstacle_clearance": 0.0}, False),
        ({"robot_collisions": 4}, False),
        ({"robots": 40, "robot_collisions": 6}, True),
        ({"max_speed": 0.8 * 1.025 + 1e-6}, False),
    ],
)
def test_success_rule_of_the_contract(change, expected):
    assert succeeded({**GOOD, **change}, max_speed=0.8) is expected


TWO_NODES = """
set -eu
ip link set lo up
ray_dir=$(mktemp -d /tmp/ehgrn-ray.XXXX)
trap 'ray stop --force >/dev/null 2>&1 || true; rm -rf "$ray_dir"' EXIT
common="--num-cpus 1 --node-ip-address 127.0.0.1 --object-store-memory 100000000"
ray start --head --port {port} --temp-dir "$ray_dir" --include-dashboard false \
  --disable-usage-stats $common >/dev/null
ray start --address 127.0.0.1:{port} $common >/dev/null
python -c "import ray; ray.init(address='127.0.0.1:{port}'); \
print('alive nodes:', sum(node['Alive'] for node in ray.nodes()))"
python -m ehgrn.cli sweep {sweep} --out {out} --ray 127.0.0.1:{port} --logs
"""


@pytest.mark.slow
@pytest.mark.skipif(os.geteuid() != 0, reason="unshare -n needs root")
def test_two_node_ray_cluster_in_a_network_namespace(local_sweep, tmp_path):
    """Head and worker node (one CPU each) on 127.0.0.1 inside a network and PID namespace
    made here: when the script ends, however it ends, every Ray process in it ends too."""
    sweep, local_out = local_sweep
    out = tmp_path / "cluster"
    script = TWO_NODES.format(port=6390, sweep=sweep, out=out)
    env = {
        **os.environ,
        "PATH": f"{Path(sys.executable).parent}:{os.environ['PATH']}",
        "RAY_AUTH_MODE": "token",
    }
    result = subprocess.run(
        [
            "unshare",
            "--net",
            "--pid",
            "--fork",
            "--mount-proc",
            "--kill-child",
            "bash",
            "-c",
            script,
        ],
        capture_output=True,
        text=True,
        env=env,
        timeout=600,
    )
    assert result.returncode == 0, result.stderr[-3000:]
    assert "alive nodes: 2" in result.stdout
    remote = {row["run"]: comparable(row) for row in read_rows(out)}
    assert remote == {row["run"]: comparable(row) for row in read_rows(local_out)}
    assert len(list((out / "logs").glob("*.mcap"))) == 12


def descendants(pid: int) -> set[int]:
    """Process ids below ``pid``, read from /proc."""
    parents: dict[int, list[int]] = {}
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                stat = (entry / "stat").read_text()
            except OSError:
                continue
            parent = int(stat.rsplit(")", 1)[1].split()[1])
            parents.setdefault(parent, []).append(int(entry.name))
    found, todo = set(), [pid]
    while todo:
        children = parents.get(todo.pop(), [])
        found.update(children)
        todo.extend(children)
    return found


def identity(pid: int) -> tuple[int, str] | None:
    """(pid, start time) of a live process, or None: a reused pid is not the same process."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return None if fields[0] == "Z" else (pid, fields[19])


def command(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()[:200]
    except OSError:
        return "?"


@pytest.mark.slow
def test_ctrl_c_stops_a_ray_instance_the_sweep_started(tmp_path):
    sweep = write_tiny_sweep(tmp_path, seeds=(0, 1, 2, 3))
    out = tmp_path / "out"
    process = start_sweep(sweep, out, "--ray")
    wait_for_rows(out, process, deadline_s=300)
    started = {identity(pid) for pid in descendants(process.pid)} - {None}
    assert started  # the Ray instance's processes (GCS, raylet, workers)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr[-2000:]

    def survivors() -> list[str]:
        return [command(pid) for pid, start in started if identity(pid) == (pid, start)]

    deadline = time.monotonic() + 60
    while survivors() and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not survivors()
    assert 1 <= len(read_rows(out)) < 24


@pytest.mark.slow  # a CLI in a subprocess or a pool of workers
def test_a_worker_that_dies_gives_one_error_row_and_the_sweep_goes_on(tmp_path):
    sweep = write_tiny_sweep(tmp_path, seeds=(0, 1, 2, 3))
    out = tmp_path / "out"
    process = start_sweep(sweep, out)
    wait_for_rows(out, process)
    workers = [
        pid
        for pid in descendants(process.pid)
        if b"spawn_main" in Path(f"/proc/{pid}/cmdline").read_bytes()
        and b"resource_tracker" not in Path(f"/proc/{pid}/cmdline").read_bytes()
    ]
    assert len(workers) == 1
    os.kill(workers[0], signal.SIGKILL)  # as the OOM killer would
    _, stderr = process.communicate(timeout=300)
    assert process.returncode == 0, stderr
    rows = read_rows(out)
    assert sorted(row["run"] for row in rows) == sorted(spec.run for spec in load_sweep(sweep).runs)
    errors = [row["error"] for row in rows if row["error"] is not None]
    assert errors == ["worker process died (exit code -9)"]


def test_a_world_reused_across_seeds_runs_as_a_new_one():
    """A worker compiles one world per variant; a later seed rewrites only its spawn
    keyframe, so its run equals one on a freshly built world (and the start differs)."""
    from ehgrn.observers.metrics_observer import MetricsObserver
    from ehgrn.scene import parse_scene
    from ehgrn.sim.simulation import Simulation
    from ehgrn.sweep.worker import _arena_for

    first = parse_scene(TINY_SCENE.format(index=0, count=5, duration=1.0), "tiny.toml")
    second = parse_scene(first.text.replace("seed = 0", "seed = 7"), "tiny.toml")
    shared = _arena_for(first)
    assert _arena_for(second) is shared
    Simulation(first, arena=shared).run()

    runs = []
    for arena in (shared, None):
        metrics = MetricsObserver()
        simulation = Simulation(second, observers=[metrics], arena=arena)
        simulation.run()
        runs.append((comparable(metrics.metrics), simulation.poses()[0].copy()))
    assert runs[0][0] == runs[1][0]
    assert (runs[0][1] == runs[1][1]).all()
    assert not (Simulation(first).start_poses == Simulation(second).start_poses).all()
