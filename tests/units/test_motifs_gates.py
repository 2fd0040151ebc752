"""Eq. 2's sigmoid on every kind of input, and the last gene's XOR over three inputs
(``morphogen._combine_three``: "exactly one high", summed over which one), by hand."""

import numpy as np
import pytest

from ehgrn.upper.morphogen import _combine_three
from ehgrn.upper.motifs import Logic, sigmoid


def _eq2(x, theta, slope):
    return 1.0 / (1.0 + np.exp(-slope * (np.asarray(x, float) - theta)))


@pytest.mark.parametrize(("x", "theta"), [(0.0, 0.0), (1.0, 0.5), (1, 0), (np.array([0, 1, 2]), 1)])
def test_the_sigmoid_of_python_numbers_and_integer_arrays_is_eq_2(x, theta):
    assert np.allclose(sigmoid(x, theta, 6.0), _eq2(x, theta, 6.0), rtol=1e-12, atol=0)


def test_a_population_of_slopes_broadcasts_against_the_field():
    x = np.array([0.0, 0.25, 1.0])
    slopes = np.array([[2.0], [6.0]])
    result = sigmoid(x, 0.5, slopes)
    assert result.shape == (2, 3)
    assert np.allclose(result, _eq2(x[None], 0.5, slopes), rtol=1e-12, atol=0)


def test_xor_of_three_is_one_high_and_the_others_low_summed_over_which():
    first, second, third = np.array([1.0, 0.9, 0.5]), np.array([0.0, 0.8, 0.5]), np.zeros(3)
    theta, slope = 0.4, 6.0
    result = _combine_three([first, second, third], theta, np.full(3, Logic.XOR), slope)
    alone = [
        first * (1 - second) * (1 - third),
        second * (1 - first) * (1 - third),
        third * (1 - first) * (1 - second),
    ]
    expected = sum(_eq2(a, theta, slope) for a in alone)
    assert np.allclose(result, expected, rtol=1e-12, atol=0)


def test_a_field_mixing_xor_with_and_and_or_takes_each_cells_own_gate():
    inputs = [np.array([0.9, 0.9, 0.9]), np.array([0.2, 0.2, 0.2]), np.array([0.1, 0.1, 0.1])]
    logic = np.array([Logic.AND, Logic.OR, Logic.XOR])
    result = _combine_three(inputs, 0.4, logic, 6.0)
    a, b, c = (v[0] for v in inputs)
    xor = sum(
        _eq2(v, 0.4, 6.0)
        for v in (a * (1 - b) * (1 - c), b * (1 - a) * (1 - c), c * (1 - a) * (1 - b))
    )
    expected = [_eq2(a * b * c, 0.4, 6.0), _eq2(a + b + c, 0.4, 6.0), xor]
    assert np.allclose(result, expected, rtol=1e-12, atol=0)
