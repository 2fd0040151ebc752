"""Robot collisions under latency (issue 10): a herd that lost one slot must spread over the
free slots instead of jumping as one to the nearest, and no robot may drive into a robot it
senses. Cases small enough to work out by hand."""

import numpy as np
import pytest

from ehgrn.lower.claims import UNCLAIMED, NeighbourClaims, claim_slots
from ehgrn.lower.messages import Detections
from ehgrn.lower.safety import neighbour_brake

#: five slots 1 m apart on the x axis
SLOTS = np.column_stack([np.arange(5.0), np.zeros(5)])


def _everyone_hears_everyone(positions, claimed_points):
    """Each robot hears every other's claim (a point, or NaN: unclaimed) and position."""
    count = len(positions)
    receivers, senders = (a.ravel() for a in np.meshgrid(np.arange(count), np.arange(count)))
    other = receivers != senders
    receivers, senders = receivers[other], senders[other]
    points = claimed_points[senders]
    return NeighbourClaims(
        receivers,
        senders,
        points,
        np.linalg.norm(positions[senders] - points, axis=1),
        positions[senders],
        np.full(len(senders), -1),
    )


def test_robots_that_lost_one_slot_together_take_distinct_next_bests_by_distance():
    """Four robots claim slot 0; the nearest keeps it. Each other robot has 1, 2, 3 heard
    rivals nearer to slot 0 and takes its 1st, 2nd, 3rd nearest free slot: one each,
    where taking the nearest free slot would send all three to slot 1."""
    positions = np.array([[0.0, 0.1], [0.0, 0.3], [0.0, 0.5], [0.0, 0.7]])
    heard = _everyone_hears_everyone(positions, np.repeat(SLOTS[:1], 4, axis=0))
    claims, _ = claim_slots(positions, np.arange(4), np.zeros(4, dtype=np.int64), SLOTS, heard)
    assert claims.tolist() == [0, 1, 2, 3]


def test_a_searching_robot_leaves_the_nearest_free_slot_to_a_nearer_searcher():
    """Two unclaimed robots hear each other unclaimed; both see slot 1 as the nearest free
    one. The farther of the two takes its second nearest free slot (slot 2)."""
    positions = np.array([[1.0, 0.2], [1.0, 0.6]])
    heard = _everyone_hears_everyone(positions, np.full((2, 2), np.nan))
    slots = SLOTS[1:3]  # slots at x = 1 and x = 2
    claims, _ = claim_slots(positions, np.arange(2), np.full(2, UNCLAIMED), slots, heard)
    assert claims.tolist() == [0, 1]


def test_a_lone_loser_still_takes_its_nearest_free_slot():
    """One rival nearer: the rule is Eq. 20's nearest free slot, as before."""
    positions = np.array([[0.0, 0.1], [0.0, 0.3]])
    heard = _everyone_hears_everyone(positions, np.repeat(SLOTS[:1], 2, axis=0))
    claims, _ = claim_slots(positions, np.arange(2), np.zeros(2, dtype=np.int64), SLOTS, heard)
    assert claims.tolist() == [0, 1]


def _pair(gap_between_centres: float) -> Detections:
    """Robot 0 at the origin and robot 1 on the x axis, each sensing the other."""
    return Detections(
        np.array([0, 1]),
        np.array([1, 0]),
        np.array([[gap_between_centres, 0.0], [0.0, 0.0]]),
        2,
    )


def test_the_brake_caps_the_speed_toward_a_sensed_neighbour_only():
    """Both face +x: robot 0 drives at robot 1 0.3 m ahead and is held to gamma * h;
    robot 1 drives away and is not braked; a robot turned 60 degrees off gets 1 / cos."""
    positions = np.array([[0.0, 0.0], [0.3, 0.0]])
    low, high = neighbour_brake(positions, np.zeros(2), _pair(0.3), 0.037, 0.02, 2.0, None)
    gap = 0.3 - 2 * 0.037 - 0.02
    assert high[0] == pytest.approx(2.0 * gap)
    assert np.isinf(high[1]) and np.all(np.isinf(low))
    headings = np.array([np.pi / 3, 0.0])
    _, high = neighbour_brake(positions, headings, _pair(0.3), 0.037, 0.02, 2.0, None)
    assert high[0] == pytest.approx(2.0 * gap / np.cos(np.pi / 3))


def test_inside_the_margin_the_brake_stops_forward_motion_but_not_backing_up():
    positions = np.array([[0.0, 0.0], [0.08, 0.0]])
    low, high = neighbour_brake(positions, np.zeros(2), _pair(0.08), 0.037, 0.02, 2.0, None)
    assert high[0] == 0.0 and low[0] == -np.inf


def test_an_obstacle_layer_demand_to_move_on_outranks_the_brake():
    """The obstacle layer asks robot 0 for at least 0.5 m/s forward: the brake may not cap
    it below that, even with a neighbour just ahead."""
    positions = np.array([[0.0, 0.0], [0.08, 0.0]])
    limits = (np.array([0.5, -np.inf]), np.array([0.8, np.inf]))
    low, high = neighbour_brake(positions, np.zeros(2), _pair(0.08), 0.037, 0.02, 2.0, limits)
    assert low[0] == 0.5 and high[0] == 0.5
    assert np.isinf(high[1])
