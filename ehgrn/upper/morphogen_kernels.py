"""Compiled arithmetic of the settled GRN (Eqs. 1-5, 9-11) for one genome over a field.

Each sigmoid of Eq. 2 is ``1 / (1 + exp(-slope (x - theta)))`` (``motifs.sigmoid``). The
kernels compute the exponents ``-slope (x - theta)`` and finish the sigmoids, fusing each
step's elementwise operations in one pass, in the same order as ``motifs``; the exponential
itself stays numpy's (``np.exp`` between the kernels), so the field is bit-identical to
``morphogen_steady``'s array path. A negative regulation (Eq. 3) is the sigmoid of
``(-x, -theta)`` as in ``motifs.regulate``. Rows are genes, columns are cells, read and
written in order; a value ``e`` from numpy's exp is finished to its sigmoid as
``1 / (e + 1)``.

The kernels divide only by ``e + 1``, never zero (``e`` is an exponential, >= 0 or NaN), so
they use numpy's error model: without Python's zero-division check each loop compiles to
vector instructions, with the same correctly rounded results (docs/model.md, "Loop
overhead, ninth pass").
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True, error_model="numpy")
def regulation_arguments(protein, thresholds, signs, slope):
    """Exponents (k, C) of k single-input regulations (Eqs. 1, 3) of ``protein`` (C,):
    row j has threshold ``thresholds[j]`` and sign ``signs[j]`` (+1 activates, -1
    inhibits)."""
    out = np.empty((len(thresholds), protein.size))
    for j in range(len(thresholds)):
        sign = signs[j]
        shifted = sign * thresholds[j]
        row = out[j]
        for i in range(protein.size):
            row[i] = -((sign * protein[i] - shifted) * slope)
    return out


@numba.njit(cache=True, error_model="numpy")
def differing_cells(protein, thresholds, signs, slope, reference):
    """Indices of the cells where some regulation of ``protein`` (C,) (as in
    ``regulation_arguments``) has an exponent other than ``reference[j]``."""
    differs = np.zeros(protein.size, dtype=np.bool_)
    for j in range(len(thresholds)):
        sign = signs[j]
        shifted = sign * thresholds[j]
        for i in range(protein.size):
            if -((sign * protein[i] - shifted) * slope) != reference[j]:
                differs[i] = True
    return np.flatnonzero(differs)


@numba.njit(cache=True, error_model="numpy")
def gate_arguments(target_exponentials, obstacle_exponentials, thresholds, use_or, slope):
    """Exponents (3, C) of the gates c_1..c_3 (Eqs. 4-5) over their two internal genes,
    given as exponentials (3, C) each, each finished to its sigmoid: OR sums, AND
    multiplies."""
    genes, count = obstacle_exponentials.shape
    out = np.empty((genes, count))
    for j in range(genes):
        threshold = thresholds[j]
        from_target, from_obstacle, row = target_exponentials[j], obstacle_exponentials[j], out[j]
        if use_or[j]:
            for i in range(count):
                either = 1.0 / (from_target[i] + 1.0) + 1.0 / (from_obstacle[i] + 1.0)
                row[i] = -((either - threshold) * slope)
        else:
            for i in range(count):
                both = (1.0 / (from_target[i] + 1.0)) * (1.0 / (from_obstacle[i] + 1.0))
                row[i] = -((both - threshold) * slope)
    return out


@numba.njit(cache=True, error_model="numpy")
def feedback_arguments(gate_exponentials, thresholds, signs, slope):
    """Exponents (3, C) of M's regulation of each gene g_j (thresholds theta_{10..12}),
    from the gates' exponentials (3, C), each finished to its sigmoid first."""
    genes, cells = gate_exponentials.shape
    out = np.empty((genes, cells))
    for j in range(genes):
        sign = signs[j]
        shifted = sign * thresholds[j]
        gate, row = gate_exponentials[j], out[j]
        for i in range(cells):
            row[i] = -((sign * (1.0 / (gate[i] + 1.0)) - shifted) * slope)
    return out


@numba.njit(cache=True, error_model="numpy")
def morphogen_argument(feedback_exponentials, threshold, use_or, slope):
    """Exponent (C,) of c_4 over the three regulated genes (from their exponentials): OR
    sums, AND multiplies, first with second, then with third."""
    cells = feedback_exponentials.shape[1]
    first, second, third = feedback_exponentials
    out = np.empty(cells)
    if use_or:
        for i in range(cells):
            argument = 1.0 / (first[i] + 1.0) + 1.0 / (second[i] + 1.0) + 1.0 / (third[i] + 1.0)
            out[i] = -((argument - threshold) * slope)
    else:
        for i in range(cells):
            product = (1.0 / (first[i] + 1.0)) * (1.0 / (second[i] + 1.0))
            argument = product * (1.0 / (third[i] + 1.0))
            out[i] = -((argument - threshold) * slope)
    return out


@numba.njit(cache=True, error_model="numpy")
def finish_sigmoid(exponentials):
    """The sigmoids ``1 / (e + 1)`` of exponentials ``e`` (C,), in place; returned."""
    for i in range(exponentials.size):
        exponentials[i] = 1.0 / (exponentials[i] + 1.0)
    return exponentials
