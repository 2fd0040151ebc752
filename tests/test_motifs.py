import numpy as np
import pytest

from ehgrn.upper import motifs
from ehgrn.upper.motifs import Logic

LOW, HIGH, THETA, SLOPE = 0.0, 1.0, 0.5, 20.0


def test_sigmoid_is_eq2_and_safe_for_extremes():
    x = np.array([-1e6, 0.3, 1e6])
    expected_middle = 1 / (1 + np.exp(-SLOPE * (0.3 - THETA)))
    result = motifs.sigmoid(x, THETA, SLOPE)
    assert result[0] == pytest.approx(0.0) and result[2] == pytest.approx(1.0)
    assert result[1] == pytest.approx(expected_middle)


def test_positive_activates_and_negative_inhibits():
    assert motifs.positive(HIGH, THETA, SLOPE) > 0.99 > 0.01 > motifs.positive(LOW, THETA, SLOPE)
    assert motifs.negative(HIGH, THETA, SLOPE) < 0.01 < 0.99 < motifs.negative(LOW, THETA, SLOPE)
    regulated = motifs.regulate(np.array([HIGH, HIGH]), THETA, np.array([0, 1]), SLOPE)
    assert regulated[0] > 0.99 and regulated[1] < 0.01


@pytest.mark.parametrize(
    ("logic", "truth"),
    [
        (Logic.AND, {(0, 0): 0, (0, 1): 0, (1, 0): 0, (1, 1): 1}),
        (Logic.OR, {(0, 0): 0, (0, 1): 1, (1, 0): 1, (1, 1): 1}),
        (Logic.XOR, {(0, 0): 0, (0, 1): 1, (1, 0): 1, (1, 1): 0}),
    ],
)
def test_two_input_truth_tables(logic, truth):
    theta = 0.5
    for (a, b), expected in truth.items():
        value = float(motifs.combine(float(a), float(b), theta, logic, SLOPE))
        assert (value > 0.9) == bool(expected), (logic.name, a, b, value)
        assert (value < 0.1) == (not expected), (logic.name, a, b, value)


def test_gates_broadcast_over_any_shape():
    g1 = np.random.default_rng(0).random((3, 4, 5))
    result = motifs.combine(g1, 1 - g1, 0.5, np.array(Logic.OR), 6.0)
    assert result.shape == (3, 4, 5)


def test_rate_vanishes_at_steady_state():
    steady = motifs.or_gate(0.2, 0.7, 0.4, 6.0)
    assert motifs.rate(steady, steady) == 0.0
    assert motifs.rate(0.0, steady) > 0
