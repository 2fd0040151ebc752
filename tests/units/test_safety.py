"""The safety layer's pieces (``lower/safety.py``) on cases worked out by hand."""

import numpy as np
import pytest

from ehgrn.lower.messages import Detections
from ehgrn.lower.safety import (
    ObstacleVelocityEstimator,
    SafetyLayer,
    SafetyOptions,
    barrier_constraints,
    filter_velocity,
    forward_limits,
    keep_in_cone,
    route_around,
)

CAP = 0.8


def _track(window, xs, period=1.0, visible=None):
    """Feed one robot's sightings of one obstacle at ``(x, 0)``; the estimate after each."""
    estimator = ObstacleVelocityEstimator(1, 1, window)
    estimates = []
    for step, x in enumerate(xs):
        seen = True if visible is None else visible[step]
        estimate = estimator.update(np.array([[[x, 0.0]]]), np.array([[seen]]), period)
        estimates.append(estimate[0, 0].tolist())
    return estimates


def test_a_single_sighting_gives_no_velocity_and_two_give_their_difference():
    estimates = _track(4, [1.0, 1.5], period=0.5)
    assert estimates[0] == [0.0, 0.0]
    assert estimates[1] == pytest.approx([1.0, 0.0])  # 0.5 m in 0.5 s


def test_the_velocity_spans_the_window_of_sightings():
    # steps 0, 1, 3, 6: a window of 2 spans the last two periods, (6 - 1) / 2
    assert _track(2, [0.0, 1.0, 3.0, 6.0])[-1] == pytest.approx([2.5, 0.0])
    # a window of 1 sees only the last period
    assert _track(1, [0.0, 1.0, 3.0])[-1] == pytest.approx([2.0, 0.0])
    assert _track(0, [0.0, 1.0, 3.0])[-1] == pytest.approx([2.0, 0.0])  # at least 1


def test_a_gap_in_the_sightings_restarts_the_estimate():
    # seen, missed, seen: the run of sightings is broken, so no velocity yet
    assert _track(4, [0.0, 5.0, 2.0], visible=[True, False, True])[-1] == [0.0, 0.0]
    # out of sight now: no estimate, whatever was seen before
    assert _track(4, [0.0, 1.0, 2.0], visible=[True, True, False])[-1] == [0.0, 0.0]


def test_barrier_gap_normal_and_bound_of_one_obstacle():
    """Robot at the origin, obstacle of radius 0.2 m at (0, 2) coming at 0.3 m/s: gap
    2 - 0.2 - 0.05 (body) - 0.08 (margin) = 1.67 m, normal (0, -1), bound
    n . v - gamma h = 0.3 - 2 * 1.67 = -3.04 m/s."""
    normals, bounds, gaps, velocities, active = barrier_constraints(
        np.zeros((1, 2)),
        np.array([[[0.0, 2.0]]]),
        np.array([0.2]),
        np.array([[True]]),
        np.array([[[0.0, -0.3]]]),
        0.05,
        SafetyOptions(margin=0.08, gamma=2.0),
    )
    assert normals[0, 0] == pytest.approx([0.0, -1.0])
    assert gaps[0, 0] == pytest.approx(1.67)
    assert bounds[0, 0] == pytest.approx(-3.04)
    assert velocities[0, 0].tolist() == [0.0, -0.3] and active[0, 0]


def test_the_nearest_visible_obstacles_make_the_constraints_in_order():
    """Four obstacles, keep 2: the unseen one (nearest) is skipped, then nearest first."""
    obstacles = np.array([[[0.0, 0.5], [3.0, 0.0], [0.0, -1.5], [-4.0, 0.0]]])
    velocities = np.array([[[9.0, 9.0], [0.0, 0.0], [0.0, 0.4], [0.0, 0.0]]])
    visible = np.array([[False, True, True, True]])
    normals, bounds, gaps, picked, active = barrier_constraints(
        np.zeros((1, 2)),
        obstacles,
        np.zeros(4),
        visible,
        velocities,
        0.0,
        SafetyOptions(margin=0.0, gamma=1.0, max_constraints=2),
    )
    assert gaps.shape == (1, 2) and active.all()
    assert gaps[0].tolist() == [1.5, 3.0]
    assert normals[0].tolist() == [[0.0, 1.0], [-1.0, 0.0]]
    assert picked[0].tolist() == [[0.0, 0.4], [0.0, 0.0]]
    assert bounds[0] == pytest.approx([0.4 - 1.5, -3.0])
    # nothing seen: no constraint, and its bound never binds
    _, bounds, _, _, active = barrier_constraints(
        np.zeros((1, 2)),
        obstacles,
        np.zeros(4),
        np.zeros((1, 4), bool),
        velocities,
        0.0,
        SafetyOptions(max_constraints=2),
    )
    assert not active.any() and np.all(bounds == -np.inf)


