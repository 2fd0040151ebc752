"""The morphogen field M of the upper layer (Fig. 1), from the proteins and a genome.

Steady state by default: every gene of Eqs. 9-11 settled, ``y = steady(inputs)``. The ODE
mode integrates the same network in time, gene by gene, and agrees with the steady state
once settled (a test holds it to 1e-3).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ehgrn.upper import motifs
from ehgrn.upper.motifs import Logic

FloatArray = NDArray[np.float64]


def _expand(parameter: NDArray, field_ndim: int) -> NDArray:
    """Give a (..., k) parameter column trailing axes so that it broadcasts over the field."""
    return np.asarray(parameter).reshape(np.shape(parameter) + (1,) * field_ndim)


def _combine_three(inputs: list[FloatArray], theta: NDArray, logic: NDArray, slope: float):
    """c_4 over the three regulated genes: AND multiplies, OR sums (one sigmoid serves both),
    XOR is "exactly one high" and is computed only where a genome uses it."""
    first, second, third = inputs
    argument = np.where(logic == Logic.OR, first + second + third, first * second * third)
    result = motifs.sigmoid(argument, theta, slope)
    if np.any(logic == Logic.XOR):
        exclusive = sum(
            motifs.sigmoid(
                inputs[j] * np.prod([1.0 - inputs[k] for k in range(3) if k != j], axis=0),
                theta,
                slope,
            )
            for j in range(3)
        )
        result = np.where(logic == Logic.XOR, exclusive, result)
    return result


def gene_layer(
    target_protein: FloatArray,
    obstacle_protein: FloatArray,
    theta: NDArray,
    regulation: NDArray,
    logic: NDArray,
    slope: float,
) -> list[FloatArray]:
    """Steady states of g1, g2, g3 (Eqs. 9-11 for each gene).

    ``theta`` is (13,) for one genome or (P, 13) for a population; the result then gains a
    leading population axis in front of the field's shape.
    """
    ndim = np.ndim(target_protein)
    genes = []
    for j in range(3):
        from_target = motifs.regulate(
            target_protein,
            _expand(theta[..., 2 * j], ndim),
            _expand(regulation[..., 2 * j], ndim),
            slope,
        )
        from_obstacle = motifs.regulate(
            obstacle_protein,
            _expand(theta[..., 2 * j + 1], ndim),
            _expand(regulation[..., 2 * j + 1], ndim),
            slope,
        )
        genes.append(
            motifs.combine(
                from_target,
                from_obstacle,
                _expand(theta[..., 6 + j], ndim),
                _expand(logic[..., j], ndim),
                slope,
            )
        )
    return genes


def morphogen_steady(
    target_protein: FloatArray,
    obstacle_protein: FloatArray,
    theta: NDArray,
    regulation: NDArray,
    logic: NDArray,
    slope: float,
) -> FloatArray:
    """Settled morphogen M over the field (any shape), for one genome or a population."""
    ndim = np.ndim(target_protein)
    genes = gene_layer(target_protein, obstacle_protein, theta, regulation, logic, slope)
    regulated = [
        motifs.regulate(
            genes[j], _expand(theta[..., 9 + j], ndim), _expand(regulation[..., 6 + j], ndim), slope
        )
        for j in range(3)
    ]
    return _combine_three(
        regulated, _expand(theta[..., 12], ndim), _expand(logic[..., 3], ndim), slope
    )


def morphogen_ode(
    target_protein: FloatArray,
    obstacle_protein: FloatArray,
    theta: NDArray,
    regulation: NDArray,
    logic: NDArray,
    slope: float,
    duration: float = 30.0,
    time_step: float = 0.05,
) -> FloatArray:
    """M after integrating every gene's ODE (Eqs. 1-6, 9-11) from zero for ``duration``.

    Explicit midpoint steps of ``time_step`` (time in the GRN's own unit). Every gene,
    internal ones included, carries its own state, so the transient is the network's.
    """
    ndim = np.ndim(target_protein)
    shape = np.broadcast_shapes(np.shape(theta)[:-1] + np.shape(target_protein))
    state = np.zeros((10,) + shape)

    def derivative(y: FloatArray) -> FloatArray:
        inner = np.empty_like(y)
        for j in range(3):
            inner[2 * j] = motifs.regulate(
                target_protein,
                _expand(theta[..., 2 * j], ndim),
                _expand(regulation[..., 2 * j], ndim),
                slope,
            )
            inner[2 * j + 1] = motifs.regulate(
                obstacle_protein,
                _expand(theta[..., 2 * j + 1], ndim),
                _expand(regulation[..., 2 * j + 1], ndim),
                slope,
            )
            inner[6 + j] = motifs.combine(
                y[2 * j],
                y[2 * j + 1],
                _expand(theta[..., 6 + j], ndim),
                _expand(logic[..., j], ndim),
                slope,
            )
        regulated = [
            motifs.regulate(
                y[6 + j],
                _expand(theta[..., 9 + j], ndim),
                _expand(regulation[..., 6 + j], ndim),
                slope,
            )
            for j in range(3)
        ]
        inner[9] = _combine_three(
            regulated, _expand(theta[..., 12], ndim), _expand(logic[..., 3], ndim), slope
        )
        return motifs.rate(y, inner)

    for _ in range(int(np.ceil(duration / time_step))):
        half = state + 0.5 * time_step * derivative(state)
        state = state + time_step * derivative(half)
    return state[9]
