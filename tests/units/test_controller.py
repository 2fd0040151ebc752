"""The swarm controller (``lower/controller.py``) without MuJoCo: static robots, ideal
sensors and a lossless radio, each robot seeing only what its sensors and messages give."""

import dataclasses

import numpy as np
import pytest
from scipy.spatial import cKDTree

from ehgrn.lower.claims import UNCLAIMED
from ehgrn.lower.controller import NO_PATTERN, Sensing, SwarmController
from ehgrn.lower.grn import LowerLayerOptions
from ehgrn.lower.messages import Inbox
from ehgrn.upper.genome import preset
from ehgrn.upper.options import PatternRequirement, UpperLayerOptions
from ehgrn.upper.pattern import generate_patterns

from ..realism_helpers import SETTINGS, Bench


class ObstacleBench(Bench):
    """``Bench`` with static obstacles (centres (O, 2), radii (O,)), sensed by their surface."""

    def __init__(self, controller, positions, targets, obstacles, radii, **options):
        super().__init__(controller, positions, targets, **options)
        self.obstacles, self.radii = np.asarray(obstacles, float), np.asarray(radii, float)

    def sense(self) -> Sensing:
        plain = super().sense()
        estimate = self.sensors.own_pose(self.positions, self.headings)
        obstacles = self.sensors.detect(
            cKDTree(self.positions),
            self.positions,
            self.headings,
            estimate,
            self.obstacles,
            self.sensors.sensing_range + self.radii,
            self.active,
        )
        sensing = dataclasses.replace(plain, obstacles=obstacles, obstacle_radii=self.radii)
        self.sensings[-1] = sensing
        return sensing


def _ring(count, radius=1.5, centre=(0.0, 0.0)):
    angles = np.linspace(0, 2 * np.pi, count, endpoint=False)
    return np.column_stack([radius * np.cos(angles), radius * np.sin(angles)]) + centre


def _run(bench, rounds):
    for _ in range(rounds):
        bench.step()


def test_the_leader_generates_the_pattern_of_what_it_sensed():
    """Six robots round a target with an obstacle 0.9 m from it. Once the leader (robot 0)
    knows the count, its pattern is the upper layer's on the target and obstacle it sensed,
    with the slots r_n (0.5 m here) apart and the scene's requirement; off, the obstacle is
    left out."""
    target, obstacle = np.array([[0.0, 0.0]]), np.array([[0.9, 0.0]])
    requirement = PatternRequirement(d_min=1.5, d_max=3.0, d_obs_min=2.0)
    slots = {}
    for upper in (True, False):
        settings = dataclasses.replace(
            SETTINGS, obstacles_in_upper_layer=upper, neighbourhood_radius=0.5
        )
        controller = SwarmController(
            6, preset("paper"), settings, requirement, target_count=1, obstacle_count=1
        )
        bench = ObstacleBench(controller, _ring(6), target, obstacle, [0.2])
        _run(bench, 15)
        assert controller.pattern_of[0] >= 0
        options = dataclasses.replace(UpperLayerOptions(), slot_spacing=0.5)  # r_n
        expected = generate_patterns(
            target,
            obstacle if upper else np.zeros((0, 2)),
            preset("paper"),
            6,
            options,
            requirement,
        )
        slots[upper] = controller.patterns[controller.pattern_of[0]].slots
        assert np.allclose(slots[upper], expected.slots)
    assert slots[True].shape != slots[False].shape or not np.allclose(slots[True], slots[False])
    # an obstacle nobody has seen is no part of the pattern
    settings = dataclasses.replace(settings, obstacles_in_upper_layer=True)
    controller = SwarmController(
        6, preset("paper"), settings, requirement, target_count=1, obstacle_count=1
    )
    _run(ObstacleBench(controller, _ring(6), target, [[50.0, 50.0]], [0.2]), 15)
    assert np.allclose(controller.patterns[controller.pattern_of[0]].slots, slots[False])


