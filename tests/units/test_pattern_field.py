"""What ``generate_patterns`` and ``morphogen_field`` return and refuse (``upper/pattern.py``):
the whole error messages, cluster labels numbered across target groups, the obstacles Eq. 7
scores against, and rings kept inside the band (d_min, d_max) = (2, 4) m of the paper."""

import numpy as np
import pytest

from ehgrn.upper.genome import preset
from ehgrn.upper.options import UpperLayerOptions
from ehgrn.upper.pattern import generate_patterns, morphogen_field
from ehgrn.upper.proteins import Grid

PAPER = preset("paper")
OPTIONS = UpperLayerOptions()


@pytest.mark.parametrize("call", [generate_patterns, morphogen_field])
def test_no_target_or_a_non_finite_position_is_refused_with_its_message(call):
    def run(targets, obstacles):
        if call is generate_patterns:
            return generate_patterns(targets, obstacles, PAPER, 10)
        return morphogen_field(targets, obstacles, PAPER, OPTIONS)

    with pytest.raises(ValueError) as none:
        run(np.zeros((0, 2)), [])
    assert str(none.value) == "the upper layer needs at least one target"
    for targets, obstacles in (([[np.nan, 0.0]], []), ([[0.0, 0.0]], [[np.inf, 1.0]])):
        with pytest.raises(ValueError) as bad:
            run(targets, obstacles)
        assert str(bad.value) == "target and obstacle positions must be finite"


def test_morphogen_field_refuses_a_target_outside_the_given_grid():
    with pytest.raises(ValueError) as caught:
        morphogen_field([[20.0, 20.0]], [], PAPER, OPTIONS, grid=Grid(0.0, 0.0, 0.1, 50, 50))
    assert str(caught.value) == "a target lies outside the given grid"


def test_morphogen_field_of_one_target_off_the_origin_peaks_in_its_band():
    target = np.array([1.0, 2.0])
    grid, morphogen = morphogen_field([target], np.zeros((0, 2)), PAPER, OPTIONS)
    cells = grid.cell_centres()
    assert morphogen.shape == (len(cells),)
    peak = np.linalg.norm(cells[np.argmax(morphogen)] - target)
    assert 2.0 < peak < 4.0


def test_cluster_labels_are_numbered_across_far_target_groups():
    targets = np.array([[0.0, 0.0], [30.0, 0.0], [60.0, 0.0]])  # three separate grids
    result = generate_patterns(targets, [], PAPER, 30)
    assert result.cluster_labels.dtype == np.int64
    assert len(result.cluster_labels) == len(result.candidate_points)
    for index, target in enumerate(targets):
        near = np.linalg.norm(result.candidate_points - target, axis=1) < 10.0
        assert near.any() and set(result.cluster_labels[near].tolist()) == {index}
    assert result.morphogen.shape == (result.grid.ny, result.grid.nx)  # the first group's


def test_fitness_is_scored_against_the_fitness_obstacles_when_given():
    plain = generate_patterns([[0.0, 0.0]], [], PAPER, 20)
    judged = generate_patterns([[0.0, 0.0]], [], PAPER, 20, fitness_obstacles=[[3.0, 0.0]])
    # the same pattern (no obstacle in the upper layer), worse for an obstacle on its ring
    assert np.array_equal(plain.slots, judged.slots)
    assert judged.fitness > plain.fitness + 0.1


def test_two_hundred_robots_fill_rings_inside_the_band_before_leaving_it():
    """A ring at 3 m holds about 47 robots 0.4 m apart; 200 need four rings. Outward rings
    stop at 4 m (d_max), so the fourth goes inward, and every slot stays within 2-4 m."""
    result = generate_patterns([[0.0, 0.0]], [], PAPER, 200)
    distances = np.linalg.norm(result.slots, axis=1)
    assert len(result.slots) == 200 and len(result.patterns[0].rings) == 4
    assert distances.min() > 2.0 and distances.max() < 4.0
