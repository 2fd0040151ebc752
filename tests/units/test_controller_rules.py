"""Rules of the swarm controller (``lower/controller.py``) checked on a hand-made state, without
MuJoCo and mostly without a run: what an unclaimed holder broadcasts, how long a version
nobody holds is kept, how long the count must hold still, and the slot spacing handed to
the upper layer."""

import dataclasses

import numpy as np
import pytest

from ehgrn.lower.claims import UNCLAIMED
from ehgrn.lower.controller import NEIGHBOUR_MARGIN, SwarmController
from ehgrn.upper.genome import preset

from ..realism_helpers import SETTINGS, Bench

CLAIMS = dataclasses.replace(SETTINGS, slot_rule="claims")


def _in_flight(latency, held_at, now=10.0, held=(7,)):
    settings = dataclasses.replace(SETTINGS, radio_latency=latency, message_memory=1.0)
    controller = SwarmController(2, preset("paper"), settings)
    controller._listened_at = now
    controller._held_at = dict(held_at)
    return controller._in_flight(set(held))


def test_without_latency_only_the_held_versions_are_kept():
    assert _in_flight(0.0, {3: 9.9}) == {7}


def test_under_latency_a_version_is_kept_for_the_latency_plus_the_memory_after_last_held():
    """Latency 0.5 s, memory 1 s, now 10 s: a version last held at 8.5 s is kept, one
    last held at 8.4 s is dropped; the held one (7) is kept and stamped now."""
    assert _in_flight(0.5, {3: 8.5, 4: 9.0, 5: 8.4}) == {3, 4, 7}
    settings = dataclasses.replace(SETTINGS, radio_latency=0.5)
    controller = SwarmController(2, preset("paper"), settings)
    controller._listened_at = 10.0
    controller._in_flight({7})
    assert controller._held_at == {7: 10.0}


def test_the_count_holds_still_for_the_settle_rounds_plus_twice_the_latency_in_rounds():
    """Period 0.05 s: a latency of 0.1 s is 2 rounds, so 10 + 2 * 2 = 14 rounds; 0.12 s
    rounds to 2 rounds as well; no latency, the 10 rounds alone."""
    for latency, rounds in ((0.0, 10), (0.1, 14), (0.12, 14), (0.2, 18)):
        settings = dataclasses.replace(SETTINGS, radio_latency=latency, count_settle_rounds=10)
        assert SwarmController(2, preset("paper"), settings)._settle_rounds() == rounds


def test_the_slots_of_a_pattern_stay_r_n_apart():
    """With r_n = 1 m (the upper layer's own default spacing is 0.4 m), 40 robots round one
    target get slots no nearer than 1 m to each other."""
    settings = dataclasses.replace(SETTINGS, neighbourhood_radius=1.0)
    controller = SwarmController(40, preset("paper"), settings)
    none = np.zeros((0, 2))
    index = controller._pattern_index(np.array([[0.0, 0.0]]), none, 40, np.array([0]), 0)
    slots = controller.patterns[index].slots
    gaps = np.linalg.norm(slots[:, None] - slots[None], axis=2) + np.diag(np.full(len(slots), 9))
    assert len(slots) >= 2 and gaps.min() >= 1.0 - 1e-9


def _two_slots(controller, shift=0.0):
    """A copy with two slots about a target at (``shift``, 0), made by the upper layer."""
    none = np.zeros((0, 2))
    target = np.array([[shift, 0.0]])
    return controller._pattern_index(target, none, 2, np.array([0]), int(shift))


def _slotless(controller, like):
    """A copy in which the upper layer found no pattern (so no slot), by id ``like``'s
    inputs: the id is the next free one."""
    index = controller._next_pattern
    controller._next_pattern += 1
    controller.patterns[index] = dataclasses.replace(controller.patterns[like], patterns=[])
    controller.pattern_targets[index] = []
    controller.pattern_leader[index] = controller.pattern_leader[like]
    return index


def _held_still(controller, positions, rounds=4):
    """Static robots, no target in sight (so nobody regenerates), everyone in radio range."""
    controller.positions = positions.copy()
    bench = Bench(controller, positions, np.array([[90.0, 90.0]]), comm_range=20.0)
    bench.round = 1  # no upper-layer tick
    for _ in range(rounds):
        bench.step()


def test_holders_of_a_copy_without_slots_are_unclaimed_and_the_others_still_claim():
    """Copies 0 and 2 have no slot, copy 1 two. Robots 0 and 1 stand on copy 1's slots,
    robot 2 holds copy 0, robot 3 copy 2. Taking the copies, robots 0 and 1 claim the slots
    they stand on and robots 2 and 3 nothing; every rule keeps it so."""
    for rule in ("claims", "assignment", "nearest"):
        controller = SwarmController(
            4, preset("paper"), dataclasses.replace(SETTINGS, slot_rule=rule)
        )
        first = _two_slots(controller)
        real = _two_slots(controller, 0.3)
        assert (first, real) == (0, 1)
        last = _slotless(controller, real)
        controller.patterns[first] = dataclasses.replace(controller.patterns[first], patterns=[])
        slots = controller.patterns[real].slots
        positions = np.vstack([slots, [[0.0, 5.0], [0.0, -5.0]]])
        controller.positions = positions.copy()
        controller._hold(np.arange(4), np.array([real, real, first, last]), np.zeros(4))
        assert controller.claim.tolist() == [0, 1, UNCLAIMED, UNCLAIMED]
        _held_still(controller, positions)
        assert controller.claim.tolist() == [0, 1, UNCLAIMED, UNCLAIMED], rule
        assert np.allclose(controller.steering_to[:2], slots), rule
        assert np.isnan(controller.outbox()["claim"][2:]).all()


