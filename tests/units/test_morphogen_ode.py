"""The integrated GRN (``morphogen_ode``) over a population axis and a 2-D field."""

import numpy as np

from ehgrn.upper.genome import decode
from ehgrn.upper.morphogen import morphogen_ode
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
