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
    """Sector means of a band around ``centre`` (m), in order, and whether the band closes.

    An open band's order starts just after its largest run of empty sectors.
    """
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
    filled = np.flatnonzero(counts)
    if len(filled) == 0:
        return np.zeros((0, 2)), False
    gap_length, after_gap = _largest_gap(filled, bins)
    order = np.roll(filled, -after_gap)
    return sums[order] / counts[order, None], gap_length <= options.closure_gap_bins


def _largest_gap(filled: NDArray[np.int64], bins: int) -> tuple[int, int]:
    """Length of the longest cyclic run of empty sectors, and the position in ``filled`` of
    the first filled sector after it."""
    gaps = np.diff(np.append(filled, filled[0] + bins)) - 1
    largest = int(np.argmax(gaps))
    return int(gaps[largest]), (largest + 1) % len(filled)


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