# route_around: the obstacle lies on the robot's -x side (normal (1, 0), tangent (0, 1)).
NORMAL = np.array([[[1.0, 0.0]]])
STILL = np.zeros((1, 1, 2))


def _route(velocity, gap, obstacle_velocity=STILL, active=True, route_distance=1.0):
    return route_around(
        np.array([velocity], dtype=float),
        NORMAL,
        np.array([[gap]]),
        obstacle_velocity,
        np.array([[active]]),
        route_distance,
    )[0].tolist()


def test_a_command_into_an_obstacle_is_turned_along_its_surface_by_the_gap():
    # into = 1, weight 1 - 0.25 / 1 = 0.75: shift 0.75 * ((1, 0) + (0, 1))
    assert _route([-1.0, 0.5], 0.25) == pytest.approx([-0.25, 1.25])
    # at contact (or inside the margin) fully turned: no component into the obstacle left
    assert _route([-1.0, 0.5], 0.0) == pytest.approx([0.0, 1.5])
    assert _route([-1.0, 0.5], -0.5) == pytest.approx([0.0, 1.5])
    # the side is the command's own
    assert _route([-0.5, -0.2], 0.0) == pytest.approx([0.0, -0.7])
    # half the route distance with a longer reach
    assert _route([-0.5, 0.2], 1.0, route_distance=2.0) == pytest.approx([-0.25, 0.45])


def test_routing_is_the_same_in_a_turned_frame():
    """The first case above with the obstacle on another side: normal n = (0.6, 0.8),
    tangent t = (-0.8, 0.6), command -n + 0.5 t at a gap of 0.25 m gives -0.25 n + 1.25 t."""
    normal, tangent = np.array([0.6, 0.8]), np.array([-0.8, 0.6])
    routed = route_around(
        np.array([-normal + 0.5 * tangent]),
        normal[None, None],
        np.array([[0.25]]),
        STILL,
        np.array([[True]]),
        1.0,
    )
    assert routed[0] == pytest.approx(-0.25 * normal + 1.25 * tangent)
    tilted = keep_in_cone(
        np.array([0.2 * normal + 1.0 * tangent]),
        normal[None, None],
        np.array([[0.3]]),
        np.array([[True]]),
        CAP,
        0.1,
    )
    assert tilted[0] == pytest.approx(0.2 * normal + 0.2 * np.sqrt(3.0) * tangent)


def test_commands_away_from_or_far_from_an_obstacle_pass_unchanged():
    assert _route([0.5, 0.5], 0.0) == [0.5, 0.5]  # moving away
    assert _route([-1.0, 0.5], 1.5) == [-1.0, 0.5]  # beyond the route distance
    assert _route([-1.0, 0.5], 0.0, active=False) == [-1.0, 0.5]  # no obstacle sensed


def test_a_head_on_command_passes_behind_the_obstacles_motion():
    # the obstacle moves toward +y: the robot goes round on the -y side
    moving = np.array([[[0.0, 0.3]]])
    assert _route([-1.0, 0.0], 0.0, moving) == pytest.approx([0.0, -1.0])
    assert _route([-1.0, 0.0], 0.0, -moving) == pytest.approx([0.0, 1.0])
    # a still obstacle: the +tangent side
    assert _route([-1.0, 0.0], 0.0) == pytest.approx([0.0, 1.0])
    # a command with a side of its own keeps it, whatever the obstacle does
    assert _route([-1.0, 0.1], 0.0, moving) == pytest.approx([0.0, 1.1])
    assert _route([-1.0, -0.1], 0.0, -moving) == pytest.approx([0.0, -1.1])


def _cone(velocity, bound, active=True, spare=0.1):
    return keep_in_cone(
        np.array([velocity], dtype=float),
        NORMAL,
        np.array([[bound]]),
        np.array([[active]]),
        CAP,
        spare,
    )[0].tolist()


