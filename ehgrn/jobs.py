"""The jobs behind the CLI commands, callable from Python with the same arguments."""

from __future__ import annotations

import signal
from collections.abc import Mapping
from pathlib import Path

from ehgrn.errors import InputError
from ehgrn.interrupts import as_interrupt
from ehgrn.observers.metrics_observer import MetricsObserver
from ehgrn.observers.overlay import SNAPSHOT_SIZE
from ehgrn.outputs import check_extra, check_outputs, write_json
from ehgrn.scene import Scene, load_scene
from ehgrn.upper.genome import resolve_genome
from ehgrn.upper.pattern import PatternField, generate_patterns


def scene_pattern(scene: Scene, time: float = 0.0, params: str | None = None) -> PatternField:
    """The upper layer alone on the scene's targets and obstacles at ``time`` (s)."""
    if params:
        genome = resolve_genome(params, "command line", "--params")
    else:
        genome = resolve_genome(scene.params, scene.source)
    obstacles = scene.obstacle_positions(time)
    return generate_patterns(
        scene.target_positions(time),
        obstacles if scene.obstacles_in_upper_layer else obstacles[:0],
        genome,
        scene.robot_count,
        requirement=scene.requirement,
        fitness_obstacles=obstacles,
    )


def pattern_job(
    scene_path: str | Path,
    time: float = 0.0,
    params: str | None = None,
    json_path: str | Path | None = None,
    png_path: str | Path | None = None,
) -> PatternField:
    check_outputs(
        {"SCENE": scene_path, "--params": _params_file(params)},
        {"--json": json_path, "--png": png_path},
    )
    if png_path:
        check_extra("matplotlib", "--png", "plot")
    scene = load_scene(scene_path)
    result = scene_pattern(scene, time, params)
    if json_path:
        write_json(json_path, {"scene": scene.name, "time": time, **result.to_dict()})
    if png_path:
        from ehgrn.plotting import draw_pattern_panels

        draw_pattern_panels(
            result,
            scene.target_positions(time),
            scene.obstacle_positions(time),
            png_path,
            title=f"{scene.name} at t = {time:g} s",
        )
    return result


def _params_file(params: str | None) -> str | None:
    from ehgrn.upper.genome import PRESETS

    return params if params and params not in PRESETS else None


def snapshot_paths(times: list[float] | None, directory: str | Path | None) -> dict[str, Path]:
    """The snapshot file of each time (contract: ``t{T:06.2f}.png``), one per distinct name."""
    from ehgrn.observers.render import snapshot_name

    return {f"--snapshots {t:g}": Path(directory or ".") / snapshot_name(t) for t in (times or [])}


def _distinct_times(times: list[float] | None) -> list[float]:
    """Times whose snapshot names differ (the first of each name is kept), in order."""
    from ehgrn.observers.render import snapshot_name

    chosen: dict[str, float] = {}
    for t in times or []:
        chosen.setdefault(snapshot_name(t), t)
    return sorted(chosen.values())


