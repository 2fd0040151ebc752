"""Which curve ``generate_patterns`` fits (``upper/pattern.py``): one per cluster, each round
its own target, and for a handful of isolated peak cells one curve through all of them
rather than the scene's fallback ring (``degenerate_ring``)."""

import numpy as np

from ehgrn.upper.degenerate import degenerate_ring
from ehgrn.upper.genome import preset
from ehgrn.upper.options import PatternRequirement, UpperLayerOptions
from ehgrn.upper.pattern import ClusterCache, generate_patterns

PAPER = preset("paper")


def test_isolated_peak_cells_get_a_curve_through_them_round_their_target():
    """Only the cells at the morphogen's maximum are candidates: eight cells 3.0 m from a
    target at (5, -2). The slots lie on a curve through them, about 3.0 m out, not on the
    fallback ring, which is 2 m out for this target."""
    target = np.array([5.0, -2.0])
    options = UpperLayerOptions(candidate_fraction=1.0)
    result = generate_patterns([target], [], PAPER, 20, options=options)
    radii = np.linalg.norm(result.candidate_points - target, axis=1)
    assert 1 <= len(radii) <= 16 and np.ptp(radii) < 0.1
    fallback = degenerate_ring(target[None], np.zeros((0, 2)), PatternRequirement(), 64)
    fallback_radius = np.linalg.norm(fallback.samples - target, axis=1).mean()
    assert abs(fallback_radius - radii.mean()) > 0.5  # the two curves can be told apart
    slots = np.linalg.norm(result.slots - target, axis=1)
    assert len(slots) == 20
    assert np.all(np.abs(slots - radii.mean()) < 0.1)


def test_two_far_targets_get_a_pattern_each_round_its_own_target():
    targets = np.array([[0.0, 0.0], [20.0, 4.0]])
    result = generate_patterns(targets, [], PAPER, 20)
    assert sorted(tuple(p.targets) for p in result.patterns) == [(0,), (1,)]
    for pattern in result.patterns:
        target = targets[pattern.targets[0]]
        distances = np.linalg.norm(pattern.slots - target, axis=1)
        assert len(pattern.slots) == 10
        assert np.all((distances > 2.0) & (distances < 4.0))  # in the paper's band


def test_two_targets_sharing_a_grid_get_a_curve_each():
    """10.5 m apart the targets share one grid (closer than 2 (d_max + sigma) = 10.8 m), and
    k-means splits the band into two rings: two patterns, each round its own target."""
    targets = np.array([[0.0, 0.0], [10.5, 0.0]])
    result = generate_patterns(targets, [], PAPER, 20)
    assert len(result.clusters) == 1
    assert sorted(tuple(int(t) for t in p.targets) for p in result.patterns) == [(0,), (1,)]
    for pattern in result.patterns:
        distances = np.linalg.norm(pattern.slots - targets[pattern.targets[0]], axis=1)
        assert len(pattern.slots) == 10 and np.all((distances > 2.0) & (distances < 4.0))


def test_a_cache_shared_by_different_options_gives_each_its_own_result():
    cache = ClusterCache()
    wide = generate_patterns([[0.0, 0.0]], [], PAPER, 20, cache=cache)
    options = UpperLayerOptions(candidate_fraction=0.95)
    narrow = generate_patterns([[0.0, 0.0]], [], PAPER, 20, options=options, cache=cache)
    alone = generate_patterns([[0.0, 0.0]], [], PAPER, 20, options=options)
    assert len(narrow.candidate_points) == len(alone.candidate_points)
    assert len(narrow.candidate_points) < len(wide.candidate_points)
    assert (cache.hits, cache.misses) == (0, 2)
    again = generate_patterns([[0.0, 0.0]], [], PAPER, 20, options=options, cache=cache)
    assert np.array_equal(again.slots, narrow.slots) and cache.hits == 1


def test_a_full_cache_drops_its_oldest_result():
    cache = ClusterCache(size=2)
    for x in (0.0, 1.0, 2.0):  # three inputs into two places: (0, 0) is dropped
        generate_patterns([[x, 0.0]], [], PAPER, 20, cache=cache)
    generate_patterns([[2.0, 0.0]], [], PAPER, 20, cache=cache)
    generate_patterns([[1.0, 0.0]], [], PAPER, 20, cache=cache)
    assert (cache.hits, cache.misses) == (2, 3)
    generate_patterns([[0.0, 0.0]], [], PAPER, 20, cache=cache)
    assert (cache.hits, cache.misses) == (2, 4)