def test_regenerating_from_the_same_inputs_reuses_the_pattern_and_new_inputs_get_a_new_id():
    controller = SwarmController(6, preset("paper"), SETTINGS)
    bench = Bench(controller, _ring(6), np.array([[0.0, 0.0]]))
    _run(bench, 31)  # upper-layer updates at rounds 0, 10, 20 and 30
    assert controller.regenerations == 4
    assert controller.generations == 1
    seen = {int(controller.pattern_of[0])}
    for shift in (0.2, 0.4):
        bench.targets = np.array([[shift, 0.0]])
        _run(bench, 20)  # two updates: the second finds the pattern of the first
        seen.add(int(controller.pattern_of[0]))
    assert controller.generations == 3
    assert len(seen) == 3  # three versions, three ids
    # only the versions some robot still holds are kept
    held = set(controller.pattern_of.tolist())
    assert set(controller.patterns) == set(controller.pattern_targets) == held
    assert set(controller.pattern_leader) == held and set(controller._slot_indices) <= held


def test_an_unknown_slot_rule_is_refused_by_name():
    with pytest.raises(ValueError, match="slot_rule must be one of .*'closest'"):
        SwarmController(2, preset("paper"), dataclasses.replace(SETTINGS, slot_rule="closest"))


def test_the_outbox_carries_each_robots_claimed_slot_and_its_distance():
    """Six robots hold the pattern; a seventh, out of radio range, holds none."""
    positions = np.vstack([_ring(6), [[60.0, 60.0]]])
    controller = SwarmController(
        7, preset("paper"), dataclasses.replace(SETTINGS, slot_rule="claims")
    )
    bench = Bench(controller, positions, np.array([[0.0, 0.0]]))
    _run(bench, 40)
    outbox = controller.outbox()
    held = controller.pattern_of[:6]
    assert np.all(held == held[0]) and controller.pattern_of[6] < 0
    slots = controller.patterns[int(held[0])].slots
    claims = controller.claim[:6]
    assert sorted(claims.tolist()) == list(range(6))  # the last slot is claimed too
    assert np.allclose(outbox["claim"][:6], slots[claims])
    assert np.allclose(
        outbox["claim_distance"][:6], np.linalg.norm(positions[:6] - slots[claims], axis=1)
    )
    assert np.all(np.isnan(outbox["claim"][6])) and outbox["claim_distance"][6] == np.inf


def test_a_new_version_carries_the_claim_to_the_slot_nearest_the_old_one():
    """The leader regenerates after the target moved; before the new version reaches the
    others, the leader's claim sits on the new copy's slot nearest the one it claimed (here
    forced to the slot farthest from it), and the others keep theirs."""
    controller = SwarmController(
        6, preset("paper"), dataclasses.replace(SETTINGS, slot_rule="claims")
    )
    bench = Bench(controller, _ring(6), np.array([[0.0, 0.0]]))
    _run(bench, 40)
    old_pattern = int(controller.pattern_of[0])
    old_slots = controller.patterns[old_pattern].slots
    farthest = int(np.argmax(np.linalg.norm(old_slots - bench.positions[0], axis=1)))
    controller.claim[0] = farthest
    others = controller.claim[1:].copy()
    bench.targets = np.array([[0.3, 0.0]])
    sensing = bench.sense()
    controller.update_patterns(sensing)
    new_pattern = int(controller.pattern_of[0])
    assert new_pattern != old_pattern and np.all(controller.pattern_of[1:] == old_pattern)
    new_slots = controller.patterns[new_pattern].slots
    expected = int(np.argmin(np.linalg.norm(new_slots - old_slots[farthest], axis=1)))
    assert controller.claim[0] == expected
    assert controller.claim_distance[0] == np.linalg.norm(bench.positions[0] - new_slots[expected])
    assert np.array_equal(controller.claim[1:], others)
    # both versions enclose the same target: observers see it once, in its newest version
    held = controller.held_patterns()
    assert len(held) == 1 and held[0] is controller.patterns[new_pattern].patterns[0]


