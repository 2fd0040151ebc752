"""Compiled arithmetic of the settled GRN (Eqs. 1-5, 9-11) for one genome over a field.

Each sigmoid of Eq. 2 is ``1 / (1 + exp(-slope (x - theta)))`` (``motifs.sigmoid``). The
kernels compute the exponents ``-slope (x - theta)`` and finish the sigmoids, fusing each
step's elementwise operations in one pass, in the same order as ``motifs``; the exponential
itself stays numpy's (``np.exp`` between the kernels), so the field is bit-identical to
``morphogen_steady``'s array path. A negative regulation (Eq. 3) is the sigmoid of
``(-x, -theta)`` as in ``motifs.regulate``. Rows are genes, columns are cells (C); a value
``e`` from numpy's exp is finished to its sigmoid as ``1 / (e + 1)``.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def regulation_arguments(protein, cells, thresholds, signs, slope):
    """Exponents (k, len(cells)) of k single-input regulations (Eqs. 1, 3) of
    ``protein`` (C,) at ``cells``: row j has threshold ``thresholds[j]`` and sign
    ``signs[j]`` (+1 activates, -1 inhibits)."""
    out = np.empty((len(thresholds), len(cells)))
    for j in range(len(thresholds)):
        sign = signs[j]
        shifted = sign * thresholds[j]
        for i in range(len(cells)):
            out[j, i] = -((sign * protein[cells[i]] - shifted) * slope)
    return out


@numba.njit(cache=True)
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


@numba.njit(cache=True)
def gate_arguments(target_exponentials, cells, obstacle_exponentials, thresholds, use_or, slope):
    """Exponents (3, len(cells)) of the gates c_1..c_3 (Eqs. 4-5) over their two internal
    genes, given as exponentials, ``target_exponentials`` (3, C) read at ``cells`` and
    ``obstacle_exponentials`` (3, len(cells)), each finished to its sigmoid: OR sums, AND
    multiplies."""
    genes, count = obstacle_exponentials.shape
    out = np.empty((genes, count))
    for j in range(genes):
        threshold = thresholds[j]
        either = use_or[j]
        for i in range(count):
            from_target = 1.0 / (target_exponentials[j, cells[i]] + 1.0)
            from_obstacle = 1.0 / (obstacle_exponentials[j, i] + 1.0)
            argument = from_target + from_obstacle if either else from_target * from_obstacle
            out[j, i] = -((argument - threshold) * slope)
    return out


@numba.njit(cache=True)
def feedback_arguments(gate_exponentials, thresholds, signs, slope):
    """Exponents (3, C) of M's regulation of each gene g_j (thresholds theta_{10..12}),
    from the gates' exponentials (3, C), each finished to its sigmoid first."""
    genes, cells = gate_exponentials.shape
    out = np.empty((genes, cells))
    for j in range(genes):
        sign = signs[j]
        shifted = sign * thresholds[j]
        for i in range(cells):
            gene = 1.0 / (gate_exponentials[j, i] + 1.0)
            out[j, i] = -((sign * gene - shifted) * slope)
    return out


@numba.njit(cache=True)
def morphogen_argument(feedback_exponentials, threshold, use_or, slope):
    """Exponent (C,) of c_4 over the three regulated genes (from their exponentials): OR
    sums, AND multiplies, first with second, then with third."""
    cells = feedback_exponentials.shape[1]
    out = np.empty(cells)
    for i in range(cells):
        first = 1.0 / (feedback_exponentials[0, i] + 1.0)
        second = 1.0 / (feedback_exponentials[1, i] + 1.0)
        third = 1.0 / (feedback_exponentials[2, i] + 1.0)
        argument = first + second + third if use_or else first * second * third
        out[i] = -((argument - threshold) * slope)
    return out


@numba.njit(cache=True)
def finish_sigmoid(exponentials, cells, out):
    """Write the sigmoid ``1 / (e + 1)`` of exponentials ``e`` (len(cells),) to ``out`` at
    ``cells``."""
    for i in range(len(cells)):
        out[cells[i]] = 1.0 / (exponentials[i] + 1.0)
