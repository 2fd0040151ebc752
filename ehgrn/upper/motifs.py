"""Network motifs of the paper's Section II.C (Eqs. 1-6), vectorised over arrays of any shape.

Each motif is given twice: as its steady state (the value the gene settles to, what the
upper layer uses by default) and as the right-hand side of its ODE ``dy/dt = -y + steady``.
"""

from __future__ import annotations

from enum import IntEnum

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.floating]


class Regulation(IntEnum):
    """Single-input regulation t_i: 0 activates (Eq. 1), 1 inhibits (Eq. 3)."""

    POSITIVE = 0
    NEGATIVE = 1


class Logic(IntEnum):
    """Two-input regulation c_i: AND (Eq. 4), OR (Eq. 5) or XOR (Eq. 6)."""

    AND = 0
    OR = 1
    XOR = 2


def exp_in_place(exponents: FloatArray) -> FloatArray:
    """``exp`` of the float array ``exponents`` in place, returned (inf beyond the float
    range, without a warning: a sigmoid of 0)."""
    with np.errstate(over="ignore"):
        return np.exp(exponents, out=exponents)


def sigmoid(x: ArrayLike, theta: ArrayLike, slope: float) -> FloatArray:
    """Eq. 2: ``1 / (1 + exp(-slope (x - theta)))``, numerically safe for any input (an
    exponential beyond the float range is inf, and the sigmoid 0).

    Computed in one buffer: the difference times ``slope``, negated, its exponential, plus
    one, inverted (the operations of ``morphogen_kernels`` in the same order). Not as
    ``0.5 (1 + tanh(slope (x - theta) / 2))``: numpy's exp is far cheaper than its tanh
    (docs/model.md, "Loop overhead, fifth pass")."""
    argument = np.asarray(x) - np.asarray(theta)
    with np.errstate(over="ignore"):
        if not isinstance(argument, np.ndarray) or argument.dtype != np.float64 or np.ndim(slope):
            return 1.0 / (np.exp(-(argument * slope)) + 1.0)
        argument *= slope
    np.negative(argument, out=argument)
    exp_in_place(argument)
    argument += 1.0
    np.divide(1.0, argument, out=argument)
    return argument


def positive(x: ArrayLike, theta: ArrayLike, slope: float) -> FloatArray:
    """Steady state of the positive regulation, Eq. 1."""
    return sigmoid(x, theta, slope)


def negative(x: ArrayLike, theta: ArrayLike, slope: float) -> FloatArray:
    """Steady state of the negative regulation, Eq. 3."""
    return 1.0 - sigmoid(x, theta, slope)


def regulate(x: ArrayLike, theta: ArrayLike, regulation: ArrayLike, slope: float) -> FloatArray:
    """Steady state of a positive or negative regulation chosen by ``regulation`` (0 or 1).

    ``1 - sig(x, theta) = sig(-x, -theta)``, so one sigmoid serves both. ``regulation``
    broadcasts against ``x``, so a population of genomes is one call.
    """
    sign = 1.0 - 2.0 * np.asarray(regulation)
    return sigmoid(sign * np.asarray(x), sign * np.asarray(theta), slope)


def and_gate(g1: ArrayLike, g2: ArrayLike, theta: ArrayLike, slope: float) -> FloatArray:
    """Steady state of the AND regulation, Eq. 4."""
    return sigmoid(np.asarray(g1) * np.asarray(g2), theta, slope)


def or_gate(g1: ArrayLike, g2: ArrayLike, theta: ArrayLike, slope: float) -> FloatArray:
    """Steady state of the OR regulation, Eq. 5."""
    return sigmoid(np.asarray(g1) + np.asarray(g2), theta, slope)


def xor_gate(g1: ArrayLike, g2: ArrayLike, theta: ArrayLike, slope: float) -> FloatArray:
    """Steady state of the XOR regulation, Eq. 6."""
    g1, g2 = np.asarray(g1), np.asarray(g2)
    return sigmoid(g1 * (1.0 - g2), theta, slope) + sigmoid((1.0 - g1) * g2, theta, slope)


def combine(
    g1: ArrayLike, g2: ArrayLike, theta: ArrayLike, logic: ArrayLike, slope: float
) -> FloatArray:
    """Steady state of the two-input regulation chosen by ``logic`` (a ``Logic`` value or array).

    AND and OR differ only in the sigmoid's argument (product or sum), so one sigmoid serves
    both; XOR is computed only where a genome uses it.
    """
    g1, g2, logic = np.asarray(g1), np.asarray(g2), np.asarray(logic)
    argument = np.where(logic == Logic.OR, g1 + g2, g1 * g2)
    result = sigmoid(argument, theta, slope)
    if np.any(logic == Logic.XOR):
        result = np.where(logic == Logic.XOR, xor_gate(g1, g2, theta, slope), result)
    return result


def rate(y: ArrayLike, steady_state: ArrayLike) -> FloatArray:
    """Right-hand side shared by Eqs. 1 and 3-6: ``dy/dt = -y + steady_state``."""
    return np.asarray(steady_state) - np.asarray(y)