def test_a_demanding_barrier_tilts_the_command_into_the_cone():
    """b = 0.3, spare 0.1, cap 0.8: cos = 0.5, so |across| <= away * tan(60 deg)."""
    room = 0.2 * np.sqrt(3.0)
    assert _cone([0.2, 1.0], 0.3) == pytest.approx([0.2, room])
    assert _cone([0.2, -1.0], 0.3) == pytest.approx([0.2, -room])
    assert _cone([0.2, 0.1], 0.3) == pytest.approx([0.2, 0.1])  # already inside
    # heading into the obstacle: nothing sideways is left
    assert _cone([-0.2, 1.0], 0.3) == pytest.approx([-0.2, 0.0])
    # a barrier demanding more than the cap can give: straight along the normal
    assert _cone([0.2, 1.0], 0.75) == pytest.approx([0.2, 0.0])
    # b = 0.1: cos = 0.25, tan = sqrt(15)
    assert _cone([0.2, 1.0], 0.1) == pytest.approx([0.2, 0.2 * np.sqrt(15.0)])


def test_a_barrier_that_does_not_demand_moving_away_leaves_the_command():
    assert _cone([0.1, 1.0], 0.0) == [0.1, 1.0]
    assert _cone([0.2, 1.0], -0.3) == [0.2, 1.0]
    assert _cone([0.2, 1.0], 0.3, active=False) == [0.2, 1.0]


def _limits(constraints, heading=0.0, active=None):
    normals = np.array([[n for n, _ in constraints]], dtype=float).reshape(1, -1, 2)
    bounds = np.array([[b for _, b in constraints]], dtype=float).reshape(1, -1)
    if active is None:
        active = np.ones(bounds.shape, bool)
    low, high = forward_limits(np.array([heading]), normals, bounds, np.array(active), CAP)
    return [float(low[0]), float(high[0])]


def test_forward_limits_along_the_heading():
    # facing +x: an obstacle behind (n = (1, 0)) asks f >= 0.2, one ahead f <= 0.5
    assert _limits([((1, 0), 0.2)]) == pytest.approx([0.2, CAP])
    assert _limits([((1, 0), 0.2), ((-1, 0), -0.5)]) == pytest.approx([0.2, 0.5])
    # at 60 degrees to the heading the bound doubles
    oblique = (0.5, np.sqrt(0.75))
    assert _limits([(oblique, 0.2)]) == pytest.approx([0.4, CAP])
    # a bound beyond the cap: the cap, on either side
    assert _limits([((1, 0), 1.0)]) == pytest.approx([CAP, CAP])
    assert _limits([((-1, 0), 1.0)]) == pytest.approx([-CAP, -CAP])
    # no constraint: the full range
    assert _limits([]) == [-CAP, CAP]


def test_constraints_across_the_heading_or_not_sensed_are_left_out():
    across = (5e-4, np.sqrt(1 - 25e-8))  # nearly perpendicular: left to the turn
    assert _limits([(across, 0.3)]) == [-CAP, CAP]
    # an inactive constraint on either side changes nothing
    assert _limits([((1, 0), 0.5)], active=[[False]]) == [-CAP, CAP]
    assert _limits([((-1, 0), 0.5)], active=[[False]]) == [-CAP, CAP]


def test_an_empty_interval_gives_its_middle_within_the_cap():
    for low, high, middle in ((0.5, 0.2, 0.35), (3.0, 2.0, CAP), (-2.0, -3.0, -CAP)):
        assert _limits([((1, 0), low), ((-1, 0), -high)]) == pytest.approx([middle, middle])
    assert _limits([((1, 0), 0.5), ((-1, 0), 2.0)]) == pytest.approx([-0.15, -0.15])


def test_an_obstacle_faster_than_the_cap_is_fled_at_full_speed():
    """Robot 0 cannot keep its barrier (b = 1.2 > cap): it flees along the normal at the
    cap. Robot 1, with a barrier it can keep, still gets its own closest safe velocity."""
    normal = np.array([0.6, 0.8])
    normals = np.array([[normal], [[1.0, 0.0]]])
    bounds = np.array([[1.2], [0.3]])
    desired = np.array([[0.0, 0.0], [-0.5, 0.2]])
    safe = filter_velocity(desired, normals, bounds, np.ones((2, 1), bool), CAP)
    assert safe[0] == pytest.approx(CAP * normal)
    assert safe[1] == pytest.approx([0.3, 0.2])


