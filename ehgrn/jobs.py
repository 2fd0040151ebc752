"""The jobs behind the CLI commands, callable from Python with the same arguments."""

from __future__ import annotations

import signal
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from ehgrn.errors import InputError
from ehgrn.observers.metrics_observer import MetricsObserver
from ehgrn.observers.overlay import SNAPSHOT_SIZE
from ehgrn.outputs import write_json
from ehgrn.scene import Scene, load_scene
from ehgrn.upper.genome import resolve_genome
from ehgrn.upper.pattern import PatternField, generate_patterns


def scene_pattern(scene: Scene, time: float = 0.0, params: str | None = None) -> PatternField:
    """The upper layer alone on the scene's targets and obstacles at ``time`` (s)."""
    genome = resolve_genome(params or scene.params, scene.source)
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


def _terminate_as_interrupt(signum, frame) -> None:
    raise KeyboardInterrupt


@contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """Inside the block SIGTERM raises KeyboardInterrupt, so it ends a job like Ctrl-C."""
    previous = signal.signal(signal.SIGTERM, _terminate_as_interrupt)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


def run_job(
    scene_path: str | Path,
    metrics_path: str | Path | None = None,
    log_path: str | Path | None = None,
    snapshot_times: list[float] | None = None,
    snapshot_dir: str | Path | None = None,
    progress: bool = False,
    snapshot_size: tuple[int, int] = SNAPSHOT_SIZE,
) -> dict:
    """Simulate a scene headless; write its log, snapshots and metrics where asked.

    SIGTERM is handled like Ctrl-C: the log is finished and the interruption re-raised. A
    physics blow-up removes the log and writes no metrics.
    """
    from ehgrn.errors import SimulationError
    from ehgrn.observers.mcap_log import McapLogger
    from ehgrn.observers.snapshots import SnapshotObserver
    from ehgrn.sim.simulation import Simulation

    scene = load_scene(scene_path)
    genome = resolve_genome(scene.params, scene.source)
    if snapshot_times and any(t > scene.duration for t in snapshot_times):
        raise InputError(
            scene.source, "--snapshots", f"times must lie within [0, {scene.duration:g}] s"
        )
    metrics = MetricsObserver()
    simulation = Simulation(scene, genome, observers=[metrics])
    if log_path:
        simulation.observers.append(
            McapLogger(
                log_path,
                scene.text,
                scene.source,
                genome.to_dict(),
                simulation.start_poses,
                scene.seed,
            )
        )
    if snapshot_times:
        simulation.observers.append(
            SnapshotObserver(snapshot_times, snapshot_dir or ".", *snapshot_size)
        )
    try:
        with _sigterm_as_interrupt():
            simulation.run(progress=progress)
    except SimulationError:
        if log_path:
            Path(log_path).unlink(missing_ok=True)
        raise
    if metrics_path:
        write_json(metrics_path, metrics.metrics)
    return metrics.metrics


def replay_job(
    log_path: str | Path,
    snapshot_times: list[float],
    snapshot_dir: str | Path,
    video_path: str | Path | None = None,
    snapshot_size: tuple[int, int] = SNAPSHOT_SIZE,
) -> list[Path]:
    """Render snapshots (and optionally a video) from a log without simulating."""
    from ehgrn.observers.replay import replay

    return replay(log_path, snapshot_times, snapshot_dir, video_path, snapshot_size)


def metrics_job(log_path: str | Path, json_path: str | Path | None = None) -> dict:
    from ehgrn.observers.log_reader import read_log

    metrics = read_log(log_path).metrics()
    if json_path:
        write_json(json_path, metrics)
    return metrics


def export_job(scene_path: str | Path, output: str | Path) -> None:
    """Write the assembled MuJoCo model of a scene as MJCF."""
    import numpy as np

    from ehgrn.outputs import atomic_path
    from ehgrn.sim.arena import build_arena, spawn_poses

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
    options = EvolutionOptions(
        generations=generations, popsize=popsize, parents=parents, seed=seed, workers=workers
    )
    checkpoint = checkpoint or f"{out}.checkpoint"
    if resume and not Path(checkpoint).exists():
        raise InputError(str(checkpoint), "--resume", "no checkpoint to resume from")
    try:
        with _sigterm_as_interrupt():
            state = evolve(options, checkpoint, resume, progress=progress)
    except KeyboardInterrupt:
        if Path(checkpoint).exists():  # the last whole generation, not one cut midway
            saved = load_checkpoint(checkpoint)
            write_json(out, result_record(saved, saved.options, command=command, interrupted=True))
        raise
    record = result_record(state, state.options, command=command)
    write_json(out, record)
    return record
