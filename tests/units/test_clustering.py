"""How many patterns (``upper/clustering.py``): band pieces and the k-means rule."""

import numpy as np

from ehgrn.upper.clustering import band_components, cluster_candidates
from ehgrn.upper.proteins import Grid


def test_band_pieces_are_eight_connected():
    grid = Grid(0.0, 0.0, 1.0, 5, 3)
    mask = np.zeros(grid.shape, dtype=bool)
    mask[0, 0] = mask[1, 1] = True  # diagonal neighbours: one piece
    mask[0, 4] = mask[2, 4] = True  # a cell apart: two pieces
    labels = band_components(mask.ravel(), grid).tolist()
    # in mask order: (0, 0), (0, 4), (1, 1), (2, 4)
    assert labels[0] == labels[2]
    assert len({labels[0], labels[1], labels[3]}) == 3


def _segment(start, stop, count=40):
    return np.column_stack([np.linspace(start, stop, count), np.zeros(count)])


def test_no_candidates_give_no_labels_and_one_piece_is_one_cluster():
    assert cluster_candidates(np.zeros((0, 2)), np.zeros(0, int), 3, 0.3, 100).shape == (0,)
    points = _segment(0.0, 4.0)
    labels = cluster_candidates(points, np.zeros(40, int), 3, 0.3, 100)
    assert labels.tolist() == [0] * 40


def test_far_pieces_are_two_patterns_near_ones_share_one():
    """Two 1 m pieces: 11 m apart their joint cost is ~120 times theirs (two patterns); 0.2 m
    apart ~5 times, within 1 / 0.1 (one pattern) but not within 1 / 0.3."""
    components = np.repeat([0, 1], 40)
    far = np.vstack([_segment(0.0, 1.0), _segment(12.0, 13.0)])
    labels = cluster_candidates(far, components, 3, 0.3, 100)
    assert len(set(labels[:40])) == len(set(labels[40:])) == 1 and labels[0] != labels[-1]
    near = np.vstack([_segment(0.0, 1.0), _segment(1.2, 2.2)])
    assert set(cluster_candidates(near, components, 3, 0.1, 100).tolist()) == {0}
    assert len(set(cluster_candidates(near, components, 3, 0.3, 100).tolist())) == 2
    # at most one cluster allowed and it fails the rule: the pieces themselves
    assert cluster_candidates(far, components, 1, 0.3, 100).tolist() == components.tolist()


def test_a_subsample_labels_every_point_by_its_piece_or_the_nearest_centre():
    """81 points, at most 41 sampled: every other one. Piece 2 is the single point 41, which
    the sample skips, 0.2 m past the end of piece 1."""
    first, second = _segment(0.0, 1.0), _segment(12.0, 13.0)
    points = np.vstack([first, second[:1], [[13.2, 0.0]], second[1:]])
    components = np.array([0] * 40 + [1, 2] + [1] * 39)
    labels = cluster_candidates(points, components, 3, 0.3, 41)
    assert labels[41] == labels[40] != labels[0]
    assert len(set(labels[:40])) == 1 and len(set(labels[components == 1])) == 1


def test_pieces_the_sample_skips_take_the_nearest_centre_in_the_plane():
    """82 points sampled every third one (at most 40). At most one cluster allowed, which
    the rule refuses (one cluster of both pieces costs about 3.7 times the pieces'), so the
    two sampled pieces are the clusters: piece 0 along x from 0 to 20 m (centre near
    (9.7, 0)), piece 1 from 23 to 24 m (centre (23.5, 0)). Two single-point pieces fall
    between samples: (10, -30) is nearer centre 0 (squared 900 against 1082 m^2) and
    (30, 0) nearer centre 1. The unsampled end of piece 0 near x = 20 m, nearer centre 1,
    stays in its piece's cluster."""
    first, second = _segment(0.0, 20.0), _segment(23.0, 24.0)
    points = np.vstack([first, second[:1], [[10.0, -30.0]], second[1:2], [[30.0, 0.0]], second[2:]])
    components = np.array([0] * 40 + [1, 2, 1, 3] + [1] * 38)
    labels = cluster_candidates(points, components, 1, 0.5, 40)
    expected = [0] * 40 + [1, 0, 1, 1] + [1] * 38
    assert labels.tolist() == expected


def test_labels_are_integers_also_for_one_piece_and_for_none():
    assert cluster_candidates(np.zeros((0, 2)), np.zeros(0, int), 3, 0.3, 100).dtype == np.int64
    one = cluster_candidates(_segment(0.0, 4.0), np.zeros(40, int), 3, 0.3, 100)
    assert one.dtype == np.int64


def test_the_split_rule_is_a_ratio_whatever_the_size_of_the_band():
    """The case above shrunk 20 times (pieces of 5 cm, 1 cm apart): costs shrink 400 times,
    the ratio does not, so the verdicts are the same (no absolute tolerance)."""
    components = np.repeat([0, 1], 40)
    near = np.vstack([_segment(0.0, 1.0), _segment(1.2, 2.2)]) / 20
    assert set(cluster_candidates(near, components, 3, 0.1, 100).tolist()) == {0}
    assert len(set(cluster_candidates(near, components, 3, 0.3, 100).tolist())) == 2


def test_two_near_pieces_and_a_far_one_make_two_patterns():
    """k = 1 fails the rule; k = 2 groups the near pair (0.2 m apart) against the far piece
    and passes it, before the pieces themselves (k = 3) are tried."""
    components = np.repeat([0, 1, 2], 40)
    points = np.vstack([_segment(0.0, 1.0), _segment(1.2, 2.2), _segment(14.0, 15.0)])
    labels = cluster_candidates(points, components, 3, 0.1, 200)
    assert len(set(labels[:80].tolist())) == 1 and labels[0] != labels[-1]
    assert len(set(labels.tolist())) == 2
