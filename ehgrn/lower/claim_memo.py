"""The last claim round, remembered: a round is a pure function of what the robots know, so
a round on exactly the inputs of the one before (a converged swarm at rest: the same
positions, the same claims heard) gives that round's result again without recomputing it.

Only a swarm at rest can repeat a round, so the memory keeps a round's inputs only when its
positions were the last round's too: a moving swarm pays one comparison of positions a
round, and a swarm that came to rest is answered from its third round at rest on.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import NDArray

from ehgrn.lower.claims import ClaimRound, NeighbourClaims, SlotBook, claim_round
from ehgrn.lower.messages import same_bits_arrays


def _same_bits(first: object, second: object) -> bool:
    """Whether two inputs are the same: arrays bit for bit (NaN equal to the same NaN, -0.0
    unequal to 0.0), anything else by ``==``; a slot book by identity (the controller keeps
    one until its patterns change)."""
    if isinstance(first, np.ndarray) or isinstance(second, np.ndarray):
        if not (isinstance(first, np.ndarray) and isinstance(second, np.ndarray)):
            return False
        return same_bits_arrays(first, second)
    if isinstance(first, SlotBook) or isinstance(second, SlotBook):
        return first is second
    return first == second


def _copied(value: object) -> object:
    """An array's copy, anything else itself."""
    return value.copy() if isinstance(value, np.ndarray) else value


@dataclass
class ClaimMemo:
    """``claim_round`` that remembers its last positions, and at rest its other inputs and
    its result (all copied)."""

    positions: NDArray | None = None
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
        at_rest = self.positions is not None and _same_bits(positions, self.positions)
        inputs: tuple[object, ...] = ()  # all but positions
        if at_rest:
            inputs = (robots, groups, current, book, previous, steady, verify)
            inputs += tuple(getattr(heard, field.name) for field in fields(heard))
            if self.result is not None and all(
                _same_bits(a, b) for a, b in zip(inputs, self.inputs, strict=True)
            ):
                self.recalled += 1
                return _copied_round(self.result)
        result = claim_round(
            positions, robots, groups, current, book, heard, previous, steady, verify
        )
        self.positions = positions.copy()
        self.result = _copied_round(result) if at_rest else None
        self.inputs = tuple(_copied(value) for value in inputs)
        return result


def _copied_round(result: ClaimRound) -> ClaimRound:
    """``result`` with copies of its arrays."""
    return ClaimRound(*(_copied(getattr(result, field.name)) for field in fields(ClaimRound)))
