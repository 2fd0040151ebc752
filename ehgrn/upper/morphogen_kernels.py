"""Compiled arithmetic of the settled GRN (Eqs. 1-5, 9-11) for one genome over a field.

Each sigmoid of Eq. 2 is ``0.5 (1 + tanh(0.5 slope (x - theta)))`` (``motifs.sigmoid``). The
kernels compute the tanh arguments and finish the sigmoids, fusing each step's elementwise
operations in one pass, in the same order as ``motifs``; the tanh itself stays numpy's
(``np.tanh`` between the kernels), so the field is bit-identical to ``morphogen_steady``'s
array path. A negative regulation (Eq. 3) is the sigmoid of ``(-x, -theta)`` as in
``motifs.regulate``. Rows are genes, columns are cells (C); a value ``h`` from numpy's tanh
is finished to its sigmoid as ``(h + 1) 0.5``.
"""

from __future__ import annotations

import numba
import numpy as np


@numba.njit(cache=True)
def regulation_arguments(protein, cells, thresholds, signs, slope):
    """tanh arguments (k, len(cells)) of k single-input regulations (Eqs. 1, 3) of
    ``protein`` (C,) at ``cells``: row j has threshold ``thresholds[j]`` and sign
    ``signs[j]`` (+1 activates, -1 inhibits)."""
    out = np.empty((len(thresholds), len(cells)))
    for j in range(len(thresholds)):
        sign = signs[j]
        shifted = sign * thresholds[j]
        for i in range(len(cells)):
            out[j, i] = (sign * protein[cells[i]] - shifted) * slope * 0.5
    return out


@numba.njit(cache=True)
def differing_cells(protein, thresholds, signs, slope, reference):
    """Indices of the cells where some regulation of ``protein`` (C,) (as in
    ``regulation_arguments``) has a tanh argument other than ``reference[j]``."""
    differs = np.zeros(protein.size, dtype=np.bool_)
    for j in range(len(thresholds)):
        sign = signs[j]
        shifted = sign * thresholds[j]
        for i in range(protein.size):
            if (sign * protein[i] - shifted) * slope * 0.5 != reference[j]:
                differs[i] = True
    return np.flatnonzero(differs)


@numba.njit(cache=True)
def gate_arguments(target_hyperbolic, cells, obstacle_hyperbolic, thresholds, use_or, slope):
    """tanh arguments (3, len(cells)) of the gates c_1..c_3 (Eqs. 4-5) over their two
    internal genes, given as tanh values, ``target_hyperbolic`` (3, C) read at ``cells`` and
    ``obstacle_hyperbolic`` (3, len(cells)), each finished to its sigmoid: OR sums, AND
    multiplies."""
    genes, count = obstacle_hyperbolic.shape
    out = np.empty((genes, count))
    for j in range(genes):
        threshold = thresholds[j]
        either = use_or[j]
        for i in range(count):
            from_target = (target_hyperbolic[j, cells[i]] + 1.0) * 0.5
            from_obstacle = (obstacle_hyperbolic[j, i] + 1.0) * 0.5
            argument = from_target + from_obstacle if either else from_target * from_obstacle
            out[j, i] = (argument - threshold) * slope * 0.5
    return out


@numba.njit(cache=True)
def feedback_arguments(gate_hyperbolic, thresholds, signs, slope):
    """tanh arguments (3, C) of M's regulation of each gene g_j (thresholds theta_{10..12}),
    from the gates' tanh values (3, C), each finished to its sigmoid first."""
    genes, cells = gate_hyperbolic.shape
    out = np.empty((genes, cells))
    for j in range(genes):
        sign = signs[j]
        shifted = sign * thresholds[j]
        for i in range(cells):
            gene = (gate_hyperbolic[j, i] + 1.0) * 0.5
            out[j, i] = (sign * gene - shifted) * slope * 0.5
    return out


@numba.njit(cache=True)
def morphogen_argument(feedback_hyperbolic, threshold, use_or, slope):
    """tanh argument (C,) of c_4 over the three regulated genes (from their tanh values):
    OR sums, AND multiplies, first with second, then with third."""
    cells = feedback_hyperbolic.shape[1]
    out = np.empty(cells)
    for i in range(cells):
        first = (feedback_hyperbolic[0, i] + 1.0) * 0.5
        second = (feedback_hyperbolic[1, i] + 1.0) * 0.5
        third = (feedback_hyperbolic[2, i] + 1.0) * 0.5
        argument = first + second + third if use_or else first * second * third
        out[i] = (argument - threshold) * slope * 0.5
    return out


@numba.njit(cache=True)
def finish_sigmoid(hyperbolic, cells, out):
    """Write the sigmoid ``(h + 1) 0.5`` of tanh values ``h`` (len(cells),) to ``out`` at
    ``cells``."""
    for i in range(len(cells)):
        out[cells[i]] = (hyperbolic[i] + 1.0) * 0.5
