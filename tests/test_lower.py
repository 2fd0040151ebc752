"""Unit tests of the lower layer's pieces (paper Section III.B), each on a case small enough to
solve by hand: the drive's speed cap, Eqs. 13-17, the neighbour mask and the slot rules."""

import dataclasses

import numpy as np
import pytest

from ehgrn.lower.controller import ControllerSettings, Sensing, SwarmController
from ehgrn.lower.drive import wheel_speeds
from ehgrn.lower.grn import LowerLayerOptions, diffusion, grn_step, sigmoid_shape
from ehgrn.lower.messages import Detections, Inbox
from ehgrn.lower.slots import nearest_slots
from ehgrn.upper.genome import preset
from ehgrn.upper.pattern import Pattern, PatternField

from .realism_helpers import Bench

CAP = 0.8  # m/s
AXLE = 0.053  # m
RADIUS = 0.0205  # m
GAIN = 6.0  # 1/s, wheel_speeds' default turn gain


def _rims(velocity, headings, **keywords):
    """Left and right rim speeds (m/s) of ``wheel_speeds`` for the e-puck's geometry."""
    left, right = wheel_speeds(
        np.asarray(velocity, float), np.asarray(headings, float), CAP, AXLE, RADIUS, **keywords
    )
    return left * RADIUS, right * RADIUS


# Drive -----------------------------------------------------------------------------------
def test_full_speed_while_turning_puts_the_outer_rim_exactly_at_the_cap():
    """A far command 10 degrees to the left: the unicycle asks forward 0.8 cos 10° = 0.788 m/s
    and yaw 6 x 0.1745 = 1.047 rad/s, so the right rim would run at 0.788 + 0.028 = 0.816
    m/s. Both rims are divided by 0.816 / 0.8 = 1.0195: the outer one sits at the cap, the
    body moves at 0.788 / 1.0195 = 0.7728 m/s, and the path's curvature (yaw rate / forward
    speed = 1.047 / 0.788 = 1.329 1/m) is kept."""
    error = np.radians(10.0)
    command = 10.0 * np.array([[np.cos(error), np.sin(error)]])
    left, right = _rims(command, [0.0])
    assert right[0] == pytest.approx(CAP, abs=1e-12)
    assert left[0] < right[0]
    forward = 0.5 * (left[0] + right[0])
    yaw_rate = (right[0] - left[0]) / AXLE
    assert yaw_rate / forward == pytest.approx(GAIN * error / (CAP * np.cos(error)), rel=1e-9)
    assert forward == pytest.approx(CAP - 0.5 * AXLE * yaw_rate)
    assert forward == pytest.approx(0.7728, abs=1e-4)


def test_a_slow_turn_inside_the_cap_is_not_rescaled():
    """0.3 m/s at 20 degrees: forward 0.3 cos 20° = 0.2819 m/s, yaw 6 x 0.349 = 2.094 rad/s,
    rims 0.2819 -/+ 0.0265 x 2.094 = 0.2264 / 0.3374 m/s, both below the cap."""
    error = np.radians(20.0)
    left, right = _rims(0.3 * np.array([[np.cos(error), np.sin(error)]]), [0.0])
    assert left[0] == pytest.approx(0.3 * np.cos(error) - 0.5 * AXLE * GAIN * error)
    assert right[0] == pytest.approx(0.3 * np.cos(error) + 0.5 * AXLE * GAIN * error)
    assert right[0] == pytest.approx(0.3374, abs=1e-4)


def test_straight_ahead_the_forward_speed_is_capped():
    left, right = _rims([[5.0, 0.0], [0.5, 0.0]], [0.0, 0.0])
    assert left.tolist() == pytest.approx([CAP, 0.5])
    assert right.tolist() == pytest.approx([CAP, 0.5])


def test_wheel_speeds_are_rim_speeds_over_the_wheel_radius():
    left, right = wheel_speeds(np.array([[0.41, 0.0]]), np.zeros(1), CAP, AXLE, RADIUS)
    assert left[0] == right[0] == pytest.approx(0.41 / RADIUS)


