"""Snapshots frame the action: the targets and the swarm, not every obstacle path."""

from types import SimpleNamespace

import matplotlib.image
import numpy as np
import pytest

from ehgrn.errors import InputError
from ehgrn.jobs import run_job, scene_pattern
from ehgrn.observers.framing import (
    FOLLOW_TIME,
    Frame,
    Framer,
    fixed_frame,
    motion_known_in_advance,
)
from ehgrn.observers.log_reader import read_log
from ehgrn.observers.overlay import SNAPSHOT_SIZE, Overlay
from ehgrn.observers.render import by_sector, edge_arrows
from ehgrn.scene import View, load_scene, parse_scene
from ehgrn.sim.arena import spawn_poses

from .conftest import MINIMAL_SCENE, SCENES

ASPECT = SNAPSHOT_SIZE[0] / SNAPSHOT_SIZE[1]

#: The issue's case: a ring of 40 robots, an obstacle that travels 32 m past it.
LONG_OBSTACLE = """
name = "long-obstacle"
duration = 40.0
seed = 2
[swarm]
count = 40
spawn = { center = [0.0, -8.0], radius = 3.0 }
[[targets]]
position = [0.0, 0.0]
[[obstacles]]
radius = 0.5
path = [[0.0, 16.0, 5.0], [40.0, -16.0, 5.0]]
"""


def _scenes():
    return sorted(SCENES.glob("*.toml"))


def _frame_of(scene) -> Frame:
    start = spawn_poses(scene, np.random.default_rng(scene.seed))
    return Framer(scene, start, ASPECT).frame


def _pattern_points(scene, time: float) -> np.ndarray:
    field = scene_pattern(scene, time)
    return np.vstack([p.slots for p in field.patterns] + [p.curve.samples for p in field.patterns])


# [view] -------------------------------------------------------------------------------------
def test_a_scene_without_view_is_framed_from_its_content_and_view_fixes_the_frame():
    assert parse_scene(MINIMAL_SCENE).view == View()
    scene = parse_scene(MINIMAL_SCENE + "[view]\ncenter = [1.0, -2.0]\nwidth = 30.0\n")
    assert scene.view == View((1.0, -2.0), 30.0)
    frame = _frame_of(scene)
    assert frame.width == 30.0 and np.allclose(frame.center, [1.0, -2.0])


@pytest.mark.parametrize(
    ("view", "field", "problem"),
    [
        ("center = [0.0, 0.0]\nwidth = 0.0", "view.width", "> 0"),
        ("center = [0.0, 0.0]\nwidth = -3.0", "view.width", "> 0"),
        ("center = [0.0, 0.0]\nwidth = nan", "view.width", "finite"),
        ('center = [0.0, 0.0]\nwidth = "wide"', "view.width", "number"),
        ("center = [0.0]\nwidth = 10.0", "view.center", "[x, y]"),
        ("center = [0.0, 0.0]", "view.width", "together"),
        ("width = 10.0", "view.center", "together"),
        ("center = [0.0, 0.0]\nwidth = 10.0\nzoom = 2.0", "view.zoom", "not a known key"),
    ],
)
def test_bad_view_values_name_field_and_problem(view, field, problem):
    with pytest.raises(InputError) as caught:
        parse_scene(f"{MINIMAL_SCENE}[view]\n{view}\n", "bad.toml")
    assert caught.value.field == field and problem in caught.value.problem


def test_view_must_be_a_table():
    with pytest.raises(InputError) as caught:
        parse_scene("view = 3\n" + MINIMAL_SCENE, "bad.toml")
    assert caught.value.field == "view"


# The fixed frame ------------------------------------------------------------------------------
def _known_motion(path) -> bool:
    return motion_known_in_advance(load_scene(path))


def test_a_shipped_scene_with_a_fleeing_target_gets_a_following_frame():
    fleeing = [path for path in _scenes() if not _known_motion(path)]
    assert fleeing, "scenes/ holds a fleeing-target scene"
    for path in fleeing:
        scene = load_scene(path)
        start = spawn_poses(scene, np.random.default_rng(scene.seed))
        assert not Framer(scene, start, ASPECT).fixed


@pytest.mark.parametrize("path", [p for p in _scenes() if _known_motion(p)], ids=lambda p: p.stem)
def test_every_shipped_scene_frames_its_converged_pattern_at_a_third_of_the_width(path):
    scene = load_scene(path)
    frame = _frame_of(scene)
    for time in (0.75 * scene.duration, scene.duration):
        points = _pattern_points(scene, time)
        assert np.ptp(points[:, 0]) >= frame.width / 3
        curves = np.vstack([p.curve.samples for p in scene_pattern(scene, time).patterns])
        assert not frame.outside(curves, ASPECT).any()
        assert not frame.outside(scene.target_positions(time), ASPECT).any()


def test_an_obstacle_travelling_32_m_does_not_shrink_the_ring():
    scene = parse_scene(LONG_OBSTACLE)
    frame = _frame_of(scene)
    points = _pattern_points(scene, scene.duration)
    assert np.ptp(points[:, 0]) >= frame.width / 3
    path = [scene.obstacle_positions(t)[0] for t in np.linspace(0, scene.duration, 41)]
    away = frame.outside(np.array(path), ASPECT, 0.5)
    assert away[0] and away[-1], "the far ends of the obstacle's path lie outside the frame"
    near_ring = np.array([np.hypot(*p) < 3.0 + 4.0 for p in path])
    assert not away[near_ring].any(), "it is inside while within d_obs_min of the ring"


