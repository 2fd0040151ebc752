"""The integrated GRN (``morphogen_ode``) over a population axis and a 2-D field."""

import numpy as np
import pytest

from ehgrn.upper.genome import decode, preset
from ehgrn.upper.morphogen import morphogen_ode, morphogen_steady
from ehgrn.upper.motifs import Logic
from ehgrn.upper.proteins import protein_field

SLOPE = 6.0


def _population(size, seed):
    # genes in [0, 1] (slope-free thresholds), logic genes over {0, 1, 2}
    scale = np.r_[[1, 1, 1, 1, 1, 1, 2, 2, 2, 1, 1, 1, 2], np.ones(13)]
    return decode(np.random.default_rng(seed).uniform(0, 1, size=(size, 26)) * scale)


def test_a_population_integrates_as_each_genome_alone_on_a_two_dimensional_field():
    xs, ys = np.meshgrid(np.linspace(-3, 3, 5), np.linspace(-2, 2, 4))
    cells = np.column_stack([xs.ravel(), ys.ravel()])
    target = protein_field(cells, [[0.0, 0.0]], 1.4).reshape(4, 5)
    obstacle = protein_field(cells, [[3.0, 2.0]], 1.4).reshape(4, 5)
    theta, regulation, logic = _population(3, seed=5)
    together = morphogen_ode(
        target, obstacle, theta, regulation, logic, SLOPE, duration=2.0, time_step=0.1
    )
    assert together.shape == (3, 4, 5)
    for member in range(3):
        alone = morphogen_ode(
            target,
            obstacle,
            theta[member],
            regulation[member],
            logic[member],
            SLOPE,
            duration=2.0,
            time_step=0.1,
        )
        assert alone.shape == (4, 5)
        np.testing.assert_allclose(together[member], alone, rtol=0, atol=1e-12)
    # the members differ: the population axis is not one genome broadcast
    assert np.ptp(together.reshape(3, -1).mean(axis=1)) > 1e-3


@pytest.mark.parametrize("final", [Logic.AND, Logic.OR, Logic.XOR])
def test_the_settled_ode_agrees_with_the_steady_state_for_each_final_logic(final):
    """The last gene combines the three regulated ones by AND, OR or XOR (Eqs. 4-6): with
    any of them the integrated network settles where the steady-state formula says."""
    genome = preset("paper")
    logic = genome.logic.copy()
    logic[3] = final
    cells = np.column_stack([np.linspace(-5, 5, 11), np.zeros(11)])
    target = protein_field(cells, [[0.0, 0.0]], 1.4)
    obstacle = protein_field(cells, [[4.0, 0.0]], 1.4)
    arguments = (target, obstacle, genome.theta, genome.regulation, logic, SLOPE)
    settled = morphogen_ode(*arguments, duration=30.0, time_step=0.25)
    np.testing.assert_allclose(settled, morphogen_steady(*arguments), rtol=0, atol=1e-3)