def test_a_command_behind_the_robot_turns_it_on_the_spot():
    """135 degrees to the right, more than 90 off the heading: no forward part, the wheels
    spin opposite ways at 0.0265 m x 6 x 2.356 rad/s = 0.375 m/s (rims), turning right."""
    left, right = _rims([[-1.0, -1.0]], [0.0])
    assert left[0] + right[0] == pytest.approx(0.0, abs=1e-12)
    assert left[0] == pytest.approx(0.5 * AXLE * GAIN * 0.75 * np.pi) and right[0] < 0
    assert left[0] == pytest.approx(0.3746, abs=1e-4)


def test_the_heading_error_wraps_round_the_short_way():
    """Heading 172 degrees, command at -172 degrees: 16 degrees to the left, not 344 to the
    right."""
    heading = np.radians(172.0)
    target = np.radians(-172.0)
    left, right = _rims([[np.cos(target), np.sin(target)]], [heading])
    yaw_rate = (right[0] - left[0]) / AXLE
    forward = 0.5 * (left[0] + right[0])
    assert yaw_rate / forward == pytest.approx(
        GAIN * np.radians(16.0) / (CAP * np.cos(np.radians(16.0))), rel=1e-6
    )


def test_commands_slower_than_the_arrival_speed_stop_the_wheels():
    """Slower than 0.02 m/s stops; exactly 0.02 m/s (not slower) still moves."""
    commands = [[0.019, 0.0], [0.0, 0.021], [0.02, 0.0]]
    left, right = _rims(commands, [0.0, 0.0, 0.0], arrival_speed=0.02)
    assert left[0] == right[0] == 0.0
    assert right[1] > 0.0 > left[1]
    assert left[2] == right[2] == pytest.approx(0.02)


# Eqs. 13-17 --------------------------------------------------------------------------------
def test_eq17_shape_against_the_papers_form():
    z = np.array([-2.0, -0.1, 0.0, 0.3, 1.5])
    alpha = 2.0
    papers = (1 - np.exp(alpha * z)) / (1 + np.exp(alpha * z))
    assert np.allclose(sigmoid_shape(z, alpha), papers, atol=1e-12)


def test_attraction_is_saturated_at_the_limit_and_linear_below_it():
    """Eq. 13 with P = 0: dG/dt = -a z. Beyond |z| = 0.12 m the pull no longer grows, so a
    slot 1 m away and one 10 m away give the same command, a x 0.12 = 0.780 m/s."""
    options = LowerLayerOptions()
    positions = np.array([[1.0, 0.0], [0.0, -10.0], [0.05, 0.0]])
    velocity, _ = grn_step(
        positions, np.zeros((3, 2)), np.zeros((3, 2)), np.zeros((3, 2)), options, 0.05
    )
    assert velocity[0] == pytest.approx([-options.a * 0.12, 0.0])
    assert velocity[1] == pytest.approx([0.0, options.a * 0.12])
    assert np.hypot(*velocity[0]) == pytest.approx(0.7798, abs=1e-4)
    assert velocity[2] == pytest.approx([-options.a * 0.05, 0.0])


def test_internal_state_follows_eq14_by_one_euler_step():
    """dP/dt = -c P + r f(z) + b D, z saturated: here z = (0.05, -0.3) -> (0.0186, -0.1114)."""
    options = LowerLayerOptions()
    position = np.array([[0.05, -0.3]])
    state = np.array([[0.2, -0.1]])
    diffused = np.array([[1.0, 0.5]])
    z = position * 0.12 / np.hypot(0.05, 0.3)
    velocity, following = grn_step(position, state, np.zeros((1, 2)), diffused, options, 0.05)
    shaped = (1 - np.exp(options.alpha * z)) / (1 + np.exp(options.alpha * z))
    rate = -options.c * state + options.r * shaped + options.b * diffused
    assert following == pytest.approx(state + 0.05 * rate)
    assert velocity == pytest.approx(-options.a * z + options.m * state)


