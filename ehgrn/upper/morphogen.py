"""The morphogen field M of the upper layer (Fig. 1), from the proteins and a genome.

Steady state by default: every gene of Eqs. 9-11 settled, ``y = steady(inputs)``. The ODE
mode integrates the same network in time, gene by gene, and agrees with the steady state
once settled (a test holds it to 1e-3). ``morphogen_settled`` is the steady state of one
genome with AND/OR gates over a flat field, computed by ``morphogen_kernels`` with the
target protein's share of the work (``TargetTerms``) kept between fields.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ehgrn.upper import morphogen_kernels as kernels
from ehgrn.upper import motifs
from ehgrn.upper.motifs import Logic, exp_in_place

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


class TargetTerms:
    """What the settled field of one genome (AND/OR gates) takes from the target protein p1
    (C,) alone: the exponentials (``morphogen_kernels``) of the regulations of g1..g3's
    internal genes by p1, and, once asked for a second time, the field where no obstacle
    protein reaches (M with p2 = 0 in every cell). A field then computes only the cells
    whose obstacle regulations' exponents differ from those at p2 = 0 and takes the rest
    from that field: the same operations on the same values give the same bits."""

    def __init__(
        self,
        target_protein: FloatArray,
        theta: NDArray,
        regulation: NDArray,
        logic: NDArray,
        slope: float,
    ) -> None:
        logic = np.asarray(logic)
        if np.any(logic == Logic.XOR):
            raise ValueError("TargetTerms serves AND/OR gates only")
        theta = np.asarray(theta, dtype=float)
        sign = 1.0 - 2.0 * np.asarray(regulation)
        self.slope = float(slope)
        self.obstacle = (np.ascontiguousarray(theta[1:6:2]), np.ascontiguousarray(sign[1:6:2]))
        self.gates = (np.ascontiguousarray(theta[6:9]), logic[:3] == Logic.OR)
        self.feedback = (np.ascontiguousarray(theta[9:12]), np.ascontiguousarray(sign[6:9]))
        self.morphogen = (float(theta[12]), bool(logic[3] == Logic.OR))
        target_protein = np.asarray(target_protein, dtype=float)
        self.cells = target_protein.size
        self.target_exponentials = exp_in_place(
            kernels.regulation_arguments(
                target_protein.ravel(),
                np.ascontiguousarray(theta[0:6:2]),
                np.ascontiguousarray(sign[0:6:2]),
                self.slope,
            )
        )
        self.free_arguments = self.obstacle_arguments(np.zeros(1))[:, 0].copy()
        self.uses = 0
        self._free_field: FloatArray | None = None

    def obstacle_arguments(self, obstacle_protein: FloatArray) -> FloatArray:
        """Exponents (3, n) of the internal genes' regulations by p2 (n,) at n cells."""
        return kernels.regulation_arguments(obstacle_protein, *self.obstacle, self.slope)

    def free_field(self) -> FloatArray | None:
        """M with no obstacle protein, (C,) read-only; None on the first use (a one-off
        field would pay for it and not use it)."""
        self.uses += 1
        if self._free_field is None and self.uses > 1:
            free = np.repeat(exp_in_place(self.free_arguments.copy())[:, None], self.cells, axis=1)
            self._free_field = self.settle(free)
            self._free_field.flags.writeable = False
        return self._free_field

    def settle(self, obstacle_exponentials: FloatArray, cells: NDArray | None = None) -> FloatArray:
        """M (n,) at ``cells`` (n of them; None: every cell, in order) from the
        exponentials (3, n) of the obstacle's internal genes there (Eqs. 4-5, 9-11)."""
        # take: C order, as the every-cell array is (one compiled kernel, not one per layout)
        target = (
            self.target_exponentials
            if cells is None
            else self.target_exponentials.take(cells, axis=1)
        )
        gates = kernels.gate_arguments(target, obstacle_exponentials, *self.gates, self.slope)
        feedback = kernels.feedback_arguments(exp_in_place(gates), *self.feedback, self.slope)
        morphogen = kernels.morphogen_argument(exp_in_place(feedback), *self.morphogen, self.slope)
        return kernels.finish_sigmoid(exp_in_place(morphogen))


#: From this share of differing cells on, a field is computed over every cell in order
#: instead of patched into a copy of the obstacle-free field: the same bits (an unchanged
#: cell's exponents are the free field's), without the gathers and scatters.
PATCH_BELOW = 0.5


def morphogen_settled(obstacle_protein: FloatArray, terms: TargetTerms) -> FloatArray:
    """``morphogen_steady`` of the genome and target protein of ``terms`` and the obstacle
    protein p2 (C,): the same field, bit for bit."""
    obstacle_protein = np.ascontiguousarray(obstacle_protein, dtype=float).ravel()
    free = terms.free_field()
    if free is not None:
        cells = kernels.differing_cells(
            obstacle_protein, *terms.obstacle, terms.slope, terms.free_arguments
        )
        if len(cells) < PATCH_BELOW * terms.cells:
            morphogen = free.copy()
            if len(cells):
                arguments = terms.obstacle_arguments(obstacle_protein[cells])
                morphogen[cells] = terms.settle(exp_in_place(arguments), cells)
            return morphogen
    return terms.settle(exp_in_place(terms.obstacle_arguments(obstacle_protein)))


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
