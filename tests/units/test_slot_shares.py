"""How robots are shared out (``upper/slots.py``): among curves (``share_slots``), among
the rings of one curve (``_capped_shares``), and when a further ring is needed."""

import numpy as np

from ehgrn.upper.genome import preset
from ehgrn.upper.options import UpperLayerOptions
from ehgrn.upper.pattern import generate_patterns
from ehgrn.upper.slots import _capped_shares, capacity, share_slots

PAPER = preset("paper")


def test_raising_short_curves_gives_back_from_the_curve_most_over_its_quota():
    """Quotas about 3.9, 2.1, 0 and 0 of 6: floors 3 and 2, the two short curves raised to
    one slot each, one too many. Curve 1 is the most over its quota (2 - 2.1 against
    3 - 3.9), so it gives the slot back."""
    assert share_slots([3.9, 2.1, 1e-4, 1e-4], 6).tolist() == [3, 1, 1, 1]


def test_rings_are_shared_in_proportion_to_length():
    lengths = np.array([10.0, 20.0, 30.0])
    assert _capped_shares(lengths, np.array([100, 100, 100]), 12).tolist() == [2, 4, 6]


def test_a_full_ring_passes_its_quota_on_to_the_open_ones():
    # equal lengths, 10 robots: 5 and 5, but ring 0 holds 3, so ring 1 takes the other 7
    shares = _capped_shares(np.array([10.0, 10.0]), np.array([3, 100]), 10)
    assert shares.tolist() == [3, 7]


def test_a_single_robot_goes_to_the_largest_remainder():
    # quotas 1/3 and 2/3: no whole robot for either, the longer ring takes it
    assert _capped_shares(np.array([1.0, 2.0]), np.array([100, 100]), 1).tolist() == [0, 1]
    assert _capped_shares(np.array([2.0, 1.0]), np.array([100, 100]), 1).tolist() == [1, 0]


def test_a_ring_exactly_full_needs_no_second_ring():
    spacing = UpperLayerOptions().slot_spacing
    curve = generate_patterns([[0.0, 0.0]], [], PAPER, 20).patterns[0].curve
    full = capacity(curve, spacing)
    assert len(generate_patterns([[0.0, 0.0]], [], PAPER, full).patterns[0].rings) == 0
    assert len(generate_patterns([[0.0, 0.0]], [], PAPER, full + 1).patterns[0].rings) == 1


def test_rings_do_not_go_inward_past_d_min_however_many_robots():
    """300 robots: once the inward rings reach d_min (2 m) the rest go further outward."""
    result = generate_patterns([[0.0, 0.0]], [], PAPER, 300)
    distances = np.linalg.norm(result.slots, axis=1)
    assert len(result.slots) == 300
    assert distances.min() > 1.95 and distances.max() > 4.0


def test_when_every_ring_is_full_the_innermost_takes_the_rest():
    """Equal lengths, 14 robots, capacities 3 and 8: 3 and 7, then ring 1 fills to 8 (not
    to 11: the rest of its quota is more than it holds), and ring 0 takes the last 3."""
    shares = _capped_shares(np.array([10.0, 10.0]), np.array([3, 8]), 14)
    assert shares.tolist() == [6, 8]
