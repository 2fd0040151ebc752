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


def test_gates_broadcast_a_population_of_logics_and_thresholds_over_a_field():
    """A (3, 1) column of logics (AND, OR, XOR) and thresholds against a (4,) field: each row
    is that gate, element by element, as Eqs. 4-6 give it."""
    g1 = np.array([0.0, 0.3, 0.8, 1.0])
    g2 = np.array([1.0, 0.6, 0.1, 1.0])
    logic = np.array([[Logic.AND], [Logic.OR], [Logic.XOR]])
    theta = np.array([[0.2], [0.9], [0.5]])
    result = motifs.combine(g1, g2, theta, logic, SLOPE)
    assert result.shape == (3, 4)

    def sig(x, t):
        return 1 / (1 + np.exp(-SLOPE * (x - t)))

    assert result[0] == pytest.approx(sig(g1 * g2, 0.2))
    assert result[1] == pytest.approx(sig(g1 + g2, 0.9))
    assert result[2] == pytest.approx(sig(g1 * (1 - g2), 0.5) + sig((1 - g1) * g2, 0.5))
    assert motifs.and_gate(g1, g2, 0.2, SLOPE) == pytest.approx(result[0])
    assert motifs.or_gate(g1, g2, 0.9, SLOPE) == pytest.approx(result[1])
    assert motifs.xor_gate(g1, g2, 0.5, SLOPE) == pytest.approx(result[2])


def test_regulation_broadcasts_a_column_of_types_against_a_field():
    x = np.array([0.1, 0.5, 0.9])
    both = motifs.regulate(x, np.array([[0.3], [0.3]]), np.array([[0], [1]]), SLOPE)
    assert both[0] == pytest.approx(1 / (1 + np.exp(-SLOPE * (x - 0.3))))
    assert both[1] == pytest.approx(1 - both[0])


def test_rate_is_steady_state_minus_value():
    """dy/dt = -y + steady (Eqs. 1, 3-6): 0.9 - 0.25 = 0.65 on the way up, -0.5 above it,
    and zero once settled."""
    assert motifs.rate(0.25, 0.9) == pytest.approx(0.65)
    assert motifs.rate(np.array([1.4, 0.9]), 0.9) == pytest.approx([-0.5, 0.0])
