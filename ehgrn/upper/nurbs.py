"""NURBS curves of the patterns (Eq. 12, Fig. 2c): fitted B-splines and exact circular arcs.

A curve is held as knots, control points and weights and evaluated as Eq. 12 in homogeneous
coordinates with scipy's compiled B-spline (``scipy.interpolate.BSpline`` on ``(w x, w y, w)``,
then divided by the weight). A fitted curve is a non-rational B-spline (unit weights); the rings
of degenerate fields are exact rational arcs (quadratic, weights ``cos(half angle)``).

Fitting: the band is cut into angular sectors around the targets it encloses; the mean of each
sector's outer layer gives an ordered point. Without a longer run of empty sectors than
``closure_gap_bins`` the band surrounds its targets and the curve is closed: a periodic cubic
B-spline (C2 everywhere) fitted by least squares on scipy's basis matrix. Otherwise it is open,
starting and ending at the gap: a clamped least-squares spline (``make_lsq_spline``).
Parameters follow chord length. ``PatternCurve.to_geomdl`` gives the same curve as a geomdl
NURBS object (tests hold the two evaluations equal).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import BSpline, make_lsq_spline

from ehgrn.upper.options import UpperLayerOptions


@dataclass(frozen=True)
class PatternCurve:
    """One pattern curve (m): Eq. 12's knots, control points and weights, and its length table."""

    knots: NDArray  # (n + degree + 1,)
    control_points: NDArray  # (n, 2) m
    weights: NDArray  # (n,)
    degree: int
    closed: bool
    parameters: NDArray  # u at the samples, [0, 1]
    samples: NDArray  # C(u) at those u, (S, 2) m
    arc_length: NDArray  # cumulative length at the samples (m)

    @classmethod
    def build(
        cls,
        knots: NDArray,
        control_points: NDArray,
        weights: NDArray,
        degree: int,
        closed: bool,
        sample_count: int,
    ) -> PatternCurve:
        parameters = np.linspace(0.0, 1.0, sample_count)
        samples = _evaluate(knots, control_points, weights, degree, parameters)
        steps = np.hypot(*np.diff(samples, axis=0).T)
        arc_length = np.concatenate([[0.0], np.cumsum(steps)])
        return cls(
            np.asarray(knots, dtype=float),
            np.asarray(control_points, dtype=float),
            np.asarray(weights, dtype=float),
            int(degree),
            bool(closed),
            parameters,
            samples,
            arc_length,
        )

    @property
    def length(self) -> float:
        return float(self.arc_length[-1])

    def evaluate(self, parameters: NDArray) -> NDArray:
        """C(u) (m) at each u in ``parameters`` (in [0, 1])."""
        return _evaluate(
            self.knots, self.control_points, self.weights, self.degree, np.asarray(parameters)
        )

    def at_lengths(self, lengths: NDArray) -> NDArray:
        """Points on the curve at the given arc lengths (m) from its start."""
        return self.evaluate(np.interp(lengths, self.arc_length, self.parameters))

    def normals(self, parameters: NDArray) -> NDArray:
        """Unit normals (n, 2) at ``parameters``, pointing to the right of the direction of
        travel (outward for a counter-clockwise curve)."""
        step = 1e-4
        ahead = self.evaluate(np.clip(parameters + step, 0.0, 1.0))
        behind = self.evaluate(np.clip(parameters - step, 0.0, 1.0))
        tangent = ahead - behind
        tangent /= np.maximum(np.linalg.norm(tangent, axis=1, keepdims=True), 1e-12)
        return np.column_stack([tangent[:, 1], -tangent[:, 0]])

    def to_geomdl(self):
        """The same curve as a ``geomdl.NURBS.Curve`` (for export or geomdl's tools)."""
        from geomdl import NURBS

        curve = NURBS.Curve()
        curve.degree = self.degree
        curve.ctrlpts = self.control_points.tolist()
        curve.weights = self.weights.tolist()
        curve.knotvector = self.knots.tolist()
        return curve


def _evaluate(knots, control_points, weights, degree, parameters) -> NDArray:
    """Eq. 12: the weighted B-spline sum over the summed weights, at ``parameters`` in [0, 1]
    (mapped onto the knots' valid span)."""
    low, high = knots[degree], knots[len(knots) - degree - 1]
    homogeneous = np.column_stack([control_points * weights[:, None], weights])
    spline = BSpline(knots, homogeneous, degree, extrapolate=False)
    values = spline(low + (high - low) * np.clip(parameters, 0.0, 1.0))
    return values[:, :2] / values[:, 2:3]