def test_far_apart_targets_are_each_one_held_pattern():
    """Two groups 20 m apart (out of radio range), each with its leader and its target."""
    targets = np.array([[0.0, 0.0], [20.0, 0.0]])
    positions = np.vstack([_ring(6), _ring(6, centre=(20.0, 0.0))])
    controller = SwarmController(12, preset("paper"), SETTINGS, target_count=2)
    bench = Bench(controller, positions, targets)
    _run(bench, 30)
    held = controller.held_patterns()
    assert len(held) == 2
    centres = sorted(float(np.mean(p.slots[:, 0])) for p in held)
    assert abs(centres[0]) < 1.0 and abs(centres[1] - 20.0) < 1.0


def test_a_target_out_of_sight_for_longer_than_the_message_memory_leaves_the_pattern():
    """Two targets; the second moves out of everyone's sight. Its last sighting stays in the
    pattern for the message memory (1 s), and is gone from the pattern made after it."""
    targets = np.array([[0.0, 0.0], [0.6, 0.0]])
    controller = SwarmController(6, preset("paper"), SETTINGS, target_count=2)
    bench = Bench(controller, _ring(6), targets)
    _run(bench, 30)
    leader = 0
    assert controller.pattern_targets[int(controller.pattern_of[leader])] == [(0, 1)]
    bench.targets = np.array([[0.0, 0.0], [80.0, 80.0]])
    _run(bench, 10)  # 0.5 s: still remembered
    assert controller.pattern_targets[int(controller.pattern_of[leader])] == [(0, 1)]
    _run(bench, 20)  # 1.5 s: forgotten
    assert controller.pattern_targets[int(controller.pattern_of[leader])] == [(0,)]


def test_obstacle_sightings_travel_by_message():
    """Robot 5 is beyond sensing range of the obstacle but hears robot 0, which sees it."""
    positions = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [3.0, 0.0], [4.0, 0.0], [6.0, 0.0]])
    obstacle = np.array([[-3.0, 0.0]])
    controller = SwarmController(6, preset("paper"), SETTINGS, obstacle_count=1)
    bench = ObstacleBench(controller, positions, np.array([[0.0, 2.0]]), obstacle, [0.2])
    _run(bench, 3)
    assert not np.any(np.hypot(*(obstacle - positions[5]).T) - 0.2 <= 4.0)
    assert np.isfinite(controller.obstacle_stamps[5, 0])
    assert np.allclose(controller.obstacle_estimates[5, 0], obstacle[0])


def test_tables_grow_when_the_world_holds_more_targets_and_obstacles_than_expected():
    """Built for one target and no obstacle; the world has two targets and an obstacle."""
    controller = SwarmController(4, preset("paper"), SETTINGS, target_count=1, obstacle_count=0)
    positions = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [30.0, 0.0]])
    targets = np.array([[0.0, 1.0], [2.0, 1.0]])
    bench = ObstacleBench(controller, positions, targets, [[1.0, -1.0]], [0.2], comm_range=0.5)
    bench.step()
    assert controller.target_stamps.shape == (4, 2)
    assert controller.target_estimates.shape == (4, 2, 2)
    assert controller.obstacle_stamps.shape == (4, 1)
    assert controller.obstacle_estimates.shape == (4, 1, 2)
    # robots 0-2 saw both targets and the obstacle now; robot 3 saw nothing, heard nothing
    assert np.all(controller.target_stamps[:3] == 0.0)
    assert np.allclose(controller.target_estimates[2], targets)
    assert np.all(controller.obstacle_stamps[:3] == 0.0)
    assert np.allclose(controller.obstacle_estimates[1, 0], [1.0, -1.0])
    assert np.all(controller.target_stamps[3] == -np.inf)
    assert controller.obstacle_stamps[3, 0] == -np.inf


