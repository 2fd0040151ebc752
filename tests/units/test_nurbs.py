"""Ordering a band into a curve and fitting it (``upper/nurbs.py``), on small cases.

With the default options: 36 sectors of 10 degrees, sector 0 starting at -180 degrees; a
band with at most one empty sector in a row (``closure_gap_bins``) is closed; cubic
curves of at most 12 control points.
"""

import numpy as np
import pytest

from ehgrn.upper.nurbs import fit_curve, ordered_band
from ehgrn.upper.options import UpperLayerOptions

OPTIONS = UpperLayerOptions()
CENTRE = np.zeros(2)


def _at(bearings_deg, radius=3.0):
    angles = np.radians(np.asarray(bearings_deg, float))
    return np.column_stack([np.cos(angles), np.sin(angles)]) * radius


def test_no_points_give_an_empty_open_band():
    ordered, closed = ordered_band(np.zeros((0, 2)), CENTRE, OPTIONS)
    assert ordered.shape == (0, 2) and closed is False


def test_one_filled_sector_gives_its_mean_and_an_open_band():
    ordered, closed = ordered_band(_at([41.0, 49.0]), CENTRE, OPTIONS)
    assert ordered == pytest.approx(_at([41.0, 49.0]).mean(axis=0, keepdims=True))
    assert closed is False


def test_each_sector_averages_its_outer_layer_only():
    # one sector (0 to 10 deg): 3.0 m at 5 deg and 2.8 m at 9 deg; a layer 0.1 m deep keeps
    # the first only, 0.5 m deep both; a point exactly 0.5 m in is kept (inclusive)
    points = np.vstack([_at([5.0], 3.0), _at([9.0], 2.8)])
    thin, _ = ordered_band(points, CENTRE, OPTIONS, band_width=0.1)
    assert thin == pytest.approx(points[:1])
    deep, _ = ordered_band(points, CENTRE, OPTIONS, band_width=0.5)
    assert deep == pytest.approx(points.mean(axis=0, keepdims=True))
    exact, _ = ordered_band(np.array([[3.0, 0.0], [2.5, 0.0]]), CENTRE, OPTIONS, band_width=0.5)
    assert exact == pytest.approx(np.array([[2.75, 0.0]]))


def test_the_last_sector_before_180_degrees_is_its_own():
    ordered, _ = ordered_band(_at([165.0, 175.0]), CENTRE, OPTIONS)
    assert ordered == pytest.approx(_at([165.0, 175.0]))


def test_a_ring_with_one_empty_sector_in_a_row_is_closed_and_two_is_open():
    centres = np.arange(-175.0, 180.0, 10.0)  # the middle of each of the 36 sectors
    one_gap = np.delete(centres, [3, 10])  # two gaps of one sector each
    assert ordered_band(_at(one_gap), CENTRE, OPTIONS)[1] is True
    two_gap = np.delete(centres, [3, 4])
    assert ordered_band(_at(two_gap), CENTRE, OPTIONS)[1] is False


def test_an_open_band_starts_after_its_largest_run_of_empty_sectors():
    # an arc over sectors 0-9 and 12-15, gaps of 2 and 20 sectors: it starts at sector 0
    centres = np.arange(-175.0, 180.0, 10.0)
    arc = np.concatenate([centres[12:16], centres[0:10]])
    ordered, closed = ordered_band(_at(arc), CENTRE, OPTIONS)
    assert closed is False
    assert ordered == pytest.approx(_at(np.concatenate([centres[0:10], centres[12:16]])))


def _arc(count, radius=3.0):
    return _at(np.linspace(0.0, 90.0, count), radius)


def test_a_cubic_needs_four_points():
    assert fit_curve(_arc(3), False, OPTIONS) is None
    assert fit_curve(_arc(4), False, OPTIONS) is not None


@pytest.mark.parametrize(
    ("points", "controls"),
    [(4, 4), (6, 5), (20, 12)],  # at least degree + 1, at most one fewer than the points
)
def test_an_open_fit_uses_up_to_twelve_control_points_and_fewer_than_its_points(points, controls):
    curve = fit_curve(_arc(points), False, OPTIONS)
    assert len(curve.control_points) == controls
    assert len(curve.knots) == controls + OPTIONS.degree + 1  # clamped: n + degree + 1
    assert curve.knots[:4].tolist() == [0.0] * 4 and curve.knots[-4:].tolist() == [1.0] * 4


def test_an_open_fit_follows_its_degree_and_passes_near_its_ends():
    quadratic = UpperLayerOptions(degree=2)
    arc = _arc(20)
    curve = fit_curve(arc, False, quadratic)
    assert curve.degree == 2 and len(curve.knots) == len(curve.control_points) + 3
    assert curve.evaluate(np.array([0.0, 1.0])) == pytest.approx(arc[[0, -1]], abs=1e-3)


def test_a_short_band_under_a_metre_is_fitted_end_to_end():
    # a quarter circle of 0.2 m radius (0.31 m long): the chord parameters still span [0, 1]
    arc = _arc(20, radius=0.2)
    curve = fit_curve(arc, False, OPTIONS)
    assert curve.evaluate(np.array([0.0, 1.0])) == pytest.approx(arc[[0, -1]], abs=1e-4)
    assert curve.length == pytest.approx(np.pi / 2 * 0.2, rel=1e-3)
