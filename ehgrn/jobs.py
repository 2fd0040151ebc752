"""The jobs behind the CLI commands, callable from Python with the same arguments."""

from __future__ import annotations

from pathlib import Path

from ehgrn.observers.metrics_observer import MetricsObserver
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


def run_job(
    scene_path: str | Path,
    metrics_path: str | Path | None = None,
    progress: bool = False,
) -> dict:
    """Simulate a scene headless; returns its metrics and writes them if asked."""
    from ehgrn.sim.simulation import Simulation

    scene = load_scene(scene_path)
    genome = resolve_genome(scene.params, scene.source)
    metrics = MetricsObserver()
    simulation = Simulation(scene, genome, observers=[metrics])
    simulation.run(progress=progress)
    if metrics_path:
        write_json(metrics_path, metrics.metrics)
    return metrics.metrics