def test_only_working_robots_that_see_a_target_organise():
    positions = np.array([[0.0, 1.0], [0.0, -1.0], [9.0, 0.0]])
    controller = SwarmController(3, preset("paper"), SETTINGS)
    bench = Bench(controller, positions, np.array([[0.0, 0.0]]))
    bench.active[1] = False
    bench.step()
    assert controller.organising.tolist() == [True, False, False]


def test_a_stopped_robot_is_forgotten_and_forgets():
    controller = SwarmController(4, preset("paper"), SETTINGS)
    bench = Bench(controller, _ring(4), np.array([[0.0, 0.0]]))
    _run(bench, 3)
    assert 2 in controller.memory.receivers and 2 in controller.memory.senders
    bench.active[2] = False
    _run(bench, 1)
    memory = controller.memory
    assert 2 not in memory.receivers and 2 not in memory.senders
    edges = set(zip(memory.receivers.tolist(), memory.senders.tolist(), strict=True))
    assert edges == {(a, b) for a in (0, 1, 3) for b in (0, 1, 3) if a != b}


def test_the_robot_count_is_used_once_it_held_still_for_the_settle_rounds():
    """Each round, a robot's subtree count either equals the last round's (it holds still)
    or not; its count estimate is set on the round its run of still rounds reaches
    ``count_settle_rounds``, and not before."""
    for settle in (1, 4):
        settings = dataclasses.replace(SETTINGS, count_settle_rounds=settle)
        positions = np.column_stack([np.arange(5) * 4.5, np.zeros(5)])  # a chain: counts climb
        controller = SwarmController(5, preset("paper"), settings)
        bench = Bench(controller, positions, np.array([[-3.0, 0.0]]))
        previous, still, settled_at = 1.0, 0, None
        for round_ in range(30):
            bench.step()
            count = controller.subtree[0]
            still = still + 1 if count == previous else 0
            previous = count
            if settled_at is None and still >= settle:
                settled_at = round_
            assert (controller.robot_count_estimate[0] > 0) == (settled_at is not None)
        assert controller.robot_count_estimate[0] == 5


def test_wheels_stay_within_the_margin_below_the_cap_and_stop_for_stopped_robots():
    """A slow robot profile (0.05 m/s) far from its slots: every command saturates, so some
    rim runs at exactly (1 - speed_margin) * max_speed and none faster."""
    settings = dataclasses.replace(SETTINGS, max_speed=0.05, speed_margin=0.1)
    controller = SwarmController(6, preset("paper"), settings)
    bench = Bench(controller, _ring(6, 0.5), np.array([[0.0, 0.0]]))
    bench.headings = np.linspace(0.0, 3.0, 6)
    _run(bench, 15)
    bench.active[3] = False
    left, right = controller.control_step(bench.sense())
    rims = np.maximum(np.abs(left), np.abs(right)) * SETTINGS.wheel_radius
    assert rims[3] == 0.0 and left[3] == right[3] == 0.0
    working = np.delete(rims, 3)
    assert np.all(working <= 0.045 + 1e-12)
    assert working.max() == pytest.approx(0.045)


def test_a_robot_on_its_slot_does_not_spin():
    controller = SwarmController(6, preset("paper"), SETTINGS)
    bench = Bench(controller, _ring(6), np.array([[0.0, 0.0]]))
    bench.headings = np.full(6, 2.0)
    _run(bench, 15)
    bench.positions[0] = controller.steering_to[0]
    sensing = bench.sense()
    left, right = controller.control_step(sensing)
    assert np.allclose(controller.steering_to[0], bench.positions[0])
    assert left[0] == right[0]
    assert not np.allclose(left[1:], right[1:])  # the others, off their slots, turn


