"""Candidate points: cells where the morphogen reaches a fraction of its maximum (Fig. 2b).

A field that marks no place is degenerate and gives no candidate: a flat field (range below
``FLAT_FIELD_RANGE`` or a non-positive maximum), or one where more than
``DEGENERATE_SHARE`` of the grid would be candidates (a target on or next to an obstacle:
measured shares of 0.78-0.92 there, at most 0.15 for every banded field; docs/model.md).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

#: A field whose range is below this is flat: it marks no place, so it has no candidate.
FLAT_FIELD_RANGE = 1e-9
#: A field with more than this share of its cells above the threshold marks no band.
DEGENERATE_SHARE = 0.5


def above_threshold(morphogen: NDArray, fraction: float) -> NDArray[np.bool_]:
    """Cells with M >= fraction * max(M), for a field of cells (C,) or a population (P, C)."""
    morphogen = np.asarray(morphogen)
    return morphogen >= fraction * morphogen.max(axis=-1, keepdims=True)


def degenerate(morphogen: NDArray, above: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Per field (shape without the cell axis): flat, non-positive or covering the grid."""
    morphogen = np.asarray(morphogen)
    peak = morphogen.max(axis=-1)
    spread = peak - morphogen.min(axis=-1)
    return (spread <= FLAT_FIELD_RANGE) | (peak <= 0) | (above.mean(axis=-1) > DEGENERATE_SHARE)


def candidate_mask(morphogen: NDArray, fraction: float) -> NDArray[np.bool_]:
    """Candidate cells of a field (C,) or a population (P, C); a degenerate field has none."""
    above = above_threshold(morphogen, fraction)
    return above & ~degenerate(morphogen, above)[..., None]
