"""Candidate cells and protein fields (``upper/candidates.py``, ``upper/proteins.py``)."""

import numpy as np
import pytest

from ehgrn.upper.candidates import above_threshold, candidate_mask, degenerate
from ehgrn.upper.proteins import Grid, protein_field, protein_on_grid


def test_candidates_reach_the_fraction_of_the_maximum_per_field():
    fields = np.array([[0.0, 0.5, 0.7, 1.0, 0.1, 0.0], [0.0, 0.2, 0.4, 0.0, 0.1, 0.0]])
    above = above_threshold(fields, 0.7)
    assert above.tolist() == [
        [False, False, True, True, False, False],  # >= 0.7 of 1.0, the bound included
        [False, False, True, False, False, False],  # 0.7 of 0.4 = 0.28
    ]
    assert candidate_mask(fields, 0.7).tolist() == above.tolist()
    assert candidate_mask(fields[0], 0.7).tolist() == above[0].tolist()


def test_flat_non_positive_or_covering_fields_have_no_candidate():
    flat = np.full(6, 0.3)
    negative = np.array([-1.0, -0.5, -0.2, -0.9, -1.0, -1.0])
    covering = np.array([1.0, 0.9, 0.95, 0.99, 0.0, 0.0])  # 4 of 6 cells above 0.7
    half = np.array([1.0, 0.9, 0.95, 0.0, 0.0, 0.0])  # exactly half: still a band
    fields = np.stack([flat, negative, covering, half])
    above = above_threshold(fields, 0.7)
    assert degenerate(fields, above).tolist() == [True, True, True, False]
    assert not candidate_mask(fields, 0.7)[:3].any()
    assert candidate_mask(fields, 0.7)[3].sum() == 3
    # a nearly flat field is flat below a range of 1e-9
    assert not degenerate(np.array([0.5, 0.5 + 2e-9, 0.5]), np.array([False, True, False]))
    assert degenerate(np.array([0.5, 0.5 + 5e-10, 0.5]), np.array([False, True, False]))


def test_a_grid_covers_its_points_with_the_margin_on_every_side():
    grid = Grid.covering(np.array([[1.0, 2.0], [3.0, 2.5]]), 0.5, 0.25)
    assert (grid.x0, grid.y0, grid.resolution) == (0.5, 1.5, 0.25)
    assert (grid.nx, grid.ny) == (13, 7)  # 3 m and 1.5 m, in quarter metres, plus one
    assert grid.shape == (7, 13)
    centres = grid.cell_centres()
    assert centres.shape == (91, 2)
    assert centres[0].tolist() == [0.5, 1.5] and centres[1].tolist() == [0.75, 1.5]
    assert centres[13].tolist() == [0.5, 1.75] and centres[-1].tolist() == [3.5, 3.0]
    inside = grid.contains(np.array([[0.5, 1.5], [3.5, 3.0], [3.6, 2.0], [1.0, 1.4]]))
    assert inside.tolist() == [True, True, False, False]


def test_proteins_are_gaussians_combined_by_a_probabilistic_or():
    cells = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    sigma = 0.5
    one = protein_field(cells, np.array([[0.0, 0.0]]), sigma)
    assert one == pytest.approx([1.0, np.exp(-2.0), np.exp(-8.0)])
    two = protein_field(cells, np.array([[0.0, 0.0], [2.0, 0.0]]), sigma)
    middle = 1.0 - (1.0 - np.exp(-2.0)) ** 2
    assert two == pytest.approx([1.0, middle, 1.0])
    assert protein_field(cells, np.zeros((0, 2)), sigma).tolist() == [0.0, 0.0, 0.0]


def test_the_separable_grid_field_is_the_per_cell_field():
    grid = Grid(x0=-1.0, y0=0.5, resolution=0.3, nx=9, ny=5)
    sources = np.array([[0.2, 0.8], [1.0, 1.4]])
    on_grid = protein_on_grid(grid, sources, 0.4)
    assert on_grid == pytest.approx(protein_field(grid.cell_centres(), sources, 0.4))
    assert on_grid.reshape(grid.shape)[1, 4] == pytest.approx(
        protein_field(np.array([[0.2, 0.8]]), sources, 0.4)[0]
    )
