"""Noisy senses, a lossy radio, hop-by-hop information and decentralised claims (issue 10)."""

import dataclasses

import numpy as np

from ehgrn.lower.claims import UNCLAIMED, NeighbourClaims, claim_slots, vouch_vacancies
from ehgrn.lower.controller import SwarmController
from ehgrn.metrics import MetricSample, caged, compute_metrics
from ehgrn.observers.channels import encode_state
from ehgrn.observers.metrics_observer import MetricsObserver
from ehgrn.scene import parse_scene
from ehgrn.sim.radio import Radio
from ehgrn.sim.simulation import Simulation
from ehgrn.sim.targets import TargetMotion, escape_direction
from ehgrn.upper.genome import preset

from .realism_helpers import SETTINGS, Bench

NOISY = """
name = "noisy"
duration = 3.0
seed = {seed}
[swarm]
count = 5
spawn = {{ center = [0.0, -5.0], radius = 1.0 }}
[[targets]]
position = [0.0, 0.0]
[noise]
localisation = 0.02
heading = 0.03
sensing = 0.03
packet_loss = 0.2
latency = 0.1
"""


def _chain(count: int, spacing: float = 4.5, loss: float = 0.0) -> Bench:
    positions = np.column_stack([spacing * np.arange(count), np.zeros(count)])
    controller = SwarmController(count, preset("paper"), SETTINGS)
    radio = Radio(5.0, loss, 0, np.random.default_rng(3))
    return Bench(controller, positions, np.array([[-3.0, 0.0]]), radio=radio)


def _final_state(seed: int):
    simulation = Simulation(parse_scene(NOISY.format(seed=seed)), preset("paper"))
    simulation.run()
    return simulation.poses()[0], simulation.radio.statistics.as_dict()


def test_a_noisy_lossy_run_is_the_same_twice_and_another_seed_differs():
    first, first_radio = _final_state(1)
    again, again_radio = _final_state(1)
    other, other_radio = _final_state(2)
    assert np.array_equal(first, again) and first_radio == again_radio
    assert first_radio["lost"] > 0 and first_radio["delayed"] > 0
    assert not np.allclose(first, other) or first_radio != other_radio


def test_the_controller_never_receives_the_true_pose(monkeypatch):
    simulation = Simulation(parse_scene(NOISY.format(seed=4)), preset("paper"))
    truth, seen = [], []
    original = simulation.controller.control_step

    def spy(sensing):
        positions, headings = simulation.poses()
        truth.append((positions.copy(), headings.copy(), simulation.target_positions().copy()))
        seen.append(sensing)
        return original(sensing)

    monkeypatch.setattr(simulation.controller, "control_step", spy)
    simulation.run()
    position_errors, heading_errors, target_errors = [], [], []
    for (positions, headings, targets), sensing in zip(truth, seen, strict=True):
        position_errors.append(sensing.positions - positions)
        heading_errors.append(sensing.headings - headings)
        detected = sensing.targets
        target_errors.append(detected.positions - targets[detected.items])
    position_errors = np.concatenate(position_errors)
    assert np.all(np.abs(position_errors) > 0), "a true position reached the controller"
    assert np.all(np.abs(np.concatenate(heading_errors)) > 0)
    assert 0.015 < position_errors.std() < 0.025  # the scene's localisation noise, 0.02 m
    assert np.all(np.abs(np.concatenate(target_errors)) > 0)
    assert {f.name for f in dataclasses.fields(seen[0])} == {
        "time", "positions", "headings", "active", "targets", "obstacles",
        "obstacle_radii", "neighbours", "inbox",
    }  # fmt: skip


def test_a_message_dropped_on_every_link_for_one_round_delays_by_one_round_and_forgets_nothing():
    ideal, dropped = _chain(4), _chain(4)
    for bench in (ideal, dropped):
        bench.step_until(lambda bench=bench: bench.controller.pattern_of[0] >= 0)
    # the round after the leader holds the pattern: every link loses its message once
    dropped.radio.packet_loss = 1.0
    dropped.step()
    dropped.radio.packet_loss = 0.0
    ideal.step()
    sent = dropped.radio.statistics
    assert sent.lost == len(dropped.radio.links(dropped.positions, dropped.active)[0])
    for _ in range(2):
        ideal.step()
        dropped.step()
    assert len(dropped.sensings[-3].inbox) > 0 and len(dropped.sensings[-2].inbox) == 0
    held_ideal = (ideal.controller.pattern_of >= 0).sum()
    held_dropped = (dropped.controller.pattern_of >= 0).sum()
    assert held_dropped == held_ideal - 1, "one round late, not lost"
    assert dropped.controller.election.leader.tolist() == [0, 0, 0, 0], "the tree survives"
    assert dropped.controller.robot_count_estimate[0] == 4


def test_sightings_travel_one_hop_per_round():
    bench = _chain(4)
    bench.step()
    known = np.isfinite(bench.controller.target_stamps[:, 0])
    assert known.tolist() == [True, False, False, False]
    bench.step()
    bench.step()
    known = np.isfinite(bench.controller.target_stamps[:, 0])
    assert known.tolist() == [True, True, True, False]


