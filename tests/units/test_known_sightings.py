"""A broadcast's sightings as known entries only (``messages.KnownSightings``), and several
broadcasts stacked one after the other, as the radio gathers them."""

import numpy as np

from ehgrn.lower.messages import KnownSightings

INF = np.inf


def _part(stamps, positions):
    return KnownSightings.of(np.array(stamps, float), np.array(positions, float))


def test_stacked_broadcasts_keep_each_robots_entries_with_rows_renumbered():
    # broadcast A: 2 robots x 2 items, robot 0 knows item 1, robot 1 both
    a = _part([[-INF, 1.0], [2.0, 3.0]], [[[0, 0], [1, 1]], [[2, 2], [3, 3]]])
    # broadcast B: 1 robot that knows item 0
    b = _part([[4.0, -INF]], [[[4, 4], [0, 0]]])
    both = KnownSightings.stack([a, b])
    assert len(a) == 2 and len(b) == 1 and len(both) == 3
    assert both.starts.tolist() == [0, 1, 3, 4]  # robot r's entries: starts[r]:starts[r + 1]
    assert both.items.tolist() == [1, 0, 1, 0]
    assert both.stamps.tolist() == [1.0, 2.0, 3.0, 4.0]
    assert both.positions.tolist() == [[1, 1], [2, 2], [3, 3], [4, 4]]


def test_a_broadcast_knowing_nothing_stacks_as_rows_without_entries():
    empty = _part([[-INF, -INF]], [[[0, 0], [0, 0]]])
    known = _part([[5.0, 6.0]], [[[5, 5], [6, 6]]])
    both = KnownSightings.stack([empty, known, empty])
    assert len(both) == 3 and both.starts.tolist() == [0, 0, 2, 2]
    assert both.items.tolist() == [0, 1] and both.stamps.tolist() == [5.0, 6.0]


def test_one_broadcast_stacks_as_itself():
    # the radio stacks only when several rounds are due, but a stack of one is that table
    a = _part([[-INF, 1.0], [2.0, 3.0]], [[[0, 0], [1, 1]], [[2, 2], [3, 3]]])
    one = KnownSightings.stack([a])
    assert len(one) == 2 and one.starts.tolist() == a.starts.tolist() == [0, 1, 3]
    assert one.items.tolist() == [1, 0, 1] and one.stamps.tolist() == [1.0, 2.0, 3.0]
    assert one.positions.tolist() == [[1, 1], [2, 2], [3, 3]]
