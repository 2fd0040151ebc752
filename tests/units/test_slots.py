"""Slots on the pattern curves (``upper/slots.py``), on exact circles and straight arcs."""

import numpy as np
import pytest

from ehgrn.upper.nurbs import circular_arc
from ehgrn.upper.options import UpperLayerOptions
from ehgrn.upper.slots import (
    ARC_PER_CHORD,
    _capped_shares,
    _in_band,
    capacity,
    curve_slots,
    min_spacing,
    offset_ring,
    ring_slots,
    share_slots,
)

SAMPLES = 2001


def _circle(radius=1.0, centre=(0.0, 0.0)):
    return circular_arc(np.array(centre), radius, 0.0, 2 * np.pi, SAMPLES)


def _half(radius=1.0):
    return circular_arc(np.zeros(2), radius, 0.0, np.pi, SAMPLES)


def test_share_slots_in_proportion_then_largest_remainders():
    assert share_slots(np.zeros(0), 5).tolist() == []
    # fewer robots than curves: no minimum, the longest get them
    assert share_slots(np.array([1.0, 5.0, 3.0]), 2).tolist() == [0, 1, 1]
    # quotas 2.5, 1.6, 0.9 of 5: floors 2, 1, 0, the short curve raised to one, and the
    # larger remainder (0.6 against 0.5) takes the last
    assert share_slots(np.array([5.0, 3.2, 1.8]), 5).tolist() == [2, 2, 1]
    assert share_slots(np.array([1.8, 3.2, 5.0]), 5).tolist() == [1, 2, 2]


def test_share_slots_keeps_one_per_curve_when_it_must_give_a_slot_back():
    """Quotas 2.94, 0.03, 0.03 of 3: raising both short curves to one leaves one too many,
    and it must come from the long curve (it once came from a short one: [2, 0, 1])."""
    assert share_slots(np.array([100.0, 1.0, 1.0]), 3).tolist() == [1, 1, 1]
    assert share_slots(np.array([33.0, 1.0, 1.0]), 7).tolist() == [5, 1, 1]


def test_slots_on_a_closed_curve_are_evenly_spaced_and_do_not_repeat_the_start():
    slots = curve_slots(_circle(), 4)
    assert slots == pytest.approx(np.array([[1, 0], [0, 1], [-1, 0], [0, -1]]), abs=1e-4)
    assert curve_slots(_circle(), 0).shape == (0, 2)


def test_slots_on_an_open_curve_take_both_ends_or_the_middle():
    slots = curve_slots(_half(), 3)
    assert slots == pytest.approx(np.array([[1, 0], [0, 1], [-1, 0]]), abs=1e-4)
    assert curve_slots(_half(), 1) == pytest.approx(np.array([[0, 1]]), abs=1e-4)


def test_capacity_counts_arcs_of_the_spacing_with_the_chord_allowance():
    circle, half = _circle(), _half()  # 2 pi and pi metres long
    spacing = 0.5
    closed = int(np.floor(2 * np.pi / (spacing * ARC_PER_CHORD)))
    assert capacity(circle, spacing) == closed == 11
    assert capacity(half, spacing) == int(np.floor(np.pi / (spacing * ARC_PER_CHORD))) + 1 == 6
    assert capacity(circle, 10.0) == 1  # never none
    assert capacity(circle, 0.0) == np.iinfo(np.int64).max


def test_shares_respect_each_rings_capacity_and_the_innermost_takes_any_overflow():
    # proportional 6 and 6, but the second ring holds only 2
    assert _capped_shares(np.array([1.0, 1.0]), np.array([10, 2]), 12).tolist() == [10, 2]
    # neither holds 12: the innermost takes the rest
    assert _capped_shares(np.array([1.0, 1.0]), np.array([4, 2]), 12).tolist() == [10, 2]
    # one each left over for three equal rings of room 1: the share goes round
    assert _capped_shares(np.array([1.0, 1.0, 1.0]), np.array([1, 1, 1]), 2).sum() == 2


def test_min_spacing_is_the_closest_pair_or_none():
    assert min_spacing(np.zeros((1, 2))) is None
    assert min_spacing(np.array([[0.0, 0.0], [0.6, 0.8]])) == pytest.approx(1.0)
    slots = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 0.5]])
    assert min_spacing(slots) == pytest.approx(0.5)


def test_a_ring_too_short_for_its_robots_gets_further_rings_the_spacing_apart():
    """A 1 m circle holds 11 slots 0.5 m apart; 20 robots need another ring, outward (the
    band around the centre is open), about 0.525 m further out."""
    options = UpperLayerOptions()
    slots, rings = ring_slots(_circle(), np.zeros(2), 20, 0.5, options)
    assert len(slots) == 20 and len(rings) == 1
    radii = np.hypot(*rings[0].samples.T)
    assert radii == pytest.approx(1.0 + 0.5 * ARC_PER_CHORD, abs=0.02)
    assert min_spacing(slots) >= 0.5 - 1e-6
    # enough room on the first ring: no further ring
    slots, rings = ring_slots(_circle(), np.zeros(2), 8, 0.5, options)
    assert len(slots) == 8 and rings == []
    # the band forbids going outward: the next ring is inward
    slots, rings = ring_slots(
        _circle(2.0), np.zeros(2), 30, 0.5, options, np.zeros((1, 2)), (1.0, 2.2)
    )
    assert len(slots) == 30
    assert np.hypot(*rings[0].samples.T).max() < 2.0


def test_an_offset_ring_moves_out_or_in_from_the_centre_whatever_the_curves_direction():
    options = UpperLayerOptions()
    centre = np.array([5.0, 3.0])
    counter = circular_arc(centre, 1.0, 0.0, 2 * np.pi, SAMPLES)
    clockwise = circular_arc(centre, 1.0, 0.0, -2 * np.pi, SAMPLES)
    for curve in (counter, clockwise):
        outward = offset_ring(curve, centre, 0.5, options)
        inward = offset_ring(curve, centre, -0.5, options)
        assert np.hypot(*(outward.samples - centre).T) == pytest.approx(1.5, abs=0.01)
        assert np.hypot(*(inward.samples - centre).T) == pytest.approx(0.5, abs=0.01)


def test_a_curve_is_in_the_band_only_if_every_sample_is():
    circle = _circle()  # radius 1 round the origin
    anchor = np.array([[0.5, 0.0]])  # samples 0.5 to 1.5 m from it
    assert _in_band(circle, anchor, (0.4, 1.6))
    assert not _in_band(circle, anchor, (0.4, 1.2))
    assert not _in_band(circle, anchor, (0.6, 1.6))
    # the nearest of several anchors counts
    assert _in_band(circle, np.array([[0.5, 0.0], [-0.5, 0.0]]), (0.4, 1.2))


def test_only_a_full_turn_is_a_closed_ring():
    assert _circle().closed and circular_arc(np.zeros(2), 1.0, 0.5, -2 * np.pi, SAMPLES).closed
    for sweep in (5.5, 2 * np.pi - 1e-6, np.pi):
        assert not circular_arc(np.zeros(2), 1.0, 0.0, sweep, SAMPLES).closed


def test_the_band_is_measured_from_the_anchors_where_they_are():
    circle = _circle(centre=(5.0, 0.0))
    assert _in_band(circle, np.array([[5.5, 0.0]]), (0.4, 1.6))
    assert not _in_band(circle, np.array([[5.5, 0.0]]), (0.4, 1.2))