def test_under_the_claims_rule_the_holders_of_every_copy_claim_in_one_round():
    """Copies 0 and 1, two slots each, 10 m apart; robots 0 and 1 on copy 0's slots,
    robots 2 and 3 on copy 1's: each steers to the slot under it."""
    controller = SwarmController(4, preset("paper"), CLAIMS)
    first, second = _two_slots(controller), _two_slots(controller, 10.0)
    slots = np.vstack([controller.patterns[first].slots, controller.patterns[second].slots])
    controller.positions = slots.copy()
    controller._hold(np.arange(4), np.array([first, first, second, second]), np.zeros(4))
    _held_still(controller, slots)
    assert controller.claim.tolist() == [0, 1, 0, 1]
    assert np.allclose(controller.steering_to, slots)


def test_the_central_rules_solve_each_copy_over_its_own_holders():
    """Copies 0 and 1, two slots each, 10 m apart; robots 0 and 1 on copy 0's slots, robots
    2 and 3 on copy 1's: under either central rule each robot gets the slot under it."""
    for rule in ("assignment", "nearest"):
        settings = dataclasses.replace(SETTINGS, slot_rule=rule)
        controller = SwarmController(4, preset("paper"), settings)
        first, second = _two_slots(controller), _two_slots(controller, 10.0)
        slots = np.vstack([controller.patterns[first].slots, controller.patterns[second].slots])
        controller._hold(np.arange(4), np.array([first, first, second, second]), np.zeros(4))
        _held_still(controller, slots, rounds=1)
        assert controller.claim.tolist() == [0, 1, 0, 1], rule
        assert np.allclose(controller.steering_to, slots), rule


def test_the_central_rules_leave_a_surplus_robot_out_or_send_it_to_its_nearest_slot():
    """Three robots, a copy with two slots: robots 0 and 1 on them, robot 2 0.3 m from slot
    1. The central solve leaves robot 2 out (no target to steer to); Eq. 20 sends it to slot
    1. A copy of one slot: under Eq. 20 every holder steers to it."""
    expected = {"assignment": [0, 1, UNCLAIMED], "nearest": [0, 1, 1]}
    for rule, claims in expected.items():
        controller = SwarmController(
            3, preset("paper"), dataclasses.replace(SETTINGS, slot_rule=rule)
        )
        copy = _two_slots(controller)
        slots = controller.patterns[copy].slots
        positions = np.vstack([slots, slots[1] + [0.3, 0.0]])
        controller._hold(np.arange(3), np.full(3, copy), np.zeros(3))
        _held_still(controller, positions, rounds=1)
        assert controller.claim.tolist() == claims
        given = np.array(claims) >= 0
        assert np.allclose(controller.steering_to[given], slots[np.array(claims)[given]])
        assert np.isnan(controller.steering_to[~given]).all()
    controller = SwarmController(
        2, preset("paper"), dataclasses.replace(SETTINGS, slot_rule="nearest")
    )
    none = np.zeros((0, 2))
    one = controller._pattern_index(np.array([[0.0, 0.0]]), none, 1, np.array([0]), 0)
    slot = controller.patterns[one].slots
    assert len(slot) == 1
    controller._hold(np.arange(2), np.full(2, one), np.zeros(2))
    _held_still(controller, slot + [[0.5, 0.0], [-0.5, 0.0]], rounds=1)
    assert controller.claim.tolist() == [0, 0] and np.allclose(controller.steering_to, slot)


def test_the_neighbour_brake_widens_its_margin_by_three_sensing_noise_deviations():
    """Robot 0 faces robot 1, 0.3 m ahead (ideal sensors); the spec's sensing noise is 1 cm.
    The forward limit is gamma times the gap less both bodies and the margin widened by 3 cm."""
    settings = dataclasses.replace(SETTINGS, sensing_noise=0.01)
    controller = SwarmController(2, preset("paper"), settings)
    bench = Bench(controller, np.array([[0.0, 0.0], [0.3, 0.0]]), np.array([[90.0, 90.0]]))
    _, high = controller._brake_for_neighbours(bench.sense(), None)
    gap = 0.3 - 2 * settings.body_radius - (NEIGHBOUR_MARGIN + 0.03)
    assert high[0] == pytest.approx(controller.safety.options.gamma * gap)
    assert np.isinf(high[1])


def test_a_leader_that_stops_organising_is_forgotten_once_the_memory_passes():
    """Robot 0 sees the target and leads; robot 1 follows. The target leaves robot 0's sight:
    one message memory (1 s, 20 rounds) later nobody leads."""
    controller = SwarmController(2, preset("paper"), SETTINGS)
    bench = Bench(
        controller, np.array([[0.0, 0.0], [2.0, 0.0]]), np.array([[-1.0, 0.0]]), sensing_range=1.5
    )
    for _ in range(3):
        bench.step()
    assert controller.election.leader.tolist() == [0, 0]
    bench.targets = np.array([[90.0, 90.0]])
    for _ in range(24):
        bench.step()
    assert controller.election.leader.tolist() == [-1, -1]