def test_a_lone_robot_under_the_claims_rule_claims_a_slot_of_its_own_pattern():
    """Nobody to hear: its claims round runs on an empty memory."""
    settings = dataclasses.replace(SETTINGS, slot_rule="claims")
    controller = SwarmController(1, preset("paper"), settings)
    bench = Bench(controller, np.array([[2.0, 0.0]]), np.array([[0.0, 0.0]]))
    _run(bench, 15)
    assert len(controller.memory) == 0 and controller.pattern_of[0] >= 0
    assert controller.claim[0] == 0
    slots = controller.patterns[int(controller.pattern_of[0])].slots
    assert np.allclose(controller.steering_to[0], slots[0])


def test_robots_without_a_pattern_head_for_the_organisers_they_heard():
    """Robots 0 and 1 see the target; robot 2 hears them; robot 3 hears only robot 2. No
    pattern exists yet (the count has not settled)."""
    positions = np.array([[0.0, 1.0], [0.0, -1.0], [4.0, 0.0], [8.5, 0.0]])
    controller = SwarmController(4, preset("paper"), SETTINGS)
    bench = Bench(controller, positions, np.array([[0.0, 0.0]]), sensing_range=2.0)
    _run(bench, 2)
    assert np.all(controller.pattern_of < 0)
    assert controller.organising.tolist() == [True, True, False, False]
    assert np.allclose(controller.steering_to[2], [0.0, 0.0])  # the organisers' mean
    assert np.allclose(controller.steering_to[0], positions[1])  # each hears the other
    assert np.all(np.isnan(controller.steering_to[3]))


def test_the_diffusion_term_counts_the_obstacles_within_r_n_by_their_surface():
    """Robot at (2, 2), r_n = 0.4 m. Obstacle A (radius 0.2 m) 0.5 m east: its surface is
    0.3 m away, a neighbour. Obstacle B (radius 0.3 m) 0.9 m south: 0.6 m, not one. D is the
    unit vector away from A's centre, (-1, 0)."""
    controller = SwarmController(1, preset("paper"), SETTINGS, obstacle_count=2)
    obstacles = np.array([[2.5, 2.0], [2.0, 1.1]])
    bench = ObstacleBench(
        controller, np.array([[2.0, 2.0]]), np.array([[9.0, 9.0]]), obstacles, [0.2, 0.3]
    )
    sensing = bench.sense()
    assert len(sensing.obstacles) == 2
    assert controller._diffusion(sensing).tolist() == [[-1.0, 0.0]]


def test_the_forward_speed_keeps_the_barrier_along_the_heading_and_not_only_the_command():
    """One robot at the origin heading 45 degrees, an obstacle (radius 0.2 m) 0.35 m east,
    its slot far to the north. The command points north, which the barrier allows, but
    along the heading the robot closes on the obstacle at cos 45 of its forward speed f.
    The gap is h = 0.35 - 0.2 - 0.037 (body) - 0.08 (margin) = 0.033 m, so the barrier
    f cos 45 <= gamma h (gamma = 2 /s) holds f at 0.066 / cos 45 = 0.0933 m/s. With the
    safety layer off, the same robot drives faster. r_n = 0.1 m keeps the obstacle (0.15 m
    from its surface) out of the diffusion term."""
    speeds = {}
    for safety in (True, False):
        settings = dataclasses.replace(
            SETTINGS, count_settle_rounds=1, neighbourhood_radius=0.1, safety=safety
        )
        controller = SwarmController(1, preset("paper"), settings, obstacle_count=1)
        bench = ObstacleBench(
            controller, np.array([[0.0, 0.0]]), np.array([[0.0, 3.0]]), [[0.35, 0.0]], [0.2]
        )
        bench.headings = np.array([np.pi / 4])
        _run(bench, 12)
        assert controller.steering_to[0, 1] > 3.0  # a slot beyond the target, to the north
        left, right = controller.control_step(bench.sense())
        speeds[safety] = float((left[0] + right[0]) / 2 * SETTINGS.wheel_radius)
    assert speeds[True] == pytest.approx(2.0 * 0.033 / np.cos(np.pi / 4), rel=1e-9)
    assert speeds[False] > 0.3


