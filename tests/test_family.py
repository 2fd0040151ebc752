"""``ehgrn family``: random scenes within the settings' ranges, reproducible, validated."""

from __future__ import annotations

from dataclasses import fields

import numpy as np
import pytest

from ehgrn.cli import build_parser, main
from ehgrn.family import FamilySettings, required_gap, write_family
from ehgrn.scene import load_scene, parse_scene
from ehgrn.sim.arena import spawn_poses


@pytest.fixture(scope="module")
def family(tmp_path_factory):
    out = tmp_path_factory.mktemp("family")
    return [load_scene(path) for path in write_family(out, 60, seed=5)]


def _track(trajectory, times) -> np.ndarray:
    """(samples, 2) positions at ``times``, all at once (``at`` interpolates arrays too)."""
    at = np.asarray(trajectory.at(times))
    return np.broadcast_to(at.T if at.ndim == 2 else at, (len(times), 2))


def _closest_approach(scene, obstacle, samples: int = 601) -> float:
    times = np.linspace(0, scene.duration, samples)
    track = _track(obstacle.trajectory, times)
    return min(
        float(np.min(np.linalg.norm(track - _track(t, times), axis=1))) for t in scene.targets
    )


def test_every_scene_lies_within_the_settings(family):
    s = FamilySettings()
    for scene in family:
        assert scene.duration == s.duration
        assert s.targets_min <= len(scene.targets) <= s.targets_max
        assert s.obstacles_min <= len(scene.obstacles) <= s.obstacles_max
        assert s.robots_min <= scene.robot_count <= s.robots_max
        assert s.comm_range_min <= scene.comm_range <= s.comm_range_max
        centre = np.mean([t.points[0] for t in scene.targets], axis=0)
        distance = np.linalg.norm(scene.spawn_center - centre)
        assert s.spawn_distance_min - 0.01 <= distance <= s.spawn_distance_max + 0.01
        for target in scene.targets:
            if len(target.times) > 1:
                speed = np.linalg.norm(np.diff(target.points, axis=0)) / np.ptp(target.times)
                assert speed <= s.target_speed_max + 1e-3
        for obstacle in scene.obstacles:
            assert s.obstacle_radius_min - 1e-3 <= obstacle.radius <= s.obstacle_radius_max + 1e-3
            path = obstacle.trajectory
            speed = np.linalg.norm(np.diff(path.points, axis=0)) / np.ptp(path.times)
            assert s.obstacle_speed_min - 1e-3 <= speed <= s.obstacle_speed_max + 1e-3
            assert _closest_approach(scene, obstacle) <= s.obstacle_miss_max + 0.05
            start = path.at(0.0)
            assert np.linalg.norm(start - scene.spawn_center) > scene.spawn_radius + obstacle.radius
            end = path.at(scene.duration)
            for target in scene.targets:
                surface = np.linalg.norm(end - target.at(scene.duration)) - obstacle.radius
                assert surface >= s.end_clearance - 0.01


def test_the_family_covers_its_ranges(family):
    counts = [scene.robot_count for scene in family]
    assert min(counts) < 30 and max(counts) > 80
    assert {len(scene.targets) for scene in family} == {1, 2, 3}
    assert {len(scene.obstacles) for scene in family} == {0, 1, 2}
    moving = [len(t.times) > 1 for scene in family for t in scene.targets]
    assert any(moving) and not all(moving)
    approaches = [_closest_approach(scene, o) for scene in family for o in scene.obstacles]
    assert min(approaches) < 0.05, "some obstacle must cross a target's centre"
    assert max(approaches) > 1.0


def test_the_largest_swarm_can_be_spawned(family):
    scene = max(family, key=lambda scene: scene.robot_count)
    poses = spawn_poses(scene, np.random.default_rng(scene.seed))
    assert poses.shape == (scene.robot_count, 3)


def test_same_seed_same_files_and_another_seed_others(tmp_path):
    first = [p.read_text() for p in write_family(tmp_path / "a", 4, seed=9)]
    second = [p.read_text() for p in write_family(tmp_path / "b", 4, seed=9)]
    third = [p.read_text() for p in write_family(tmp_path / "c", 4, seed=10)]
    assert first == second
    assert first != third


def test_every_setting_is_a_flag_and_is_used(tmp_path):
    parser = build_parser()
    arguments = parser.parse_args(
        ["family", str(tmp_path), "--robots-min", "7", "--robots-max", "7"]
    )
    assert {f.name for f in fields(FamilySettings)} <= set(vars(arguments))
    assert (
        main(
            [
                "family",
                str(tmp_path),
                "--count",
                "3",
                "--robots-min",
                "7",
                "--robots-max",
                "7",
                "--obstacles-min",
                "2",
            ]
        )
        == 0
    )
    scenes = [load_scene(p) for p in sorted(tmp_path.glob("*.toml"))]
    assert len(scenes) == 3
    assert all(s.robot_count == 7 and len(s.obstacles) == 2 for s in scenes)


@pytest.mark.parametrize(
    "flags",
    [
        ["--targets-min", "4"],
        ["--robots-min", "0"],
        ["--crossing-fraction", "1.5"],
        ["--obstacle-radius-min", "-1"],
        ["--passing-time-max", "90"],
        ["--end-clearance", "-1"],
        ["--count", "0"],
    ],
)
def test_bad_settings_exit_2_and_write_nothing(tmp_path, capsys, flags):
    out = tmp_path / "out"
    assert main(["family", str(out), *flags]) == 2
    message = capsys.readouterr().err.strip()
    assert message.startswith("ehgrn: ") and "\n" not in message
    assert not out.exists()


def _one_obstacle(surface: float, radius: float = 0.5) -> str:
    """A 60 s scene: one target at the origin, one still obstacle ``surface`` m from it."""
    return (
        'name = "gap"\nduration = 60.0\n[swarm]\ncount = 10\n[swarm.spawn]\n'
        "center = [-9.0, 0.0]\nradius = 1.0\n[[targets]]\nposition = [0.0, 0.0]\n"
        f"[[obstacles]]\nradius = {radius}\nposition = [{surface + radius}, 0.0]\n"
    )


@pytest.mark.parametrize(
    ("surface", "expected"),
    [
        (6.05, 0.0),  # beyond d_min + d_obs_min: a closed ring at d_min keeps d_obs_min
        # at 5 m the bearings within acos(14 / 22) = 50.5 deg of the obstacle are blocked at
        # every radius of [2, 4] m (the nearest allowed point is at d_min): 101 deg
        (5.0, 2 * np.degrees(np.arccos(14 / 22))),
        (-0.1, 360.0),  # the obstacle covers the target: no bearing keeps d_obs_min
    ],
)
def test_required_gap_is_the_arc_no_ring_in_the_band_can_cover(surface, expected):
    scene = parse_scene(_one_obstacle(surface), "gap")
    assert required_gap(scene, 60.0) == pytest.approx(expected, abs=1.0)


def test_the_drawn_family_never_requires_a_gap_at_the_end(family):
    assert max(required_gap(scene, scene.duration) for scene in family) == 0.0
