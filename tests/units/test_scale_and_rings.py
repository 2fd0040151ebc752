"""Scene scale, target clusters and grids (``upper/grid.py``); the degenerate field's ring
(``upper/degenerate.py``). Distances worked out by hand in the comments."""

import numpy as np
import pytest

from ehgrn.upper.degenerate import _longest_run, clearing_radius, degenerate_ring
from ehgrn.upper.grid import (
    MAX_CELLS,
    GridTooLarge,
    SceneScale,
    cluster_cells,
    cluster_grid,
    nearby_obstacles,
    target_clusters,
)
from ehgrn.upper.options import PatternRequirement, UpperLayerOptions
from ehgrn.upper.proteins import Grid


def test_the_scale_follows_the_band_and_the_obstacle_distance():
    options = UpperLayerOptions()
    half = SceneScale.of(PatternRequirement(d_min=1.0, d_max=2.0, d_obs_min=3.0), options)
    assert half.length == pytest.approx(0.5)  # (1 + 2) / (2 + 4)
    assert half.resolution == pytest.approx(0.5 * options.resolution)
    assert half.margin == pytest.approx(0.5 * options.margin)
    assert half.target_sigma == pytest.approx(0.5 * options.protein_sigma)
    assert half.band_width == pytest.approx(0.5 * options.band_width)
    assert half.obstacle_sigma == pytest.approx(0.75 * options.protein_sigma)  # 3 / 4
    requirement = PatternRequirement(d_min=1.0, d_max=2.0, d_obs_min=3.0)
    assert half.linkage(requirement) == pytest.approx(2 * (2.0 + half.target_sigma))


def test_targets_cluster_by_single_linkage_in_the_order_of_their_first_target():
    targets = np.array([[0.0, 0.0], [10.0, 0.0], [1.5, 0.0], [30.0, 0.0], [3.0, 0.0]])
    clusters = target_clusters(targets, 2.0)
    assert [c.tolist() for c in clusters] == [[0, 2, 4], [1], [3]]  # a chain joins


SCALE = SceneScale(
    length=1.0, resolution=0.5, margin=1.0, target_sigma=1.0, obstacle_sigma=1.0, band_width=1.0
)


def test_a_clusters_cells_are_counted_before_its_grid_is_made():
    targets = np.array([[0.0, 0.0], [2.0, 1.0]])
    # extent 2 + 2 by 1 + 2 m, half-metre cells: 9 by 7
    assert cluster_cells(targets, SCALE) == 63
    grid = cluster_grid(targets, SCALE)
    assert (grid.nx, grid.ny, grid.x0, grid.y0) == (9, 7, -1.0, -1.0)
    fine = SceneScale(1.0, 1e-3, 1.0, 1.0, 1.0, 1.0)
    assert cluster_cells(targets, fine) > MAX_CELLS
    with pytest.raises(GridTooLarge, match=f"more than the limit of {MAX_CELLS}"):
        cluster_grid(targets, fine)


def test_obstacles_within_four_protein_widths_of_the_grid_reach_it():
    grid = Grid(0.0, 0.0, 1.0, 5, 4)  # x 0..4, y 0..3
    obstacles = np.array([[6.0, 1.0], [9.0, 1.0], [6.0, 7.0], [1.0, 1.0], [-3.9, -0.1]])
    # outside by 2, 5, (2, 4) -> 4.47, 0 and (3.9, 0.1) -> 3.9 m
    assert nearby_obstacles(obstacles, grid, SCALE).tolist() == [True, False, False, True, True]


def test_the_clearing_radius_steps_past_every_obstacle_it_would_come_near():
    centre = np.zeros(2)
    assert clearing_radius(centre, 2.0, np.array([[3.0, 0.0]]), 1.5) == 4.5
    assert clearing_radius(centre, 2.0, np.array([[0.0, 5.5], [3.0, 0.0]]), 1.5) == 7.0
    assert clearing_radius(centre, 2.0, np.array([[10.0, 0.0]]), 1.5) == 2.0
    # exactly the clearance away already: kept
    assert clearing_radius(centre, 2.0, np.array([[3.5, 0.0]]), 1.5) == 2.0


REQUIREMENT = PatternRequirement(d_min=2.0, d_max=4.0, d_obs_min=4.0)


def _radii(curve, centre=(0.0, 0.0)):
    return np.hypot(*(curve.samples - centre).T)


def test_a_degenerate_field_gets_the_ring_of_its_clearing_radius_around_the_targets():
    targets = np.array([[-1.0, 2.0], [1.0, 2.0]])  # centre (0, 2), spread 1
    ring = degenerate_ring(targets, np.zeros((0, 2)), REQUIREMENT, 401)
    assert ring.closed and _radii(ring, (0.0, 2.0)) == pytest.approx(3.0, abs=1e-6)
    near = PatternRequirement(d_min=2.0, d_max=4.0, d_obs_min=1.0)
    ring = degenerate_ring(np.zeros((1, 2)), np.array([[2.5, 0.0]]), near, 401)
    assert ring.closed and _radii(ring) == pytest.approx(3.5, abs=1e-6)


def test_past_the_band_the_ring_opens_on_its_largest_clear_arc_at_the_outer_edge():
    """Obstacle 1 m from the target: the clearing radius (5 m) is past d_max (4 m). On the
    4 m circle a point is 4 m from the obstacle where cos(angle) <= 1/8: the arc from about
    83 to 277 degrees."""
    ring = degenerate_ring(np.zeros((1, 2)), np.array([[1.0, 0.0]]), REQUIREMENT, 801)
    assert not ring.closed
    assert _radii(ring) == pytest.approx(4.0, abs=1e-6)
    assert np.all(np.hypot(*(ring.samples - [1.0, 0.0]).T) >= 4.0 - 1e-6)
    angles = np.degrees(np.arctan2(ring.samples[:, 1], ring.samples[:, 0])) % 360
    assert angles.min() == pytest.approx(np.degrees(np.arccos(1 / 8)), abs=0.6)
    assert angles.max() == pytest.approx(360 - np.degrees(np.arccos(1 / 8)), abs=0.6)


def test_the_outer_edge_of_the_band_is_d_max_past_the_targets_spread():
    """Targets 0.5 m either side of the origin (spread 0.5): an obstacle 1 m from the centre
    pushes the clearing radius past the band, whose outer edge is 4 + 0.5 m."""
    targets = np.array([[-0.5, 0.0], [0.5, 0.0]])
    ring = degenerate_ring(targets, np.array([[0.0, 1.0]]), REQUIREMENT, 801)
    assert not ring.closed and _radii(ring) == pytest.approx(4.5, abs=1e-6)


def test_with_no_clear_arc_the_full_ring_of_the_clearing_radius_is_used():
    around = 4.0 * np.column_stack(
        [np.cos(np.arange(8) * np.pi / 4), np.sin(np.arange(8) * np.pi / 4)]
    )
    ring = degenerate_ring(np.zeros((1, 2)), around, REQUIREMENT, 401)
    assert ring.closed and _radii(ring) == pytest.approx(8.0, abs=1e-6)  # 4 + 4


def test_the_longest_clear_run_wraps_round():
    clear = np.array([True, True, False, False, True, True, False, True, True])
    assert _longest_run(clear) == (7, 4)  # 7, 8, 0, 1
    assert _longest_run(np.array([False, True, True, True, False, True])) == (1, 3)
