"""Slots: the points on the pattern curves the robots are sent to (Eq. 20).

The paper segments u uniformly. Here each curve is segmented uniformly in arc length
instead (u is not proportional to length on a fitted NURBS, and even spacing is what
entrapment needs), and the swarm is shared among curves in proportion to their length
(the paper's "half each" for two equal curves is the special case).

Slots of one pattern are never closer than a minimum spacing (the lower layer's r_n by
default): a curve too short for its robots gets further rings, each the previous one offset
by the spacing, outward and then inward while they stay within the band [d_min, d_max] of the
pattern's targets, then further outward; its robots are shared among the rings in proportion
to length, within each ring's capacity. Slots are never packed.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from ehgrn.upper.nurbs import PatternCurve, fit_curve
from ehgrn.upper.options import UpperLayerOptions

#: Arc spacing per unit of the wanted chord spacing: chords on a curved ring are shorter.
ARC_PER_CHORD = 1.05
#: A pattern never gets more rings than this; past it, slots would be packed (never seen).
MAX_RINGS = 64


def share_slots(lengths: NDArray, swarm_size: int) -> NDArray[np.int64]:
    """How many slots each curve gets: proportional to length, largest remainders first,
    every curve at least one while there are robots enough; the total is ``swarm_size``."""
    lengths = np.asarray(lengths, dtype=float)
    if len(lengths) == 0:
        return np.zeros(0, dtype=np.int64)
    quota = swarm_size * lengths / lengths.sum()
    shares = np.floor(quota).astype(np.int64)
    least = 1 if swarm_size >= len(lengths) else 0
    shares = np.maximum(shares, least)
    while shares.sum() > swarm_size:  # give back from the most over quota, above the least
        shares[np.argmax(np.where(shares > least, shares - quota, -np.inf))] -= 1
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


def capacity(curve: PatternCurve, spacing: float) -> int:
    """Most slots the curve holds at least ``spacing`` (m) apart along it."""
    if spacing <= 0:
        return np.iinfo(np.int64).max
    steps = int(np.floor(curve.length / (spacing * ARC_PER_CHORD)))
    return max(1, steps if curve.closed else steps + 1)


def offset_ring(curve: PatternCurve, centre: NDArray, offset: float, options) -> PatternCurve:
    """The curve moved ``offset`` (m) along its normals: outward (away from ``centre``) when
    positive, inward when negative."""
    parameters = np.linspace(0.0, 1.0, 2 * options.curve_samples)
    if curve.closed:
        parameters = parameters[:-1]
    points = curve.evaluate(parameters)
    normals = curve.normals(parameters)
    if np.mean(np.sum((points - centre) * normals, axis=1)) < 0:
        normals = -normals
    fitted = fit_curve(points + offset * normals, curve.closed, _dense(options))
    return fitted if fitted is not None else curve


def _dense(options: UpperLayerOptions) -> UpperLayerOptions:
    return replace(options, control_points=max(options.control_points, 24))


def _in_band(curve: PatternCurve, anchors: NDArray, band: tuple[float, float]) -> bool:
    """Every sample of the curve within [d_min, d_max] (m) of its nearest anchor."""
    gaps = np.hypot(*(curve.samples[:, None, :] - anchors[None]).transpose(2, 0, 1)).min(axis=1)
    return bool(np.all((gaps >= band[0]) & (gaps <= band[1])))


def ring_slots(
    curve: PatternCurve,
    centre: NDArray,
    count: int,
    spacing: float,
    options: UpperLayerOptions,
    anchors: NDArray | None = None,
    band: tuple[float, float] = (0.0, np.inf),
) -> tuple[NDArray, list[PatternCurve]]:
    """Slots of one pattern (count, 2) and its further rings, at least ``spacing`` apart.

    Rings are the curve offset by multiples of the spacing: outward, then inward, while they
    stay within ``band`` = (d_min, d_max) (m) of the ``anchors`` (its targets; default the
    centre); past that, further outward. (They may come nearer an obstacle than d_obs_min:
    measured, entrapment 0.98 against 0.72 when they may not; docs/model.md.) Robots are shared
    among rings in proportion to length.
    """
    anchors = np.reshape(centre if anchors is None or len(anchors) == 0 else anchors, (-1, 2))
    step = spacing * ARC_PER_CHORD
    rings = [curve]
    outward, inward = curve, curve
    inward_open = True
    while sum(capacity(ring, spacing) for ring in rings) < count and len(rings) < MAX_RINGS:
        further = offset_ring(outward, centre, step, options)
        if not _in_band(further, anchors, band) and inward_open:
            nearer = offset_ring(inward, centre, -step, options)
            if _in_band(nearer, anchors, band) and nearer.length > step:
                rings.append(nearer)
                inward = nearer
                continue
            inward_open = False
        rings.append(further)
        outward = further
    shares = _capped_shares(
        np.array([ring.length for ring in rings]),
        np.array([capacity(ring, spacing) for ring in rings]),
        count,
    )
    slots = [curve_slots(ring, int(share)) for ring, share in zip(rings, shares, strict=True)]
    used = [ring for ring, share in zip(rings[1:], shares[1:], strict=True) if share > 0]
    return np.vstack(slots) if slots else np.zeros((0, 2)), used


def _capped_shares(lengths: NDArray, capacities: NDArray, count: int) -> NDArray[np.int64]:
    """``count`` shared in proportion to ``lengths``, no share above its capacity."""
    shares = np.zeros(len(lengths), dtype=np.int64)
    open_rings = np.ones(len(lengths), dtype=bool)
    while shares.sum() < count and open_rings.any():
        left = count - shares.sum()
        quota = left * np.where(open_rings, lengths, 0.0) / lengths[open_rings].sum()
        extra = np.minimum(np.floor(quota).astype(np.int64), capacities - shares)
        if extra.sum() == 0:
            room = np.flatnonzero(open_rings & (shares < capacities))
            if len(room) == 0:
                break
            extra[room[np.argmax((quota - np.floor(quota))[room])]] = 1
        shares += extra
        open_rings &= shares < capacities
    if shares.sum() < count:  # beyond MAX_RINGS: the innermost ring takes the rest
        shares[0] += count - shares.sum()
    return shares


def min_spacing(slots: NDArray) -> float | None:
    """Smallest distance (m) between two of the slots (None for fewer than two)."""
    if len(slots) < 2:
        return None
    distances, _ = cKDTree(slots).query(slots, k=2)
    return float(distances[:, 1].min())