def test_the_frame_is_one_for_the_whole_run():
    scene = load_scene(SCENES / "fig4_two_targets_moving_obstacle.toml")
    start = spawn_poses(scene, np.random.default_rng(scene.seed))
    framer = Framer(scene, start, ASPECT)
    first = framer.frame
    overlay = _overlay(0.0, np.array([[40.0, 40.0]]), np.zeros((1, 2)))
    assert framer.update(overlay) is first
    again = fixed_frame(scene, start, ASPECT)
    assert np.allclose(first.center, again.center) and first.width == again.width


def test_outside_points_become_arrows_on_the_frame_edge_pointing_at_them():
    frame = Frame(np.array([0.0, 0.0]), 12.0)
    half = frame.half_extents(ASPECT)
    points = np.array([[30.0, 0.0], [0.0, -20.0], [-9.0, 9.0]])
    assert frame.outside(points, ASPECT).all()
    for (tail, tip), point in zip(edge_arrows(frame, ASPECT, points), points, strict=True):
        assert np.all(np.abs(tip) <= half + 1e-9) and np.all(np.abs(tail) <= half + 1e-9)
        assert np.max(np.abs(tip) / half) > 0.95, "the tip sits at the edge"
        heading = (tip - tail) / np.linalg.norm(tip - tail)
        towards = (point - tip) / np.linalg.norm(point - tip)
        assert heading @ towards > 0.99
    crowd = np.array([[3.0, -20.0], [3.5, -21.0], [2.5, -20.5], [30.0, 0.5]])
    assert len(by_sector(frame, crowd)) == 2, "one arrow per direction, not per robot"


# The following frame ------------------------------------------------------------------------
def _overlay(time, positions, targets):
    count = len(positions)
    return Overlay(
        time=time,
        positions=positions,
        headings=np.zeros(count),
        organising=np.zeros(count, bool),
        active=np.ones(count, bool),
        target_positions=targets,
        obstacle_positions=np.zeros((0, 2)),
    )


def test_with_a_fleeing_target_the_frame_follows_the_swarm_smoothly():
    scene = parse_scene(MINIMAL_SCENE)
    fleeing = SimpleNamespace(
        requirement=scene.requirement,
        robot_count=8,
        neighbourhood_radius=scene.neighbourhood_radius,
        obstacle_radii=np.zeros(0),
        targets=scene.targets,
        evade=(object(),),
        view=View(),
    )
    assert not motion_known_in_advance(fleeing)
    framer = Framer(fleeing, np.zeros((4, 3)), ASPECT)
    angles = np.arange(8) / 8 * 2 * np.pi
    ring = 3.0 * np.column_stack([np.cos(angles), np.sin(angles)])
    centres, steps = [], []
    for step in range(200):  # the swarm and its target travel 6 m along x in 20 s
        target = np.array([[0.03 * step, 0.0]])
        frame = framer.update(_overlay(0.1 * step, ring + target, target))
        if centres:
            steps.append(np.linalg.norm(frame.center - centres[-1]))
        centres.append(frame.center.copy())
    assert max(steps) < 0.05, "no jumps"
    assert np.all(np.diff(np.array(centres)[:, 0]) >= 0), "it moves one way, with the swarm"
    lag = 0.3 * FOLLOW_TIME  # m: a first-order follower trails a steady 0.3 m/s by v tau
    assert centres[-1][0] == pytest.approx(target[0, 0] - lag, abs=0.1)
    assert not frame.outside(ring + target, ASPECT).any()
    assert np.ptp((ring + target)[:, 0]) >= frame.width / 3


# Whole runs ---------------------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize(
    "path", [*_scenes(), "long_obstacle"], ids=lambda p: getattr(p, "stem", str(p))
)
def test_converged_robots_and_pattern_span_a_third_of_the_snapshot(path, tmp_path):
    if path == "long_obstacle":
        path = tmp_path / "long_obstacle.toml"
        path.write_text(LONG_OBSTACLE)
    snapshots = tmp_path / "snapshots"
    scene = load_scene(path)
    run_job(
        path,
        log_path=tmp_path / "run.mcap",
        snapshot_times=[scene.duration],
        snapshot_dir=snapshots,
    )
    log = read_log(tmp_path / "run.mcap")
    framer = Framer(log.scene, log.start_poses, ASPECT)
    for overlay in log.overlays():
        frame = framer.update(overlay)
    points = np.vstack([overlay.positions[overlay.active], overlay.slots])
    assert np.ptp(points[:, 0]) >= frame.width / 3
    image = matplotlib.image.imread(snapshots / f"t{scene.duration:06.2f}.png")[..., :3]
    robots = (image[..., 0] < 0.5) & (image[..., 1] > 0.7) & (image[..., 2] > 0.8)
    columns = np.flatnonzero(robots.any(axis=0))
    assert np.ptp(columns) >= image.shape[1] / 3