def _detections(observers, positions):
    observers = np.asarray(observers)
    return Detections(
        observers, np.zeros(len(observers), dtype=np.int64), np.asarray(positions, float), 1
    )


def test_the_layer_filters_only_the_robots_near_an_obstacle_they_sense():
    """Scene moved to (10, 10). Obstacle (radius 0.2 m) at O = (10.5, 10). Gaps to its
    surface less the 0.037 m body: robot 0, 0.5 m behind it, 0.263 m (it drives at it);
    robot 1, above it, 1.05 m (within the route distance 1 m plus the 0.08 m margin);
    robot 3, below it, 1.3 m (beyond); robot 2 senses nothing."""
    obstacle = np.array([10.5, 10.0])
    positions = np.array([[10.0, 10.0], obstacle + [0, 1.287], [10.0, 13.0], obstacle - [0, 1.537]])
    layer = SafetyLayer(4, 0.037)
    command = np.tile([0.5, 0.0], (4, 1))
    cap = 0.768
    seen = _detections([0, 1, 3], [obstacle] * 3)
    safe, (low, high) = layer.filter(
        command, positions, np.zeros(4), seen, np.array([0.2]), cap, 0.05
    )
    # robot 0: barrier h = 0.263 - 0.08, bound -2 h = -0.366: it may close at 0.366 m/s at
    # most, it is turned off its course, and its forward speed is capped there
    assert safe[0, 0] <= 0.366 + 1e-9 and safe[0, 1] < -0.1
    assert (low[0], high[0]) == pytest.approx((-cap, 0.366))
    # robot 1 is guarded (its heading is across the normal: the limits are the cap's)
    assert (low[1], high[1]) == pytest.approx((-cap, cap))
    # robots 2 and 3 are left alone
    assert safe[2].tolist() == safe[3].tolist() == [0.5, 0.0]
    assert [low[2], high[2], low[3], high[3]] == [-np.inf, np.inf, -np.inf, np.inf]
    # no obstacle in the world: nothing to do
    assert layer.filter(
        command, positions, np.zeros(4), _detections([], np.zeros((0, 2))), np.zeros(0), cap, 0.05
    ) == (command, None)


def test_a_lone_robot_near_an_obstacle_is_filtered():
    layer = SafetyLayer(1, 0.037)
    safe, limits = layer.filter(
        np.array([[0.5, 0.0]]),
        np.array([[10.0, 10.0]]),
        np.zeros(1),
        _detections([0], [[10.5, 10.0]]),
        np.array([0.2]),
        0.768,
        0.05,
    )
    assert limits is not None and limits[1][0] == pytest.approx(0.366)
    assert safe[0, 1] < -0.1


def test_a_fast_obstacle_is_guarded_from_farther():
    """An obstacle moving at 3 m/s along x: the reach grows to (3 + cap) / gamma = 1.884 m,
    so a robot 1.5 m from its surface is guarded once the speed is known."""
    layer = SafetyLayer(1, 0.037)
    robot = np.array([[10.0, 10.0 + 0.2 + 0.037 + 1.5]])
    limits = []
    for step in range(2):
        obstacle = [10.0 + 0.15 * step, 10.0]
        _, limit = layer.filter(
            np.array([[0.5, 0.0]]),
            robot,
            np.zeros(1),
            _detections([0], [obstacle]),
            np.array([0.2]),
            0.768,
            0.05,
        )
        limits.append(limit)
    assert limits[0] is None  # first sighting: no speed yet, 1.5 m is beyond 1 m
    assert limits[1] is not None


@pytest.mark.parametrize(
    ("sensing", "window"),
    [
        (0.004, 4),  # ceil(4 x 0.4) = 2: never below the noiseless window of 4 steps
        (0.02, 8),  # twice the noise of 0.01 m, twice the steps
        (0.2, 20),  # 80 steps asked: at most 20 (1 s at 20 Hz)
    ],
)
def test_the_velocity_window_grows_with_the_sensing_noise_within_four_to_twenty_steps(
    sensing, window
):
    options = SafetyOptions.for_sensing_noise(sensing)
    assert options.velocity_window == window
    assert options.margin == pytest.approx(0.08 + 3 * sensing)  # three std beyond 0.08 m
