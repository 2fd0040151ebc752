"""A NURBS curve through one cluster of candidate points (Eq. 12, Fig. 2c), fitted with geomdl.

The band is cut into angular sectors around the targets it encloses; the mean of each
sector's outer layer gives an ordered point. Without a longer run of empty sectors than
``closure_gap_bins`` the band surrounds its targets and the curve is closed (its first
point repeated at the end); otherwise the curve is open and starts and ends at the gap.
geomdl's least-squares fit gives a B-spline, held as a NURBS with unit weights.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from geomdl import NURBS, convert, fitting
from numpy.typing import NDArray

from ehgrn.upper.options import UpperLayerOptions


@dataclass(frozen=True)
class PatternCurve:
    """One fitted pattern: the curve, whether it is closed, and its arc-length table."""

    curve: NURBS.Curve
    closed: bool
    parameters: NDArray  # u at the samples, [0, 1]
    samples: NDArray  # C(u) at those u, (S, 2) in m
    arc_length: NDArray  # cumulative length at the samples (m)

    @property
    def length(self) -> float:
        return float(self.arc_length[-1])

    def evaluate(self, parameters: NDArray) -> NDArray:
        """C(u) (m) at each u in ``parameters``."""
        return np.asarray(self.curve.evaluate_list([float(u) for u in parameters]))[:, :2]

    def at_lengths(self, lengths: NDArray) -> NDArray:
        """Points on the curve at the given arc lengths (m) from its start."""
        parameters = np.interp(lengths, self.arc_length, self.parameters)
        return self.evaluate(parameters)


def ordered_band(points: NDArray, centre: NDArray, options: UpperLayerOptions):
    """Ordered sector means of a band around ``centre`` and whether the band closes."""
    offsets = points - centre
    angles = np.arctan2(offsets[:, 1], offsets[:, 0])
    radii = np.hypot(offsets[:, 0], offsets[:, 1])
    bins = options.angular_bins
    sector = np.minimum(((angles + np.pi) / (2 * np.pi) * bins).astype(int), bins - 1)
    outer = np.full(bins, -np.inf)
    np.maximum.at(outer, sector, radii)
    in_layer = radii >= outer[sector] - options.band_width
    sums = np.zeros((bins, 2))
    np.add.at(sums, sector[in_layer], points[in_layer])
    counts = np.bincount(sector[in_layer], minlength=bins)
    filled = counts > 0
    means = sums[filled] / counts[filled, None]
    empty_runs = _longest_empty_run(filled)
    closed = empty_runs <= options.closure_gap_bins
    if not closed:
        start = _first_after_largest_gap(filled)
        order = np.roll(
            np.flatnonzero(filled), -int(np.searchsorted(np.flatnonzero(filled), start))
        )
        means = sums[order] / counts[order, None]
    return means, closed


def _longest_empty_run(filled: NDArray[np.bool_]) -> int:
    if filled.all():
        return 0
    if not filled.any():
        return len(filled)
    doubled = np.concatenate([filled, filled])
    edges = np.flatnonzero(np.diff(np.concatenate([[1], doubled.astype(int), [1]])))
    runs = edges[1::2] - edges[::2]
    return int(min(runs.max(), len(filled)))


def _first_after_largest_gap(filled: NDArray[np.bool_]) -> int:
    """Index of the first filled sector after the longest run of empty ones (cyclically)."""
    bins = len(filled)
    best_length, best_end, run = -1, 0, 0
    for index in range(2 * bins):
        if not filled[index % bins]:
            run += 1
        else:
            if run > best_length:
                best_length, best_end = run, index % bins
            run = 0
    return best_end


def fit_curve(ordered: NDArray, closed: bool, options: UpperLayerOptions) -> PatternCurve | None:
    """The NURBS through ordered points; ``None`` when there are too few points for a curve."""
    points = np.vstack([ordered, ordered[:1]]) if closed else ordered
    if len(ordered) < options.degree + 1:
        return None
    control_points = min(options.control_points, len(points) - 1)
    control_points = max(control_points, options.degree + 1)
    spline = fitting.approximate_curve(points.tolist(), options.degree, ctrlpts_size=control_points)
    curve = convert.bspline_to_nurbs(spline)
    parameters = np.linspace(0.0, 1.0, options.curve_samples)
    samples = np.asarray(curve.evaluate_list(parameters.tolist()))[:, :2]
    steps = np.hypot(*np.diff(samples, axis=0).T)
    arc_length = np.concatenate([[0.0], np.cumsum(steps)])
    return PatternCurve(curve, bool(closed), parameters, samples, arc_length)
