"""Slots: the points on the pattern curves the robots are sent to (Eq. 20).

The paper segments u uniformly. Here each curve is segmented uniformly in arc length
instead (u is not proportional to length on a fitted NURBS, and even spacing is what
entrapment needs), and the swarm is shared among curves in proportion to their length
(the paper's "half each" for two equal curves is the special case).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ehgrn.upper.nurbs import PatternCurve


def share_slots(lengths: NDArray, swarm_size: int) -> NDArray[np.int64]:
    """How many slots each curve gets: proportional to length, largest remainders first,
    every curve at least one while there are robots enough; the total is ``swarm_size``."""
    lengths = np.asarray(lengths, dtype=float)
    if len(lengths) == 0:
        return np.zeros(0, dtype=np.int64)
    quota = swarm_size * lengths / lengths.sum()
    shares = np.floor(quota).astype(np.int64)
    if swarm_size >= len(lengths):
        shares = np.maximum(shares, 1)
    while shares.sum() > swarm_size:
        shares[np.argmax(shares - quota)] -= 1
    remainder = quota - shares
    for index in np.argsort(-remainder)[: swarm_size - shares.sum()]:
        shares[index] += 1
    return shares


def curve_slots(curve: PatternCurve, count: int) -> NDArray:
    """``count`` points evenly spaced in arc length; a closed curve does not repeat its end."""
    if count <= 0:
        return np.zeros((0, 2))
    if curve.closed:
        lengths = curve.length * np.arange(count) / count
    elif count == 1:
        lengths = np.array([curve.length / 2])
    else:
        lengths = curve.length * np.arange(count) / (count - 1)
    return curve.at_lengths(lengths)