def test_tables_keep_growing_by_what_the_world_holds_beyond_them():
    """Built for one obstacle; the world holds two: one column more, on every round (and
    built for no target, the world's one target is one column)."""
    controller = SwarmController(2, preset("paper"), SETTINGS, target_count=0, obstacle_count=1)
    obstacles = [[1.0, -1.0], [-1.0, -1.0]]
    bench = ObstacleBench(
        controller,
        np.array([[0.0, 0.0], [1.0, 0.0]]),
        np.array([[0.0, 1.0]]),
        obstacles,
        [0.2, 0.2],
    )
    for _ in range(2):
        bench.step()
        assert controller.obstacle_count == 2 and controller.target_count == 1
        assert controller.target_stamps.shape == (2, 1)
        assert controller.obstacle_stamps.shape == (2, 2)
        assert controller.obstacle_estimates.shape == (2, 2, 2)
    assert np.allclose(controller.obstacle_estimates[0], obstacles)


def _two_versions(robots=3):
    """A controller with two pattern versions registered: ``a`` by leader 0 on a target at
    the origin, ``b`` by leader 1 on a target 0.3 m east."""
    controller = SwarmController(robots, preset("paper"), SETTINGS)
    none = np.zeros((0, 2))
    a = controller._pattern_index(np.array([[0.0, 0.0]]), none, robots, np.array([0]), 0)
    b = controller._pattern_index(np.array([[0.3, 0.0]]), none, robots, np.array([0]), 1)
    assert a != b
    return controller, a, b


def _offer(controller, receiver, versions, stamps):
    """Robot ``receiver`` hears, in one round, each of ``versions`` with its stamp (s)."""
    count = len(versions)
    inbox = Inbox(
        np.arange(count, dtype=np.int64),
        np.full(count, receiver, dtype=np.int64),
        {"pattern": np.asarray(versions, np.int64), "pattern_stamp": np.asarray(stamps, float)},
    )
    controller._adopt_patterns(inbox, np.ones(controller.robot_count, dtype=bool))


def test_of_two_versions_heard_in_one_round_the_newer_wins_over_the_smaller_leader():
    """Robot 2 holds nothing and hears leader 0's version (stamp 0.5 s) and leader 1's
    (stamp 1.0 s) in the same round, in either order: it takes leader 1's, the newer."""
    for order in ((0, 1), (1, 0)):
        controller, a, b = _two_versions()
        versions, stamps = np.array([a, b]), np.array([0.5, 1.0])
        _offer(controller, 2, versions[list(order)], stamps[list(order)])
        assert controller.pattern_of[2] == b and controller.pattern_stamp[2] == 1.0
        assert controller.pattern_of[:2].tolist() == [NO_PATTERN, NO_PATTERN]


def test_of_two_versions_as_new_heard_in_one_round_the_smaller_leader_wins():
    """Both stamped 1.0 s, heard in either order: robot 2 takes leader 0's version."""
    for first_b in (True, False):
        controller, a, b = _two_versions()
        _offer(controller, 2, [b, a] if first_b else [a, b], [1.0, 1.0])
        assert controller.pattern_of[2] == a


def test_a_version_no_newer_than_the_held_one_is_not_taken():
    """Robot 2 holds leader 1's version stamped 1.0 s; leader 0's, stamped 1.0 s too, is
    heard later: robot 2 keeps its copy and its claim (equal stamps are no news)."""
    controller, a, b = _two_versions()
    _offer(controller, 2, [b], [1.0])
    claim = int(controller.claim[2])
    _offer(controller, 2, [a], [1.0])
    assert controller.pattern_of[2] == b and controller.claim[2] == claim
    _offer(controller, 2, [a], [1.5])
    assert controller.pattern_of[2] == a


