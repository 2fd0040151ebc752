"""The last claim round, remembered: a round is a pure function of what the robots know, so
a round on exactly the inputs of the one before (a converged swarm at rest: the same
positions, the same claims heard) gives that round's result again without recomputing it.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import NDArray

from ehgrn.lower.claims import ClaimRound, NeighbourClaims, SlotBook, claim_round


def _same_bits(first: object, second: object) -> bool:
    """Whether two inputs are the same: arrays bit for bit (NaN equal to the same NaN, -0.0
    unequal to 0.0), anything else by ``==``; a slot book by identity (the controller keeps
    one until its patterns change)."""
    if isinstance(first, np.ndarray) or isinstance(second, np.ndarray):
        if not (isinstance(first, np.ndarray) and isinstance(second, np.ndarray)):
            return False
        if first.shape != second.shape or first.dtype != second.dtype:
            return False
        return first.tobytes() == second.tobytes()
    if isinstance(first, SlotBook) or isinstance(second, SlotBook):
        return first is second
    return first == second


def _copied(value: object) -> object:
    """An array's copy, anything else itself."""
    return value.copy() if isinstance(value, np.ndarray) else value


@dataclass
class ClaimMemo:
    """``claim_round`` that remembers its last inputs (copied) and result."""

    inputs: tuple[object, ...] = ()
    result: ClaimRound | None = None
    recalled: int = 0  # rounds answered from memory

    def claim_round(
        self,
        positions: NDArray,
        robots: NDArray[np.int64],
        groups: NDArray[np.int64],
        current: NDArray[np.int64],
        book: SlotBook,
        heard: NeighbourClaims,
        previous: NDArray[np.int64],
        steady: NDArray[np.bool_],
        verify: float,
    ) -> ClaimRound:
        """``claims.claim_round`` with its default options; its result's arrays are the
        caller's to keep (fresh copies)."""
        heard_fields = tuple(getattr(heard, field.name) for field in fields(heard))
        inputs = (positions, robots, groups, current, book, previous, steady, verify)
        inputs += heard_fields
        if self.result is not None and all(
            _same_bits(a, b) for a, b in zip(inputs, self.inputs, strict=True)
        ):
            self.recalled += 1
            return _copied_round(self.result)
        result = claim_round(
            positions, robots, groups, current, book, heard, previous, steady, verify
        )
        self.result, self.inputs = _copied_round(result), tuple(_copied(value) for value in inputs)
        return result


def _copied_round(result: ClaimRound) -> ClaimRound:
    """``result`` with copies of its arrays."""
    return ClaimRound(*(_copied(getattr(result, field.name)) for field in fields(ClaimRound)))
