"""The grid-size refusal of ``upper/grid.py`` (``check_grid``) at its edges."""

import numpy as np
import pytest

from ehgrn.errors import InputError
from ehgrn.upper.grid import MAX_CELLS, check_grid
from ehgrn.upper.options import PatternRequirement


def test_a_refusal_without_a_source_names_the_scene():
    lattice = np.array([[10.0 * i, 10.0 * j] for i in range(16) for j in range(16)])
    with pytest.raises(InputError) as refused:
        check_grid(lattice[None], PatternRequirement())
    assert str(refused.value).startswith("<scene>: targets: the upper layer would need ")
    assert refused.value.source == "<scene>"


def test_a_lone_target_needs_fewer_cells_than_the_limit_and_time_takes_the_largest():
    one = check_grid(np.zeros((1, 1, 2)), PatternRequirement())
    assert 1 < one < MAX_CELLS
    # a layout over time is the largest of its sampled times
    over_time = np.array([[[0.0, 0.0], [60.0, 0.0]], [[0.0, 0.0], [4.0, 0.0]]])
    assert check_grid(over_time, PatternRequirement()) > one
