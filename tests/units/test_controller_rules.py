"""Rules of the swarm controller (``lower/controller.py``) checked on a hand-made state, without
MuJoCo and mostly without a run: what an unclaimed holder broadcasts, how long a version
nobody holds is kept, how long the count must hold still, and the slot spacing handed to
the upper layer."""

import dataclasses

import numpy as np

from ehgrn.lower.claims import UNCLAIMED
from ehgrn.lower.controller import SwarmController
from ehgrn.upper.genome import preset

from ..realism_helpers import SETTINGS, Bench

CLAIMS = dataclasses.replace(SETTINGS, slot_rule="claims")


def test_a_holder_left_unclaimed_broadcasts_no_claim():
    """Three robots hold a copy with two slots; robots 0 and 1 sit on them, robot 2 (0.3 m
    from slot 1) is left unclaimed. Its broadcast claim is no point and no distance; the
    others broadcast their slots from 0 m."""
    controller = SwarmController(3, preset("paper"), CLAIMS)
    none = np.zeros((0, 2))
    two = controller._pattern_index(np.array([[0.0, 0.0]]), none, 2, np.array([0]), 0)
    slots = controller.patterns[two].slots
    positions = np.vstack([slots, slots[1] + [0.3, 0.0]])
    controller.positions = positions.copy()
    controller._hold(np.arange(3), np.full(3, two), np.zeros(3))
    bench = Bench(controller, positions, np.array([[50.0, 50.0]]), comm_range=20.0)
    bench.round = 1  # no upper-layer tick
    for _ in range(6):
        bench.step()
    assert controller.claim.tolist() == [0, 1, UNCLAIMED]
    outbox = controller.outbox()
    assert np.allclose(outbox["claim"][:2], slots)
    assert np.all(np.isnan(outbox["claim"][2]))
    assert outbox["claim_distance"].tolist() == [0.0, 0.0, np.inf]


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