def run_job(
    scene_path: str | Path,
    metrics_path: str | Path | None = None,
    log_path: str | Path | None = None,
    snapshot_times: list[float] | None = None,
    snapshot_dir: str | Path | None = None,
    progress: bool = False,
    snapshot_size: tuple[int, int] = SNAPSHOT_SIZE,
    overrides: Mapping[str, object] | None = None,
    live: str | None = None,
    pace: float | None = None,
) -> dict:
    """Simulate a scene headless; write its log, snapshots and metrics where asked.

    ``overrides`` set dotted scene fields first (``--set``; a file value is taken from the
    current folder). ``live`` (``HOST:PORT``) also serves the run to Foxglove while it
    simulates; ``pace`` holds it at that multiple of real time (default 1 with ``live``, else
    unpaced). SIGTERM is handled like Ctrl-C: the log is finished and the interruption
    re-raised. A physics blow-up finishes the log as far as it got (``complete: false``) and
    writes no metrics. Every output path is checked before any work (``check_outputs``).
    """
    import sys

    from ehgrn.observers.mcap_log import McapLogger
    from ehgrn.observers.snapshots import SnapshotObserver
    from ehgrn.sim.simulation import Simulation

    snapshot_times = _distinct_times(snapshot_times)
    check_outputs(
        {"SCENE": scene_path},
        {
            "--log": log_path,
            "--metrics": metrics_path,
            **snapshot_paths(snapshot_times, snapshot_dir),
        },
        {"--snapshot-dir": snapshot_dir if snapshot_times else None},
    )
    scene = load_scene(scene_path)
    if overrides:
        from ehgrn.overrides import overridden_scene, resolve_path_values

        values = resolve_path_values(overrides, Path.cwd())
        scene = overridden_scene(scene.text, values, str(scene_path))
    genome = resolve_genome(scene.params, scene.source)
    if snapshot_times and any(t > scene.duration for t in snapshot_times):
        raise InputError(
            scene.source, "--snapshots", f"times must lie within [0, {scene.duration:g}] s"
        )
    address = _live_address(live, pace)
    if progress:
        print(f"ehgrn: building the model of {scene.robot_count} robots", file=sys.stderr)
    metrics = MetricsObserver()
    simulation = Simulation(scene, genome, observers=[metrics])
    server = _start_live(scene, address)
    try:
        if log_path:
            simulation.observers.append(McapLogger.of(log_path, simulation))
        if snapshot_times:
            simulation.observers.append(
                SnapshotObserver(snapshot_times, snapshot_dir or ".", *snapshot_size)
            )
        _add_pace_and_live(simulation, server, pace)
        with as_interrupt(signal.SIGTERM):
            simulation.run(progress=progress)
    finally:
        if server is not None:  # also when stopped before the run began
            server.finish()
    if metrics_path:
        write_json(metrics_path, metrics.metrics)
    return metrics.metrics


# Live view (contract section 8) --------------------------------------------------------
def _live_address(live: str | None, pace: float | None) -> tuple[str, int] | None:
    """Check ``--live`` and ``--pace``, and that the port is free, before anything runs."""
    import math

    if pace is not None and not (math.isfinite(pace) and pace > 0):
        raise InputError("command line", "--pace", f"must be a positive number, got {pace}")
    if live is None:
        return None
    from ehgrn.observers.live import check_port_free, parse_address

    host, port = parse_address(live)
    check_port_free(host, port)
    return host, port


def _start_live(scene: Scene, address: tuple[str, int] | None):
    if address is None:
        return None
    import sys

    from ehgrn.observers.channels import run_channels
    from ehgrn.observers.live import LiveServer

    server = LiveServer(*address, run_channels(scene))
    print(f"ehgrn: live view on ws://{server.address} (Foxglove: Open connection)", file=sys.stderr)
    return server


def _add_pace_and_live(simulation, server, pace: float | None) -> None:
    """The pacer goes before the server, so no message leaves ahead of the pace."""
    from ehgrn.observers.pace import Pacer

    if pace is None and server is not None:
        pace = 1.0
    if pace is not None:
        simulation.observers.append(Pacer(pace))
    if server is not None:
        simulation.observers.append(server)


def replay_job(
    log_path: str | Path,
    snapshot_times: list[float],
    snapshot_dir: str | Path,
    video_path: str | Path | None = None,
    snapshot_size: tuple[int, int] = SNAPSHOT_SIZE,
) -> list[Path]:
    """Render snapshots (and optionally a video) from a log without simulating."""
    from ehgrn.observers.replay import replay

    snapshot_times = _distinct_times(snapshot_times)
    check_outputs(
        {"LOG": log_path},
        {"--video": video_path, **snapshot_paths(snapshot_times, snapshot_dir)},
        {"--snapshot-dir": snapshot_dir if snapshot_times else None},
    )
    if video_path:
        check_extra("imageio", "--video", "video")
        check_extra("imageio_ffmpeg", "--video", "video")
    return replay(log_path, snapshot_times, snapshot_dir, video_path, snapshot_size)


def recover_job(log_path: str | Path, output: str | Path) -> dict:
    """Rewrite an unfinished or damaged log as a finished, indexed one."""
    from ehgrn.observers.recover import recover

    return recover(log_path, output)