def test_two_robots_with_crossed_claims_swap_them_once_both_proposed():
    """Six robots on the slots of their pattern (claims rule). Robots 0 and 1 are made to
    claim each other's slot and broadcast it: in the next round each proposes the swap to
    the other (it lowers their total squared distance by far more than 0.05 m^2), and in
    the round after that both swap, back to the slot each sits on."""
    settings = dataclasses.replace(SETTINGS, slot_rule="claims")
    controller = SwarmController(6, preset("paper"), settings)
    bench = Bench(controller, _ring(6), np.array([[0.0, 0.0]]))
    _run(bench, 40)
    slots = controller.patterns[int(controller.pattern_of[0])].slots
    bench.positions = slots[controller.claim].copy()  # every robot on its own slot
    _run(bench, 3)
    own = controller.claim.copy()
    assert len(set(own.tolist())) == 6
    # one round by hand: robots 0 and 1 cross their claims before they broadcast
    sensing = bench.sense()
    controller.control_step(sensing)
    controller.claim[[0, 1]] = own[[1, 0]]
    bench.radio.broadcast(bench.round, bench.positions, bench.active, controller.outbox())
    bench.round += 1
    bench.step(upper_every=1000)
    assert controller.claim[[0, 1]].tolist() == own[[1, 0]].tolist()  # kept: nobody disputes
    assert controller.swap_with[0] == 1 and controller.swap_with[1] == 0
    bench.step(upper_every=1000)
    assert np.array_equal(controller.claim, own)


def test_taking_a_copy_claims_its_nearest_slot_for_each_robot_even_of_a_single_slot():
    """Robots without a claim take a copy: each claims the slot nearest its own position
    and knows its own distance to it; a copy with one slot is claimed too."""
    controller = SwarmController(2, preset("paper"), SETTINGS)
    none = np.zeros((0, 2))
    two = controller._pattern_index(np.array([[0.0, 0.0]]), none, 2, np.array([0]), 0)
    one = controller._pattern_index(np.array([[0.0, 0.0]]), none, 1, np.array([0]), 1)
    slots = controller.patterns[two].slots
    assert len(slots) == 2 and len(controller.patterns[one].slots) == 1
    controller.positions = np.array([slots[1] + [0.3, 0.0], slots[0] + [0.0, 0.1]])
    controller._hold(np.array([0, 1]), np.array([two, two]), np.array([1.0, 1.0]))
    assert controller.claim.tolist() == [1, 0]
    assert np.allclose(controller.claim_distance, [0.3, 0.1])
    controller = SwarmController(2, preset("paper"), SETTINGS)
    one = controller._pattern_index(np.array([[0.0, 0.0]]), none, 1, np.array([0]), 1)
    controller._hold(np.array([0, 1]), np.array([one, one]), np.array([1.0, 1.0]))
    assert controller.claim.tolist() == [0, 0]


def test_commands_slower_than_the_arrival_speed_stop_the_wheels():
    """With an arrival speed of 10 m/s every command is slower: no wheel turns; with the
    default (0.02 m/s) the robots off their slots drive."""
    for arrival, moving in ((10.0, False), (LowerLayerOptions().arrival_speed, True)):
        lower = dataclasses.replace(LowerLayerOptions(), arrival_speed=arrival)
        controller = SwarmController(6, preset("paper"), SETTINGS, lower_options=lower)
        bench = Bench(controller, _ring(6), np.array([[0.0, 0.0]]))
        _run(bench, 15)
        left, right = controller.control_step(bench.sense())
        assert np.any(np.abs(left) + np.abs(right) > 0) == moving


