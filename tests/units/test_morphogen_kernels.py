"""The compiled settled field (``morphogen_kernels``, ``TargetTerms``, ``morphogen_settled``)
against the array code it replaced (``motifs``, ``morphogen_steady``), bit for bit."""

from collections import OrderedDict

import numpy as np
import pytest

from ehgrn.upper import morphogen, motifs, pattern
from ehgrn.upper import morphogen_kernels as kernels
from ehgrn.upper.genome import Genome, preset
from ehgrn.upper.morphogen import TargetTerms, morphogen_settled, morphogen_steady
from ehgrn.upper.motifs import Logic
from ehgrn.upper.options import UpperLayerOptions
from ehgrn.upper.pattern import morphogen_field
from ehgrn.upper.proteins import Grid, protein_on_grid


def _same(new, old):
    """Equal bit for bit, NaN where the other is NaN (a NaN's sign bit after a negation and
    an exponential is the implementation's choice: IEEE 754 leaves it open)."""
    new, old = np.asarray(new), np.asarray(old)
    if new.shape != old.shape or not np.array_equal(np.isnan(new), np.isnan(old)):
        return False
    numbers = ~np.isnan(new)
    return np.array_equal(new[numbers].view(np.int64), old[numbers].view(np.int64))


def _protein(rng, cells):
    """Concentrations in [0, 1] with exact zeros, subnormal and tiny values, ones and ties
    with the thresholds of the genome drawn beside it."""
    protein = rng.uniform(0.0, 1.0, cells)
    kind = rng.integers(0, 6, cells)
    protein[kind == 0] = 0.0
    protein[kind == 1] = 5e-324
    protein[kind == 2] = 1e-17
    protein[kind == 3] = 1.0
    return protein


def _genome(rng):
    theta = rng.uniform(0.0, 1.0, 13) * np.r_[[1, 1, 1, 1, 1, 1, 2, 2, 2, 1, 1, 1, 2]]
    return theta, rng.integers(0, 2, 9), rng.integers(0, 2, 4)


SLOPES = (6.0, 0.3, 40.0)


@pytest.mark.parametrize("seed", range(6))
def test_the_regulation_arguments_are_those_motifs_regulate_takes_the_exp_of(seed):
    rng = np.random.default_rng(seed)
    protein = _protein(rng, 500)
    protein[:3] = np.nan
    thresholds = rng.uniform(0.0, 1.0, 3)
    protein[3:6] = thresholds  # ties: the argument is zero
    regulation = rng.integers(0, 2, 3)
    slope = SLOPES[seed % 3]
    cells = rng.permutation(len(protein))[:300]
    arguments = kernels.regulation_arguments(
        protein[cells], thresholds, 1.0 - 2.0 * regulation, slope
    )
    exponentials = np.exp(arguments)
    for j in range(3):
        old = motifs.regulate(protein[cells], thresholds[j : j + 1], regulation[j : j + 1], slope)
        assert _same(1.0 / (exponentials[j] + 1.0), old)


def test_the_kernels_take_empty_fields():
    signs, thresholds = np.ones(3), np.full(3, 0.5)
    assert kernels.regulation_arguments(np.zeros(0), thresholds, signs, 6.0).shape == (3, 0)
    assert len(kernels.differing_cells(np.zeros(0), thresholds, signs, 6.0, np.zeros(3))) == 0
    gates = kernels.gate_arguments(
        np.zeros((3, 0)), np.zeros((3, 0)), thresholds, np.ones(3, dtype=bool), 6.0
    )
    assert gates.shape == (3, 0)
    assert kernels.morphogen_argument(np.zeros((3, 0)), 0.5, True, 6.0).shape == (0,)
    assert kernels.finish_sigmoid(np.zeros(0)).shape == (0,)


@pytest.mark.parametrize("seed", range(6))
def test_the_differing_cells_are_those_whose_arguments_differ_from_the_reference(seed):
    rng = np.random.default_rng(seed)
    protein = _protein(rng, 400)
    protein[:2] = np.nan
    thresholds, signs = rng.uniform(0.0, 1.0, 3), 1.0 - 2.0 * rng.integers(0, 2, 3)
    slope = SLOPES[seed % 3]
    arguments = kernels.regulation_arguments(protein, thresholds, signs, slope)
    reference = kernels.regulation_arguments(np.zeros(1), thresholds, signs, slope)
    expected = np.flatnonzero(np.any(arguments != reference, axis=0))
    found = kernels.differing_cells(protein, thresholds, signs, slope, reference[:, 0])
    assert np.array_equal(found, expected)
    assert 0 < len(found) < len(protein)  # zeros and values too small to move an argument


@pytest.mark.parametrize("seed", range(6))
def test_the_gate_feedback_and_morphogen_steps_are_the_motifs(seed):
    rng = np.random.default_rng(seed)
    slope = SLOPES[seed % 3]
    count = 300
    target = np.exp(rng.normal(0.0, 2.0, (3, count + 50)))
    target[0, :2] = np.nan
    cells = rng.permutation(count + 50)[:count]
    obstacle = np.exp(rng.normal(0.0, 2.0, (3, count)))
    thresholds, logic = rng.uniform(0.0, 2.0, 3), rng.integers(0, 2, 3)
    gates = np.exp(
        kernels.gate_arguments(target[:, cells], obstacle, thresholds, logic == Logic.OR, slope)
    )
    for j in range(3):
        old = motifs.combine(
            1.0 / (target[j, cells] + 1.0),
            1.0 / (obstacle[j] + 1.0),
            thresholds[j : j + 1],
            logic[j : j + 1],
            slope,
        )
        assert _same(1.0 / (gates[j] + 1.0), old)
    feedback_thresholds, feedback_regulation = rng.uniform(0.0, 1.0, 3), rng.integers(0, 2, 3)
    feedback = np.exp(
        kernels.feedback_arguments(
            gates, feedback_thresholds, 1.0 - 2.0 * feedback_regulation, slope
        )
    )
    regulated = [
        motifs.regulate(
            1.0 / (gates[j] + 1.0),
            feedback_thresholds[j : j + 1],
            feedback_regulation[j : j + 1],
            slope,
        )
        for j in range(3)
    ]
    for j in range(3):
        assert _same(1.0 / (feedback[j] + 1.0), regulated[j])
    for use_or in (False, True):
        argument = kernels.morphogen_argument(feedback, 1.2, use_or, slope)
        exponentials = np.exp(argument)
        finished = kernels.finish_sigmoid(exponentials)
        assert finished is exponentials  # in place
        combined = sum(regulated[1:], regulated[0]) if use_or else np.prod(regulated, axis=0)
        assert _same(finished, motifs.sigmoid(combined, 1.2, slope))