def test_the_spanning_tree_counts_a_chain_under_packet_loss():
    bench = _chain(8, loss=0.2)
    for _ in range(60):
        bench.step()
    assert bench.controller.robot_count_estimate[0] == 8
    assert bench.controller.subtree[0] == 8


def _claims(positions, current, slots, claimed, distances):
    robots = np.arange(len(positions))
    heard = NeighbourClaims(
        receivers=np.array([0, 1]),
        senders=np.array([1, 0]),
        points=claimed[::-1],
        distances=distances[::-1],
        positions=positions[::-1],
        proposals=np.array([-1, -1]),
    )
    return claim_slots(positions, robots, current, slots, heard)


def test_two_robots_claiming_the_same_slot_resolve_it_nearer_keeps_other_takes_next_best():
    slots = np.array([[0.0, 0.0], [1.0, 0.0], [5.0, 0.0]])
    positions = np.array([[0.2, -0.5], [0.1, -1.5]])
    current = np.array([0, 0])
    distances = np.linalg.norm(positions - slots[0], axis=1)
    claims, _ = _claims(positions, current, slots, slots[current], distances)
    assert claims.tolist() == [0, 1]
    # the next round both hear the new claims: nothing changes any more
    again, _ = _claims(
        positions, claims, slots, slots[claims], np.linalg.norm(positions - slots[claims], axis=1)
    )
    assert again.tolist() == [0, 1]


def test_a_surplus_robot_takes_a_far_slot_only_when_a_neighbour_vouches_it_is_free():
    """Fig. 6: ring A has two slots and three robots, ring B's slot is 16 m away, beyond
    what robot 1 can check (verify 5 m). Losing its claim, robot 1 stays unclaimed rather
    than crossing to a slot that only looks free; once a neighbour vouches for it, it goes."""
    slots = np.array([[0.0, 0.0], [1.0, 0.0], [16.0, 0.0]])
    positions = np.array([[0.0, -0.3], [0.1, -0.6], [1.0, -0.3]])
    current = np.array([0, 0, 1])
    points = slots[current]
    distances = np.linalg.norm(positions - points, axis=1)
    receivers = np.array([0, 0, 1, 1, 2, 2])
    senders = np.array([1, 2, 0, 2, 0, 1])
    robots = np.arange(3)

    def heard(vacancy):
        vacancies = np.full((6, 2), np.nan)
        vacancies[senders == 2] = vacancy
        return NeighbourClaims(
            receivers,
            senders,
            points[senders],
            distances[senders],
            positions[senders],
            np.full(6, -1),
            vacancies,
            np.zeros(6, dtype=np.int64),
        )

    unknown, _ = claim_slots(positions, robots, current, slots, heard(np.nan), verify=5.0)
    assert unknown.tolist() == [0, UNCLAIMED, 1]
    vouched, _ = claim_slots(positions, robots, current, slots, heard(slots[2]), verify=5.0)
    assert vouched.tolist() == [0, 2, 1]
    unchecked, _ = claim_slots(positions, robots, current, slots, heard(np.nan))
    assert unchecked.tolist() == [0, 2, 1], "without the check it crosses on a guess"


def test_vacancies_travel_one_hop_per_round_and_stop_when_claimed():
    slots = np.array([[0.0, 0.0], [1.0, 0.0], [9.0, 0.0]])
    positions = np.array([[8.8, 0.0], [4.0, 0.0]])  # robot 0 sits beside slot 2
    heard = NeighbourClaims(
        np.array([1, 0]),
        np.array([0, 1]),
        np.array([[0.0, 0.0], [1.0, 0.0]]),
        np.array([8.8, 3.0]),
        positions[::-1],
        np.array([-1, -1]),
        np.array([[9.0, 0.0], [np.nan, np.nan]]),
        np.array([0, 0]),
    )
    claims = np.array([UNCLAIMED, 1])
    points, hops = vouch_vacancies(positions, np.arange(2), claims, slots, heard, verify=2.0)
    # robot 0 checks slot 2 itself; robot 1 is too far to check it and relays robot 0's
    assert np.allclose(points, [[9.0, 0.0], [9.0, 0.0]]) and hops.tolist() == [0, 1]
    taken = np.array([2, 1])  # robot 0 claimed it: nobody vouches for it any more
    points, _ = vouch_vacancies(positions, np.arange(2), taken, slots, heard, verify=2.0)
    assert np.isnan(points[0]).all()


def test_claims_converge_to_distinct_slots_under_packet_loss_without_a_central_solve():
    count = 12
    angles = np.linspace(0, 2 * np.pi, count, endpoint=False)
    positions = np.column_stack([4 * np.cos(angles), 4 * np.sin(angles) - 1.0])
    distinct = {}
    # the claims rule itself (the settings' default is the central solve); Eq. 20 alone,
    # on the same run, bunches robots on shared slots
    for rule in ("claims", "nearest"):
        settings = dataclasses.replace(SETTINGS, slot_rule=rule)
        controller = SwarmController(count, preset("paper"), settings)
        radio = Radio(10.0, 0.3, 1, np.random.default_rng(5))
        bench = Bench(controller, positions, np.zeros((1, 2)), radio=radio, sensing_range=10.0)
        for _ in range(80):
            bench.step()
        claims = controller.claim
        distinct[rule] = bool(np.all(claims >= 0) and len(np.unique(claims)) == count)
    assert distinct == {"claims": True, "nearest": False}


