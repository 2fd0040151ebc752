"""Which obstacles reach a grid (``grid.nearby_obstacles``) and which fields are degenerate
(``candidates.degenerate``), on cases worked out by hand.

The obstacle protein is a Gaussian of width sigma (the option ``protein_sigma`` times
d_obs_min / the paper's d_obs_min); beyond ``OBSTACLE_REACH`` = 4 widths of the grid's
last cell centres it leaves the grid untouched."""

import numpy as np

from ehgrn.upper.candidates import degenerate
from ehgrn.upper.grid import OBSTACLE_REACH, SceneScale, nearby_obstacles
from ehgrn.upper.options import PatternRequirement, UpperLayerOptions
from ehgrn.upper.proteins import Grid

OPTIONS = UpperLayerOptions()


def test_obstacles_reach_a_grid_within_four_widths_of_its_outer_cell_centres():
    grid = Grid(0.0, 0.0, 0.5, 11, 11)  # cell centres from 0 to 5 m on each axis
    # twice the paper's d_obs_min: the width doubles
    requirement = PatternRequirement(d_obs_min=2 * PatternRequirement().d_obs_min)
    scale = SceneScale.of(requirement, OPTIONS)
    reach = OBSTACLE_REACH * scale.obstacle_sigma
    assert scale.obstacle_sigma == 2 * OPTIONS.protein_sigma
    obstacles = np.array(
        [
            [5.0 + reach - 0.01, 2.0],  # just inside, beyond the last column
            [5.0 + reach + 0.01, 2.0],  # just outside
            [-reach + 0.01, 5.0],  # just inside, before the first column
            [5.0 + 0.6 * reach, 5.0 + 0.6 * reach],  # 0.85 reach off the corner
            [5.0 + 0.8 * reach, 5.0 + 0.8 * reach],  # 1.13 reach off the corner
            [2.0, 3.0],  # over the grid
        ]
    )
    near = nearby_obstacles(obstacles, grid, scale)
    assert near.tolist() == [True, False, True, True, False, True]


def test_a_population_s_fields_are_judged_one_by_one():
    """Member 0: a peak over a low floor; member 1: flat at 0.8; member 2: a peak of 0. The
    cells above threshold are given, none covering more than half the grid, so that only
    the flatness and the peak decide (each against its own member's values)."""
    morphogen = np.array([[0.1, 0.9, 0.2, 0.1], [0.8, 0.8, 0.8, 0.8], [-0.2, 0.0, -0.1, 0.0]])
    above = np.array([[False, True, False, False], [True, False, False, False], [False, True] * 2])
    assert degenerate(morphogen, above).tolist() == [False, True, True]


def test_the_cells_counted_before_a_run_are_those_of_the_grid_made():
    """7 m margin at 0.1 m: a lone target needs 141 x 141 cells; two 10 m apart 241 x 141.
    The count (``cluster_cells``, used to refuse a scene) matches ``Grid.covering``."""
    from ehgrn.upper.grid import cluster_cells, cluster_grid

    scale = SceneScale.of(PatternRequirement(), OPTIONS)
    for targets, cells in (([[0.0, 0.0]], 141 * 141), ([[0.0, 0.0], [10.0, 0.0]], 241 * 141)):
        grid = cluster_grid(np.array(targets), scale)
        assert cluster_cells(np.array(targets), scale) == cells == grid.nx * grid.ny