@pytest.mark.parametrize("seed", range(8))
def test_the_settled_field_is_morphogen_steady_on_every_use_of_its_target_terms(seed):
    rng = np.random.default_rng(seed)
    slope = SLOPES[seed % 3]
    cells = int(rng.integers(1, 2000))
    target = _protein(rng, cells)
    target[rng.integers(0, cells)] = np.nan
    theta, regulation, logic = _genome(rng)
    logic[rng.integers(0, 4)] = Logic.OR
    terms = TargetTerms(target, theta, regulation, logic, slope)
    for use in range(4):  # the first without the obstacle-free field, then with it
        obstacle = _protein(rng, cells) * (rng.uniform(size=cells) < 0.6)
        if use == 2:
            obstacle[:] = 0.0
        if use == 3:
            obstacle[rng.integers(0, cells)] = np.nan
        old = morphogen_steady(target, obstacle, theta, regulation, logic, slope)
        assert _same(morphogen_settled(obstacle, terms), old)
    assert terms.uses == 4
    assert not terms.free_field().flags.writeable


@pytest.mark.parametrize("patch_below", (0.0, 1.01))
@pytest.mark.parametrize("reach", (0.1, 0.9))
def test_a_patched_field_and_a_whole_one_are_the_same_bits(monkeypatch, patch_below, reach):
    """``PATCH_BELOW`` 0: every field computed whole; 1.01: every one patched into the
    obstacle-free field, whatever share of the cells the obstacle reaches."""
    monkeypatch.setattr(morphogen, "PATCH_BELOW", patch_below)
    rng = np.random.default_rng(int(10 * reach))
    cells = 1500
    target = _protein(rng, cells)
    theta, regulation, logic = _genome(rng)
    terms = TargetTerms(target, theta, regulation, logic, 6.0)
    for _ in range(3):
        obstacle = rng.uniform(0.0, 1.0, cells) * (rng.uniform(size=cells) < reach)
        old = morphogen_steady(target, obstacle, theta, regulation, logic, 6.0)
        assert _same(morphogen_settled(obstacle, terms), old)


def test_an_empty_field_settles_to_an_empty_field():
    rng = np.random.default_rng(0)
    terms = TargetTerms(np.zeros(0), *_genome(rng), 6.0)
    for _ in range(2):
        assert morphogen_settled(np.zeros(0), terms).shape == (0,)


def test_target_terms_refuse_an_xor_gate():
    theta, regulation, logic = _genome(np.random.default_rng(1))
    logic[2] = Logic.XOR
    with pytest.raises(ValueError, match="AND/OR"):
        TargetTerms(np.zeros(4), theta, regulation, logic, 6.0)


@pytest.mark.parametrize("xor", (False, True))
def test_the_morphogen_field_of_a_grid_is_morphogen_steadys_while_an_obstacle_passes(xor):
    genome = preset("default")
    if xor:
        genome = Genome(genome.theta, genome.regulation, np.array([0, 2, 1, 1]))
    options = UpperLayerOptions(resolution=0.25)
    targets = np.array([[-1.5, 0.0], [1.5, 0.0]])
    for step in range(4):
        obstacles = np.array([[9.0 - 3.0 * step, 6.0 - step]])
        grid, morphogen = morphogen_field(targets, obstacles, genome, options)
        assert isinstance(grid, Grid)
        old = morphogen_steady(
            protein_on_grid(grid, targets, 1.4),
            protein_on_grid(grid, obstacles, 1.4),
            genome.theta,
            genome.regulation,
            genome.logic,
            options.slope,
        )
        assert _same(morphogen, old)


def test_the_kept_target_terms_hold_at_most_their_cells_and_the_newest_always(monkeypatch):
    monkeypatch.setattr(pattern, "_TARGET_TERMS", OrderedDict())
    monkeypatch.setattr(pattern, "TARGET_TERMS_CELLS", 3000)
    genome, options = preset("default"), UpperLayerOptions(resolution=0.25)
    for step in range(5):
        targets = np.array([[0.1 * step, 0.0]])
        grid, morphogen = morphogen_field(targets, np.zeros((0, 2)), genome, options)
        assert grid.nx * grid.ny == 3249  # beyond the budget alone: only the newest is kept
        assert len(pattern._TARGET_TERMS) == 1
        old = morphogen_steady(
            protein_on_grid(grid, targets, 1.4),
            np.zeros(grid.nx * grid.ny),
            genome.theta,
            genome.regulation,
            genome.logic,
            options.slope,
        )
        assert _same(morphogen, old)
    monkeypatch.setattr(pattern, "TARGET_TERMS_CELLS", 7000)
    for step in range(3):
        morphogen_field(np.array([[0.1 * step, 0.0]]), np.zeros((0, 2)), genome, options)
    assert len(pattern._TARGET_TERMS) == 2
