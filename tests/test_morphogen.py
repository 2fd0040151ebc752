import numpy as np

from ehgrn.upper.genome import decode, preset
from ehgrn.upper.morphogen import morphogen_ode, morphogen_steady
from ehgrn.upper.options import UpperLayerOptions
from ehgrn.upper.pattern import morphogen_field
from ehgrn.upper.proteins import Grid, protein_field


def _proteins():
    grid = Grid.covering(np.array([[0.0, 0.0], [5.0, 0.0]]), 6.0, 0.25)
    cells = grid.cell_centres()
    sigma = UpperLayerOptions().protein_sigma
    return protein_field(cells, [[0.0, 0.0]], sigma), protein_field(cells, [[5.0, 0.0]], sigma)


def test_settled_ode_agrees_with_steady_state():
    target_protein, obstacle_protein = _proteins()
    genome = preset("paper")
    arguments = (target_protein, obstacle_protein, genome.theta, genome.regulation, genome.logic)
    steady = morphogen_steady(*arguments, 6.0)
    settled = morphogen_ode(*arguments, 6.0, duration=30.0)
    assert np.max(np.abs(settled - steady)) < 1e-3
    early = morphogen_ode(*arguments, 6.0, duration=0.5)
    assert np.max(np.abs(early - steady)) > 1e-2


def test_population_axis_matches_one_genome_at_a_time():
    target_protein, obstacle_protein = _proteins()
    population = (
        np.random.default_rng(2).uniform(0, 1, size=(7, 26))
        * np.r_[[1, 1, 1, 1, 1, 1, 2, 2, 2, 1, 1, 1, 2], np.ones(13)]
    )
    theta, regulation, logic = decode(population)
    together = morphogen_steady(target_protein, obstacle_protein, theta, regulation, logic, 6.0)
    assert together.shape == (7, len(target_protein))
    for member in range(7):
        alone = morphogen_steady(
            target_protein, obstacle_protein, theta[member], regulation[member], logic[member], 6.0
        )
        assert np.allclose(together[member], alone)


def test_paper_band_lies_between_two_and_four_metres_around_one_target():
    options = UpperLayerOptions()
    grid, morphogen = morphogen_field(np.zeros((1, 2)), np.zeros((0, 2)), preset("paper"), options)
    candidates = grid.cell_centres()[morphogen >= options.candidate_fraction * morphogen.max()]
    distances = np.linalg.norm(candidates, axis=1)
    assert 2.0 < distances.min() < 3.0 and 3.5 < distances.max() < 4.5


def test_protein_field_peaks_at_its_sources_and_stays_in_unit_range():
    cells = np.array([[0.0, 0.0], [1.0, 0.0], [10.0, 0.0]])
    field = protein_field(cells, [[0.0, 0.0], [0.0, 0.0]], 1.4)
    assert field[0] == 1.0 and 0 < field[2] < field[1] < 1.0
    assert np.all(protein_field(cells, np.zeros((0, 2)), 1.4) == 0)


def test_the_ode_is_integrated_at_second_order():
    """Explicit midpoint steps: halving the step cuts the error about four times (an Euler
    step, or a wrong half step, only about two). Errors at t = 1 against a step of 1/160."""
    target_protein, obstacle_protein = _proteins()
    genome = preset("paper")
    arguments = (target_protein, obstacle_protein, genome.theta, genome.regulation, genome.logic)

    def after_one(step):
        return morphogen_ode(*arguments, 6.0, duration=1.0, time_step=step)

    finest = after_one(1 / 160)
    coarse, fine = (np.max(np.abs(after_one(step) - finest)) for step in (1 / 10, 1 / 20))
    assert coarse > 1e-8
    assert 3.5 < coarse / fine < 6.0
