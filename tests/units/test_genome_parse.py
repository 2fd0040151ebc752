"""A genome from its parts and from a parameter mapping (``upper/genome.py``): the arrays it
holds, and every refusal of ``genome_from_dict`` as its whole one-line message."""

import copy

import numpy as np
import pytest

from ehgrn.errors import InputError
from ehgrn.upper.genome import Genome, genome_from_dict, preset

PAPER = preset("paper").to_dict()


def test_a_genome_holds_flat_arrays_of_its_parts_types():
    paper = preset("paper")
    nested = Genome(
        [[int(v)] for v in np.round(paper.theta)],  # integers in a column
        [[float(v)] for v in paper.regulation],  # floats in a column
        [float(v) for v in paper.logic],
    )
    assert nested.theta.shape == (13,) and nested.theta.dtype == np.float64
    assert nested.regulation.shape == (9,) and nested.regulation.dtype == np.int64
    assert nested.logic.shape == (4,) and nested.logic.dtype == np.int64
    assert nested.regulation.tolist() == paper.regulation.tolist()


def _refusal(data, source=None):
    with pytest.raises(InputError) as caught:
        if source is None:
            genome_from_dict(data)
        else:
            genome_from_dict(data, source)
    return str(caught.value)


def _with(**changes):
    data = copy.deepcopy(PAPER)
    data.update(changes)
    return data


def test_a_refusal_without_a_source_names_the_parameters():
    assert _refusal(_with(theta=[0.5] * 12)) == (
        "<parameters>: theta: must be a list of 13 numbers"
    )


@pytest.mark.parametrize(
    ("value", "shown"), [(True, "True"), ("0.5", "'0.5'"), (float("nan"), "nan"), (None, "None")]
)
def test_a_theta_that_is_no_finite_number_is_named(value, shown):
    theta = list(PAPER["theta"])
    theta[4] = value
    assert _refusal(_with(theta=theta), "p.json") == (
        f"p.json: theta[4]: must be a finite number, got {shown}"
    )


def test_each_theta_may_reach_its_upper_bound_and_no_further():
    theta = list(PAPER["theta"])
    theta[6] = 2.0  # the gate thresholds (6-8, 12) reach 2, the others 1
    theta[0] = 1.0
    assert genome_from_dict(_with(theta=theta)).theta[[0, 6]].tolist() == [1.0, 2.0]
    theta[6] = 2.5
    assert _refusal(_with(theta=theta), "p.json") == "p.json: theta[6]: 2.5 is outside [0, 2]"
    theta[6], theta[0] = 1.0, -0.1
    assert _refusal(_with(theta=theta), "p.json") == "p.json: theta[0]: -0.1 is outside [0, 1]"


def test_an_unknown_preset_is_a_key_error_naming_it():
    with pytest.raises(KeyError) as caught:
        preset("nope")
    assert caught.value.args == ("nope",)
