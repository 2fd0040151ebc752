"""Regression suite: every shipped scene runs headless and must meet its thresholds and stay
within tolerance of its golden metrics (tests/golden/metrics.json: per key the envelope of
runs on each of numpy's SIMD paths, rewritten only by tools/update_goldens.py in a commit that
says why)."""

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from ehgrn.contrast import fig5_contrast
from ehgrn.jobs import run_job
from ehgrn.metrics import largest_gaps
from ehgrn.observers.metrics_observer import MetricsObserver
from ehgrn.regression import GOLDEN_TOLERANCES, golden_view, within_envelope
from ehgrn.scene import load_scene
from ehgrn.sim.arena import BODY_RADIUS
from ehgrn.sim.simulation import Simulation

from .conftest import ROOT, SCENES

GOLDEN = json.loads((ROOT / "tests" / "golden" / "metrics.json").read_text())
SCENE_NAMES = sorted(path.stem for path in SCENES.glob("*.toml"))
EXPECTED_PATTERNS = {"fig6_pattern_split": 2}


@pytest.fixture(scope="module")
def scene_metrics():
    cache = {}

    def metrics(name: str) -> dict:
        if name not in cache:
            cache[name] = run_job(SCENES / f"{name}.toml")
        return cache[name]

    return metrics


def test_every_scene_has_a_golden_record():
    assert sorted(GOLDEN) == SCENE_NAMES
    for name, envelopes in GOLDEN.items():
        assert sorted(envelopes) == sorted(GOLDEN_TOLERANCES), name
        for key, envelope in envelopes.items():
            assert (envelope["low"] is None) == (envelope["high"] is None), (name, key)
            assert envelope["low"] is None or envelope["low"] <= envelope["high"], (name, key)


def test_the_goldens_tool_walks_numpys_simd_paths_from_the_top_to_the_baseline():
    tool = [sys.executable, str(ROOT / "tools" / "update_goldens.py"), "--paths"]

    def paths_with(disabled: list[str]) -> list[list[str]]:
        environment = dict(os.environ, NPY_DISABLE_CPU_FEATURES=" ".join(disabled))
        return json.loads(
            subprocess.run(tool, env=environment, capture_output=True, text=True, check=True).stdout
        )

    paths = paths_with([])
    assert paths[0] == []
    for shorter, longer in zip(paths, paths[1:], strict=False):
        assert len(longer) == len(shorter) + 1 and longer[1:] == shorter
    assert paths_with(paths[-1]) == [[]]  # the last path is numpy's baseline: none left


@pytest.mark.slow
@pytest.mark.parametrize("name", SCENE_NAMES)
def test_scene_meets_its_thresholds(name, scene_metrics):
    metrics = scene_metrics(name)
    scene = load_scene(SCENES / f"{name}.toml")
    assert metrics["entrapment_ratio"] >= 0.9
    assert metrics["max_gap_deg"] <= 60.0
    assert metrics["robot_collisions"] == 0
    assert metrics["max_speed"] <= scene.max_speed
    assert metrics["pattern_count"] == EXPECTED_PATTERNS.get(name, 1)
    if scene.obstacles and scene.safety:
        assert metrics["min_obstacle_clearance"] > 0, "no robot touches an obstacle"
    elif scene.obstacles:
        # the paper's lower layer alone (Fig. 5a) grazes the obstacle on some seeds and
        # floating-point paths (docs/testing.md); its repulsion (Eq. 14) still keeps every
        # robot's centre out of the obstacle
        assert metrics["min_obstacle_clearance"] > -BODY_RADIUS
    else:
        assert metrics["min_obstacle_clearance"] is None


@pytest.mark.slow
@pytest.mark.parametrize("name", SCENE_NAMES)
def test_scene_stays_near_its_golden_metrics(name, scene_metrics):
    metrics = golden_view(scene_metrics(name))
    drifted = {
        key: (metrics[key], GOLDEN[name][key])
        for key in GOLDEN_TOLERANCES
        if not within_envelope(key, metrics[key], GOLDEN[name][key])
    }
    assert not drifted, f"{name}: (now, golden envelope) outside tolerance: {drifted}"


@pytest.mark.slow
@pytest.mark.parametrize("seed", [5, 6])
def test_the_safety_layer_keeps_fig5a_off_the_obstacle_where_the_lower_layer_alone_touches(seed):
    """Seeds 5 and 6 of Fig. 5a touch the obstacle with the lower layer alone (on this
    machine's AVX-512 path: docs/testing.md); with the safety layer no robot does."""
    metrics = run_job(
        SCENES / "fig5a_lower_layer_only.toml", overrides={"seed": seed, "swarm.safety": True}
    )
    assert metrics["obstacle_contacts"] == 0
    assert metrics["min_obstacle_clearance"] > 0


@pytest.mark.slow
def test_same_scene_and_seed_give_identical_metrics(scene_metrics):
    first = dict(scene_metrics("single_target"))
    second = run_job(SCENES / "single_target.toml")
    for key in ("wall_time", "real_time_factor"):
        first.pop(key)
        second.pop(key)
    assert first == second


def test_another_seed_gives_another_run():
    scene = load_scene(SCENES / "single_target.toml")
    import dataclasses

    starts = [Simulation(dataclasses.replace(scene, seed=seed)).start_poses for seed in (1, 2)]
    assert not np.allclose(starts[0], starts[1])


@pytest.mark.slow
def test_survivors_close_the_ring_after_failures():
    scene = load_scene(SCENES / "robot_failures.toml")
    metrics = MetricsObserver()
    simulation = Simulation(scene, observers=[metrics])
    simulation.run()
    last = metrics.rows[-1]
    survivors = last.positions[last.active]
    assert len(survivors) == 15
    assert largest_gaps(survivors, last.target_positions, 8.0).max() <= 60.0
    assert len(simulation.controller.leading_pattern.slots) == 15


@pytest.mark.slow
def test_fig5_adaptive_pattern_keeps_clear_of_the_obstacle_and_entraps():
    scene = load_scene(SCENES / "fig4_two_targets_moving_obstacle.toml")
    adaptive, lower_only = fig5_contrast(scene).values()
    # The adaptive run's closest approach is one robot (robot 10, at about 35 s) in every
    # variant of the same physics, but how close is chaotic: 0.99-2.22 m awake, asleep,
    # with the sleep gate (1 s, 0.5 s) and with 1 nm or 1 um of localisation noise; lower
    # layer only: 0.05-0.12 m (docs/model.md, "Loop overhead, sixth pass").
    assert adaptive["min_obstacle_clearance"] > lower_only["min_obstacle_clearance"] + 0.5
    assert adaptive["obstacle_intrusion"] < lower_only["obstacle_intrusion"]
    assert adaptive["entrapment_ratio"] >= 0.9
    assert 1 <= lower_only["robots_strayed"] < scene.robot_count, "a few robots pushed off"
