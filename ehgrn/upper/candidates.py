"""Candidate points: cells where the morphogen reaches a fraction of its maximum (Fig. 2b)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

#: A field whose range is below this is flat: it marks no place, so it has no candidate.
FLAT_FIELD_RANGE = 1e-9


def candidate_mask(morphogen: NDArray, fraction: float) -> NDArray[np.bool_]:
    """Cells with M >= fraction * max(M), for a field of cells (C,) or a population (P, C).

    A flat or non-positive field gives no candidate.
    """
    morphogen = np.asarray(morphogen)
    peak = morphogen.max(axis=-1, keepdims=True)
    spread = peak - morphogen.min(axis=-1, keepdims=True)
    marked = (spread > FLAT_FIELD_RANGE) & (peak > 0)
    return (morphogen >= fraction * peak) & marked