def ordered_band(points: NDArray, centre: NDArray, options: UpperLayerOptions, band_width=None):
    """Sector means of a band around ``centre`` (m), in order, and whether the band closes.

    ``band_width`` (m, default the option's) is the depth of the outer layer averaged per
    sector. An open band's order starts just after its largest run of empty sectors.
    """
    band_width = options.band_width if band_width is None else band_width
    offsets = points - centre
    angles = np.arctan2(offsets[:, 1], offsets[:, 0])
    radii = np.hypot(offsets[:, 0], offsets[:, 1])
    bins = options.angular_bins
    sector = np.minimum(((angles + np.pi) / (2 * np.pi) * bins).astype(int), bins - 1)
    outer = np.full(bins, -np.inf)
    np.maximum.at(outer, sector, radii)
    in_layer = radii >= outer[sector] - band_width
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
    """The least-squares B-spline through ordered points; ``None`` when too few for a curve."""
    degree = options.degree
    if len(ordered) < degree + 1:
        return None
    if closed:
        knots, control_points = _fit_periodic(ordered, degree, options.control_points)
    else:
        knots, control_points = _fit_open(ordered, degree, options.control_points)
    weights = np.ones(len(control_points))
    return PatternCurve.build(knots, control_points, weights, degree, closed, options.curve_samples)


def _chord_parameters(points: NDArray) -> NDArray:
    steps = np.hypot(*np.diff(points, axis=0).T)
    total = np.concatenate([[0.0], np.cumsum(steps)])
    return total / max(total[-1], 1e-12)


def _fit_periodic(ordered: NDArray, degree: int, wanted: int) -> tuple[NDArray, NDArray]:
    """A periodic B-spline of ``n`` distinct control points: uniform knots, the last
    ``degree`` coefficients equal to the first, least squares over the closed polygon."""
    count = min(wanted, len(ordered))
    parameters = _chord_parameters(np.vstack([ordered, ordered[:1]]))[:-1]
    knots = np.arange(-degree, count + degree + 1) / count
    basis = BSpline.design_matrix(parameters, knots, degree).toarray()
    folded = basis[:, :count].copy()
    folded[:, :degree] += basis[:, count:]
    control, *_ = np.linalg.lstsq(folded, ordered, rcond=None)
    return knots, np.vstack([control, control[:degree]])


def _fit_open(ordered: NDArray, degree: int, wanted: int) -> tuple[NDArray, NDArray]:
    """A clamped least-squares B-spline; interior knots at quantiles of the parameters, so
    every knot span holds data (Schoenberg-Whitney)."""
    count = max(degree + 1, min(wanted, len(ordered) - 1))
    parameters = _chord_parameters(ordered)
    interior = np.quantile(parameters, np.linspace(0, 1, count - degree + 1)[1:-1])
    knots = np.concatenate([np.zeros(degree + 1), interior, np.ones(degree + 1)])
    spline = make_lsq_spline(parameters, ordered, knots, degree)
    return knots, np.asarray(spline.c)


def circular_arc(
    centre: NDArray, radius: float, start: float, sweep: float, sample_count: int
) -> PatternCurve:
    """An exact circle arc (m, rad) as a rational quadratic NURBS: counter-clockwise from
    angle ``start`` through ``sweep`` (2 pi gives a closed ring), in pieces of at most 90
    degrees, each with middle weight cos(half its angle)."""
    pieces = max(1, int(np.ceil(abs(sweep) / (np.pi / 2) - 1e-9)))
    half = sweep / pieces / 2
    angles = start + np.arange(2 * pieces + 1) * half
    distances = np.where(np.arange(2 * pieces + 1) % 2 == 1, radius / np.cos(half), radius)
    control_points = np.asarray(centre) + distances[:, None] * np.column_stack(
        [np.cos(angles), np.sin(angles)]
    )
    weights = np.where(np.arange(2 * pieces + 1) % 2 == 1, np.cos(half), 1.0)
    inner = np.repeat(np.arange(1, pieces) / pieces, 2)
    knots = np.concatenate([np.zeros(3), inner, np.ones(3)])
    closed = abs(abs(sweep) - 2 * np.pi) < 1e-9
    return PatternCurve.build(knots, control_points, weights, 2, closed, sample_count)