def test_a_robot_without_a_slot_feels_only_its_state_and_diffusion():
    options = LowerLayerOptions()
    state = np.array([[0.3, 0.0]])
    diffused = np.array([[0.0, -1.0]])
    no_slot = np.full((1, 2), np.nan)
    velocity, following = grn_step(np.ones((1, 2)), state, no_slot, diffused, options, 0.1)
    assert velocity == pytest.approx(options.m * state)
    assert following == pytest.approx(state + 0.1 * (-options.c * state + options.b * diffused))


def test_diffusion_sums_unit_vectors_and_ignores_a_neighbour_on_top():
    """Eq. 16 from two robots' view: robot 0 has neighbours east (1 m) and north (3 m),
    robot 1 only one at its own position (no direction, no push)."""
    positions = np.array([[0.0, 0.0], [5.0, 5.0]])
    sources = np.array([[1.0, 0.0], [0.0, 3.0], [5.0, 5.0]])
    observers = np.array([0, 0, 1])
    assert diffusion(positions, observers, sources) == pytest.approx(
        np.array([[-1.0, -1.0], [0, 0]])
    )


# The controller's neighbour mask -----------------------------------------------------------
SETTINGS = ControllerSettings(
    max_speed=CAP,
    neighbourhood_radius=0.4,
    control_period=0.05,
    axle_length=AXLE,
    wheel_radius=RADIUS,
)


def _detections(observers, targets, reach, count):
    gaps = np.linalg.norm(observers[:, None] - targets[None], axis=2)
    seen, item = np.nonzero(gaps <= reach)
    return Detections(seen, item, targets[item], count)


def _sensing(positions, active=None, obstacles=(), radii=(), targets=((9.0, 9.0),)):
    """Exact sensing of a still scene (no messages yet); targets beyond sensing range unless
    placed near; neighbours (working or stopped) within r_n."""
    positions = np.asarray(positions, float)
    count = len(positions)
    active = np.ones(count, bool) if active is None else np.asarray(active)
    obstacles = np.asarray(obstacles, float).reshape(-1, 2)
    targets = np.asarray(targets, float).reshape(-1, 2)
    neighbours = _detections(positions, positions, SETTINGS.neighbourhood_radius, count)
    own = neighbours.observers == neighbours.items
    working = active[neighbours.observers] & ~own
    neighbours = Detections(
        neighbours.observers[working],
        neighbours.items[working],
        neighbours.positions[working],
        count,
    )
    return Sensing(
        time=0.0,
        positions=positions,
        headings=np.zeros(count),
        active=active,
        targets=_detections(positions, targets, 3.0, len(targets)),
        obstacles=_detections(positions, obstacles, np.inf, len(obstacles)),
        obstacle_radii=np.asarray(radii, float),
        neighbours=neighbours,
        inbox=Inbox.empty(),
    )


def _pushed(sensing):
    """D felt by each robot after one control step, read from P (Eq. 14 with P = 0 and no
    slot: P' = dt b D)."""
    controller = SwarmController(len(sensing.positions), preset("paper"), SETTINGS)
    controller.control_step(sensing)
    return controller.internal_state / (SETTINGS.control_period * controller.lower_options.b)


def test_an_obstacle_counts_as_a_neighbour_by_its_surface_not_its_centre():
    """Centres 0.7 m away, beyond r_n = 0.4 m: a 0.35 m obstacle (surface 0.35 m off) pushes,
    a 0.25 m one (surface 0.45 m off) does not."""
    big = _pushed(_sensing([[0.0, 0.0]], obstacles=[[0.7, 0.0]], radii=[0.35]))
    small = _pushed(_sensing([[0.0, 0.0]], obstacles=[[0.7, 0.0]], radii=[0.25]))
    assert big[0] == pytest.approx([-1.0, 0.0])
    assert small[0] == pytest.approx([0.0, 0.0])


def test_a_stopped_robot_is_an_obstacle_to_the_working_ones():
    """Robot 1 has failed 0.3 m north of robot 0: it no longer talks, but robot 0 still
    senses it within r_n and is pushed south; the stopped robot itself does not move."""
    sensing = _sensing([[0.0, 0.0], [0.0, 0.3]], active=[True, False])
    assert len(sensing.inbox) == 0
    pushed = _pushed(sensing)
    assert pushed[0] == pytest.approx([0.0, -1.0])
    assert pushed[1] == pytest.approx([0.0, 0.0])