def metrics_job(log_path: str | Path, json_path: str | Path | None = None) -> dict:
    from ehgrn.observers.log_reader import read_log

    check_outputs({"LOG": log_path}, {"--json": json_path})
    metrics = read_log(log_path).metrics()
    if json_path:
        write_json(json_path, metrics)
    return metrics


def export_job(scene_path: str | Path, output: str | Path) -> None:
    """Write the assembled MuJoCo model of a scene as MJCF."""
    import numpy as np

    from ehgrn.outputs import atomic_path
    from ehgrn.sim.arena import build_arena, spawn_poses

    check_outputs({"SCENE": scene_path}, {"--output": output})
    scene = load_scene(scene_path)
    arena = build_arena(scene, spawn_poses(scene, np.random.default_rng(scene.seed)))
    with atomic_path(output) as temporary:
        temporary.write_text(arena.spec.to_xml())


def family_job(out_dir: str | Path, count: int, seed: int, settings=None) -> list[Path]:
    """Write ``count`` random scenes drawn with ``seed`` (``ehgrn.family``)."""
    from ehgrn.family import write_family

    return write_family(out_dir, count, seed, settings)


def evolve_job(
    generations: int = 50,
    popsize: int = 200,
    parents: int = 100,
    seed: int = 0,
    out: str | Path = "evolved.json",
    checkpoint: str | Path | None = None,
    resume: bool = False,
    workers: int = 2,
    progress: bool = False,
    command: str = "",
) -> dict:
    """Evolve the upper layer; Ctrl-C or SIGTERM writes the best so far and re-raises."""
    from ehgrn.evolution.cmaes import EvolutionOptions, evolve, load_checkpoint, result_record

    for name, value, minimum in (
        ("--generations", generations, 1),
        ("--popsize", popsize, 2),
        ("--parents", parents, 1),
        ("--workers", workers, 1),
    ):
        if value < minimum:
            raise InputError("command line", name, f"must be >= {minimum}, got {value}")
    if parents > popsize:
        raise InputError("command line", "--parents", f"must not exceed --popsize ({popsize})")
    if not 0 <= seed < 2**32:
        raise InputError("command line", "--seed", f"must be in [0, 2^32), got {seed}")
    options = EvolutionOptions(
        generations=generations, popsize=popsize, parents=parents, seed=seed, workers=workers
    )
    checkpoint = checkpoint or f"{out}.checkpoint"
    check_outputs({}, {"--out": out, "--checkpoint": checkpoint})
    if resume and not Path(checkpoint).exists():
        raise InputError(str(checkpoint), "--resume", "no checkpoint to resume from")
    if resume:
        load_checkpoint(checkpoint)  # a damaged checkpoint is refused before any work
    try:
        with as_interrupt(signal.SIGTERM):
            state = evolve(options, checkpoint, resume, progress=progress)
    except KeyboardInterrupt:
        if Path(checkpoint).exists():  # the last whole generation, not one cut midway
            saved = load_checkpoint(checkpoint)
            write_json(out, result_record(saved, saved.options, command=command, interrupted=True))
        raise
    record = result_record(state, state.options, command=command)
    write_json(out, record)
    return record


# Sweeps (contract section 6) -------------------------------------------------------------
def sweep_job(
    sweep_path: str | Path,
    out: str | Path,
    workers: int | None = None,
    ray: str | None = None,
    resume: bool = False,
    run_timeout: float | None = None,
    logs: bool = False,
    progress: bool = False,
) -> dict:
    """Run a sweep into ``out``; returns its summary. SIGTERM ends it like Ctrl-C."""
    from ehgrn.sweep.driver import run_sweep
    from ehgrn.sweep.results import summary

    with as_interrupt(signal.SIGTERM):
        results = run_sweep(sweep_path, out, workers, ray, resume, run_timeout, logs, progress)
    return summary(results.rows)


def sweep_report_job(
    directory: str | Path, by: str | None = None, plot: str | Path | None = None
) -> str:
    """The grouped results table of a sweep (Markdown); with ``plot`` also a figure."""
    from ehgrn.sweep.report import format_report, load_report, plot_report

    table = load_report(directory, by)
    if plot:
        plot_report(table, by, plot)
    return format_report(table, by)
