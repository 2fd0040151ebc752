"""A radio latency of an upper-layer period or more (issue 10's robustness curve at 0.5 s):
pattern versions, the leader's heartbeat and the convergecast count must survive the delay.
Static robots on a chain, only the first one sees the target; no MuJoCo."""

import dataclasses

import numpy as np

from ehgrn.lower.controller import SwarmController
from ehgrn.lower.messages import Election, GatheredFields, Inbox
from ehgrn.sim.radio import Radio
from ehgrn.upper.genome import preset

from ..realism_helpers import SETTINGS, Bench

#: control periods: more than the 10 between two upper-layer ticks, as 0.5 s is at 20 Hz
LATENCY_ROUNDS = 12


def _chain(count: int, radio_latency: float) -> Bench:
    """Robots 4.5 m apart (one radio hop each), the target 3 m behind robot 0."""
    positions = np.column_stack([4.5 * np.arange(count), np.zeros(count)])
    settings = dataclasses.replace(SETTINGS, radio_latency=radio_latency)
    controller = SwarmController(count, preset("paper"), settings)
    radio = Radio(5.0, 0.0, LATENCY_ROUNDS, np.random.default_rng(0))
    return Bench(controller, positions, np.array([[-3.0, 0.0]]), radio=radio)


def _run_with_a_drifting_target(bench: Bench, rounds: int) -> list[float]:
    """Step ``rounds`` rounds, the target moving 1 mm a round (so the leader makes a new
    version at every upper-layer tick); returns the leader's settled count each round."""
    counts = []
    for _ in range(rounds):
        bench.targets = bench.targets + np.array([0.0, 0.001])
        bench.step()
        counts.append(float(bench.controller.robot_count_estimate[0]))
    return counts


def test_pattern_versions_cross_a_latency_longer_than_the_upper_period():
    """Every version is replaced before it reaches the next robot: it must stay known while
    a message naming it is in flight, or no robot beyond the leader ever holds a pattern."""
    bench = _chain(4, LATENCY_ROUNDS * SETTINGS.control_period)
    _run_with_a_drifting_target(bench, 300)
    controller = bench.controller
    assert np.all(controller.pattern_of >= 0)
    leaders = {controller.pattern_leader[int(index)] for index in controller.pattern_of}
    assert leaders == {0}


def test_the_leaders_count_settles_on_the_whole_chain_under_latency():
    """Each partial sum of the convergecast lasts a round trip (2 (1 + 12) rounds): the
    count the leader first settles on must be the whole chain's, not a partial sum."""
    bench = _chain(4, LATENCY_ROUNDS * SETTINGS.control_period)
    counts = _run_with_a_drifting_target(bench, 300)
    settled = [c for c in counts if c > 0]
    assert settled and set(settled) == {4.0}


def _heartbeat_inbox(stamp: float, hop: int) -> Inbox:
    """Robot 1 tells robot 0 that leader 5 beat at ``stamp`` (s), ``hop`` hops from it."""
    fields = {
        "leader": np.array([5]),
        "leader_stamp": np.array([stamp]),
        "hop": np.array([hop]),
    }
    return Inbox(np.array([1]), np.array([0]), GatheredFields(fields, np.array([0])))


def test_a_heartbeat_is_old_by_its_hops_times_the_latency():
    """Three hops at 0.6 s each: 1.8 s old at arrival, past the 1 s memory but within
    1 s + 3 hops x 0.6 s; a heartbeat older than that is still dropped."""
    organising = np.zeros(6, dtype=bool)
    active = np.ones(6, dtype=bool)
    for latency, stamp, expected in [(0.6, 8.2, 5), (0.0, 8.2, -1), (0.6, 6.9, -1)]:
        election = Election.start(6)
        election.step(_heartbeat_inbox(stamp, 2), organising, active, 10.0, 1.0, latency)
        assert election.leader[0] == expected, (latency, stamp)