def test_working_neighbours_push_each_other_only_within_r_n():
    near = _pushed(_sensing([[0.0, 0.0], [0.3, 0.0], [0.0, -0.39]]))
    assert near[0] == pytest.approx([-1.0, 1.0])
    assert near[1] == pytest.approx([1.0, 0.0])
    far = _pushed(_sensing([[0.0, 0.0], [0.41, 0.0]]))
    assert far == pytest.approx(np.zeros((2, 2)))


def test_stopped_robots_get_no_wheel_command():
    sensing = _sensing([[0.0, 0.0], [0.0, 0.3]], active=[True, False])
    controller = SwarmController(2, preset("paper"), SETTINGS)
    for _ in range(2):  # the first step only builds up P; the second moves robot 0 away
        left, right = controller.control_step(sensing)
    assert left[1] == right[1] == 0.0 and controller.internal_state[1].tolist() == [0.0, 0.0]
    assert left[0] != 0.0 or right[0] != 0.0


# Slot rules ------------------------------------------------------------------------------------
def test_eq20_takes_each_robots_nearest_slot_even_when_shared():
    slots = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]])
    robots = np.array([[1.0, 1.0], [9.0, -2.0], [-1.0, 0.5], [4.0, 8.0]])
    assert nearest_slots(robots, slots).tolist() == [0, 1, 0, 2]


def test_organisers_assign_slots_with_the_least_total_squared_distance(monkeypatch):
    """Robots at x = 0, 1, 2 and slots A = (1.5, 0), B = (2.5, 0), C = (0, 2). Squared
    distances (rows robots, columns A B C): 2.25 6.25 4 / 0.25 2.25 5 / 0.25 0.25 8. Over
    the six permutations the least total is C A B = 4 + 0.25 + 0.25 = 4.5 (next: C B A = 6.5),
    although robot 0's nearest slot is A; greedy in robot order (A B C) would cost 12.5."""
    slots = np.array([[1.5, 0.0], [2.5, 0.0], [0.0, 2.0]])

    def fixed_slots(*_, **__):  # the upper layer's output, fixed by hand
        pattern = Pattern(curve=None, slots=slots, targets=np.array([0]))
        return PatternField(None, None, np.zeros((0, 2)), np.zeros(0, np.int64), [pattern])

    monkeypatch.setattr("ehgrn.lower.controller.generate_patterns", fixed_slots)
    controller = SwarmController(
        3, preset("paper"), dataclasses.replace(SETTINGS, slot_rule="assignment")
    )
    bench = Bench(
        controller,
        np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]),
        np.array([[1.0, -1.0]]),
        sensing_range=3.0,
    )
    bench.step_until(lambda: controller.pattern_of.min() >= 0)
    assert controller.steering_to.tolist() == [[0.0, 2.0], [1.5, 0.0], [2.5, 0.0]]


def test_each_robot_is_pulled_toward_its_own_slot_and_a_slotless_one_is_not():
    """Three robots in one call: slots 0.05 m east of robot 0 and 0.05 m south of robot 1,
    none for robot 2 (NaN). Eq. 13 with P = 0: dG/dt = -a (G - C)."""
    options = LowerLayerOptions()
    positions = np.array([[2.0, 1.0], [-3.0, 4.0], [7.0, 7.0]])
    slots = np.array([[2.05, 1.0], [-3.0, 3.95], [np.nan, np.nan]])
    velocity, _ = grn_step(positions, np.zeros((3, 2)), slots, np.zeros((3, 2)), options, 0.05)
    assert velocity[0] == pytest.approx([options.a * 0.05, 0.0])
    assert velocity[1] == pytest.approx([0.0, -options.a * 0.05])
    assert velocity[2] == pytest.approx([0.0, 0.0])


def test_diffusion_of_integer_positions_is_still_a_unit_push():
    pushed = diffusion(np.array([[0, 0]]), np.array([0]), np.array([[1, 1]]))
    assert pushed == pytest.approx(np.array([[-np.sqrt(0.5), -np.sqrt(0.5)]]))