def test_a_fleeing_target_runs_through_the_largest_gap_and_leaves_its_path():
    assert np.allclose(escape_direction(np.zeros(2), np.array([[1.0, 0.0]])), [-1.0, 0.0])
    robots = np.array([[1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    assert np.allclose(escape_direction(np.zeros(2), robots), [-1.0, 0.0])
    scene = parse_scene("""
name = "flee"
duration = 10.0
[swarm]
count = 1
positions = [[3.0, 0.0, 0.0]]
[[targets]]
path = [[0.0, 0.0, 0.0], [10.0, 10.0, 0.0]]
evade = { speed = 0.2, range = 2.0 }
""")
    motion = TargetMotion(scene)
    robot = np.array([[3.0, 0.0]])
    active = np.ones(1, bool)
    motion.step(1.0, 0.05, robot, active)
    assert np.allclose(motion.positions, [[1.0, 0.0]]) and not motion.fleeing[0]
    motion.step(1.05, 0.05, robot, active)
    motion.step(1.10, 0.05, robot, active)  # within 2 m now: flees away from the robot
    assert motion.fleeing[0]
    flown = motion.positions.copy()
    far = np.array([[30.0, 0.0]])
    motion.step(5.0, 0.05, far, active)
    assert np.allclose(motion.positions, flown), "a target that fled no longer follows its path"


def test_caged_fraction_counts_samples_with_every_gap_below_90_degrees():
    ring = np.array([[np.cos(a), np.sin(a)] for a in np.linspace(0, 2 * np.pi, 6, endpoint=False)])
    half = ring[:3]

    def sample(time, positions):
        return MetricSample(
            time=time,
            positions=3.0 * positions,
            steering_to=np.full((len(positions), 2), np.nan),
            active=np.ones(len(positions), bool),
            target_positions=np.zeros((1, 2)),
            obstacle_positions=np.zeros((0, 2)),
            pattern_count=1,
            new_robot_contacts=0,
            max_speed_since_last=0.0,
            min_clearance_since_last=None,
        )

    assert caged(sample(0.0, ring), 4.0) and not caged(sample(0.0, half), 4.0)
    samples = [sample(t, ring if t != 9.0 else half) for t in range(11)]
    metrics = compute_metrics(samples, "s", 10.0, 2.0, 4.0, False)
    assert metrics["caged_fraction"] == 2 / 3  # t = 8, 9, 10 in the final window


def test_a_noisy_run_logs_estimates_beside_the_truth():
    metrics = MetricsObserver()
    samples = []

    class Keep:
        def start(self, simulation):
            pass

        def sample(self, sample):
            samples.append(sample)

        def finish(self, simulation):
            pass

    Simulation(
        parse_scene(NOISY.format(seed=0)), preset("paper"), observers=[metrics, Keep()]
    ).run()
    last = samples[-1]
    assert last.estimated_positions.shape == last.positions.shape
    assert 0 < np.abs(last.estimated_positions - last.positions).max() < 0.2
    assert last.radio["sent"] > last.radio["lost"] > 0
    assert "caged_fraction" in metrics.metrics
    logged = encode_state(last)  # /swarm/state carries the estimates beside the truth
    assert np.array_equal(logged["estimated_positions"], last.estimated_positions)
    assert logged["radio"] == last.radio


def test_a_far_robot_keeps_its_claim_until_the_new_pattern_reaches_it():
    """Issue 9 item 5: until the new version reaches it, the far robot steers to a slot of
    the copy it holds (no fallback to another pattern's slots); on arrival its claim moves
    to the new copy's slot nearest its old one."""
    bench = _chain(4)
    for _ in range(40):
        bench.step()
    controller = bench.controller
    far = 3
    old = int(controller.pattern_of[far])
    old_slots = controller.patterns[old].slots
    bench.targets = bench.targets + np.array([[0.0, 0.3]])  # the next tick makes a new version
    rounds_on_old = 0
    for _ in range(100):  # a bound in rounds: the new copy must arrive
        if controller.pattern_of[far] != old:
            break
        kept_slot = controller.steering_to[far].copy()
        assert np.min(np.linalg.norm(old_slots - kept_slot, axis=1)) < 1e-12
        rounds_on_old += int(controller.pattern_of[0] != old)
        bench.step()
    assert rounds_on_old == 3, "three hops from the leader: three rounds on the old copy"
    new_slots = controller.patterns[int(controller.pattern_of[far])].slots
    nearest = new_slots[np.argmin(np.linalg.norm(new_slots - kept_slot, axis=1))]
    assert np.allclose(controller.steering_to[far], nearest)