def test_holders_steer_to_their_slots_and_the_lost_to_the_mean_of_the_organisers_heard():
    """Robots 0 and 1 see the target at (0.5, 0) and organise, at (0.5, 1) and (0.5, -1);
    robot 2 hears both and heads for their mean (0.5, 0). Robot 3 is out of everyone's
    range. Once robots 0-2 hold a pattern, the holders steer to their slots while robot 3,
    still lost and hearing nobody, steers nowhere."""
    positions = np.array([[0.5, 1.0], [0.5, -1.0], [4.5, 0.0], [60.0, 0.0]])
    controller = SwarmController(4, preset("paper"), SETTINGS)
    bench = Bench(controller, positions, np.array([[0.5, 0.0]]), sensing_range=2.0)
    _run(bench, 2)
    assert np.all(controller.pattern_of < 0)
    assert np.allclose(controller.steering_to[2], [0.5, 0.0])
    _run(bench, 30)
    held = controller.pattern_of[:3]
    assert np.all(held >= 0) and controller.pattern_of[3] < 0
    for robot in range(3):
        slots = controller.patterns[int(held[robot])].slots
        assert np.allclose(controller.steering_to[robot], slots[controller.claim[robot]])
    assert np.all(np.isnan(controller.steering_to[3]))


def test_the_outbox_names_the_claimed_slot_of_each_copy_held_also_one_made_later():
    """Robot 0 takes a two-slot copy and broadcasts its claimed slot; then a one-slot copy
    is made and robot 1 takes it: its broadcast names that single slot, robot 0's is
    unchanged."""
    controller = SwarmController(2, preset("paper"), SETTINGS)
    none = np.zeros((0, 2))
    two = controller._pattern_index(np.array([[0.0, 0.0]]), none, 2, np.array([0]), 0)
    controller.positions = controller.patterns[two].slots[[1, 0]].copy()
    controller._hold(np.array([0]), np.array([two]), np.array([1.0]))
    first = controller.outbox()["claim"]
    assert np.allclose(first[0], controller.patterns[two].slots[1])
    assert np.all(np.isnan(first[1]))
    one = controller._pattern_index(np.array([[0.4, 0.0]]), none, 1, np.array([0]), 1)
    controller._hold(np.array([1]), np.array([one]), np.array([1.5]))
    claim = controller.outbox()["claim"]
    assert np.allclose(claim[1], controller.patterns[one].slots[0])
    assert np.allclose(claim[0], first[0])


def test_a_surplus_robot_under_the_claims_rule_steers_to_its_nearest_slot_unclaimed():
    """Three robots hold a copy with two slots (no target in sight, so nobody regenerates).
    Everyone hears everyone (20 m radio). Robots 0 and 1 sit on the slots and keep them;
    robot 2, 0.3 m from slot 1, claims nothing and steers to slot 1, its nearest. Its
    broadcast claim is no point and no distance; the others broadcast their slots from 0 m."""
    settings = dataclasses.replace(SETTINGS, slot_rule="claims")
    controller = SwarmController(3, preset("paper"), settings)
    none = np.zeros((0, 2))
    two = controller._pattern_index(np.array([[0.0, 0.0]]), none, 2, np.array([0]), 0)
    slots = controller.patterns[two].slots
    positions = np.vstack([slots, slots[1] + [0.3, 0.0]])
    controller.positions = positions.copy()
    controller._hold(np.arange(3), np.full(3, two), np.zeros(3))
    bench = Bench(controller, positions, np.array([[50.0, 50.0]]), comm_range=20.0)
    bench.round = 1  # no upper-layer tick
    _run(bench, 6)
    assert controller.pattern_of.tolist() == [two, two, two]
    assert controller.claim.tolist() == [0, 1, UNCLAIMED]
    assert np.allclose(controller.steering_to, slots[[0, 1, 1]])
    outbox = controller.outbox()
    assert np.allclose(outbox["claim"][:2], slots)
    assert np.all(np.isnan(outbox["claim"][2]))
    assert outbox["claim_distance"].tolist() == [0.0, 0.0, np.inf]
