import numpy as np
import pytest

from ehgrn.metrics import MetricSample, compute_metrics, entrapped_fraction, largest_gaps


def _ring(count, radius, centre=(0.0, 0.0), skip=()):
    angles = [2 * np.pi * i / count for i in range(count) if i not in skip]
    return np.array(
        [[centre[0] + radius * np.cos(a), centre[1] + radius * np.sin(a)] for a in angles]
    )


def _sample(time, positions, slots=None, contacts=0, speed=0.5, clearance=None, patterns=1):
    return MetricSample(
        time=time,
        positions=positions,
        steering_to=positions if slots is None else slots,
        active=np.ones(len(positions), bool),
        target_positions=np.zeros((1, 2)),
        obstacle_positions=np.zeros((0, 2)),
        pattern_count=patterns,
        new_robot_contacts=contacts,
        max_speed_since_last=speed,
        min_clearance_since_last=clearance,
    )


def test_entrapped_fraction_counts_the_band_inclusively():
    positions = np.array([[2.0, 0.0], [4.0, 0.0], [1.9, 0.0], [4.1, 0.0]])
    assert entrapped_fraction(positions, np.zeros((1, 2)), 2.0, 4.0) == 0.5


def test_largest_gap_of_an_even_ring_and_of_a_ring_with_a_hole():
    assert largest_gaps(_ring(12, 3.0), np.zeros((1, 2)), 8.0)[0] == pytest.approx(30.0)
    assert largest_gaps(_ring(12, 3.0, skip=(3, 4)), np.zeros((1, 2)), 8.0)[0] == pytest.approx(
        90.0
    )


def test_largest_gap_is_360_with_fewer_than_two_robots_near():
    positions = np.array([[3.0, 0.0], [20.0, 0.0]])
    assert largest_gaps(positions, np.zeros((1, 2)), 8.0)[0] == 360.0


def test_compute_metrics_windows_contacts_speeds_and_convergence():
    ring = _ring(8, 3.0)
    off = ring + 1.0
    samples = [
        _sample(0.0, off * 3, slots=ring, contacts=1, speed=0.2),
        _sample(4.0, off, slots=ring, speed=0.7, clearance=1.5),
        _sample(6.0, ring, contacts=2, speed=0.3, clearance=0.8),
        _sample(8.0, off, slots=ring),
        _sample(10.0, ring),
    ]
    metrics = compute_metrics(
        samples, "synthetic", 10.0, 2.0, 4.0, has_obstacles=True, wall_time=2.0
    )
    # final window: t >= 7.5: samples at 8 and 10
    expected_entrapment = np.mean([entrapped_fraction(off, np.zeros((1, 2)), 2, 4), 1.0])
    assert metrics["entrapment_ratio"] == pytest.approx(expected_entrapment)
    assert metrics["robot_collisions"] == 3
    assert metrics["max_speed"] == 0.7
    assert metrics["min_obstacle_clearance"] == 0.8
    assert metrics["max_gap_deg"] == pytest.approx(45.0)
    assert metrics["convergence_time"] == 10.0
    assert metrics["tracking_error"] == pytest.approx(np.mean([np.sqrt(2), 0.0]))
    assert metrics["real_time_factor"] == 5.0 and metrics["robots"] == 8


def test_never_converging_gives_null_and_no_obstacles_gives_null_clearance():
    ring = _ring(6, 3.0)
    samples = [_sample(t, ring + 2.0, slots=ring) for t in (0.0, 1.0, 2.0)]
    metrics = compute_metrics(samples, "s", 2.0, 2.0, 4.0, has_obstacles=False)
    assert metrics["convergence_time"] is None
    assert metrics["min_obstacle_clearance"] is None
    assert "wall_time" not in metrics


def test_no_samples_is_an_error():
    with pytest.raises(ValueError, match="^no samples to compute metrics from$"):
        compute_metrics([], "s", 1.0, 2.0, 4.0, has_obstacles=False)


def test_a_run_cut_short_still_gives_finite_metrics():
    ring = _ring(6, 3.0)
    metrics = compute_metrics([_sample(0.0, ring)], "s", 30.0, 2.0, 4.0, has_obstacles=False)
    assert metrics["entrapment_ratio"] == 1.0 and metrics["tracking_error"] == 0.0


def test_largest_gap_wraps_round_at_180_degrees():
    """Robots at -90, 0 and 90 degrees leave the west side open: the largest gap (180) is the
    one that runs through +-180 degrees, between the last angle and the first."""
    positions = 3.0 * np.array([[0.0, -1.0], [1.0, 0.0], [0.0, 1.0]])
    assert largest_gaps(positions, np.zeros((1, 2)), 8.0)[0] == pytest.approx(180.0)


def test_robots_on_both_sides_of_180_degrees_are_two_degrees_apart():
    """At 179 and -179 degrees two robots are 2 degrees apart, not 358: with two more at
    +-60 the largest gap is 120 (from -60 to 60 through 0), not the 358 of a linear sort."""
    angles = np.radians([179.0, -179.0, 60.0, -60.0])
    positions = 3.0 * np.column_stack([np.cos(angles), np.sin(angles)])
    assert largest_gaps(positions, np.zeros((1, 2)), 8.0)[0] == pytest.approx(120.0)
    far_side = largest_gaps(positions[:2], np.zeros((1, 2)), 8.0)[0]
    assert far_side == pytest.approx(358.0)


def test_gaps_count_only_robots_within_the_radius_of_each_target():
    """Per target: robots at exactly the radius count, robots beyond it do not."""
    targets = np.array([[0.0, 0.0], [20.0, 0.0]])
    positions = np.array([[8.0, 0.0], [-8.0, 0.0], [0.0, 8.001], [20.0, 3.0], [20.0, -3.0]])
    assert largest_gaps(positions, targets, 8.0).tolist() == pytest.approx([180.0, 180.0])


def _with_obstacle(sample, obstacle):
    import dataclasses

    return dataclasses.replace(sample, obstacle_positions=np.array([obstacle], float))


def test_intrusion_is_the_fraction_of_robots_inside_d_obs_min_of_an_obstacle():
    positions = np.array([[0.0, 0.0], [3.9, 0.0], [4.0, 0.0], [9.0, 0.0]])
    sample = _with_obstacle(_sample(0.0, positions), [0.0, 0.0])
    from ehgrn.metrics import intrusion

    assert intrusion(sample, 4.0) == 0.5  # 0 and 3.9 m are inside; exactly 4 m is not
    assert intrusion(_sample(0.0, positions), 4.0) == 0.0


def test_window_metrics_cover_only_the_samples_in_the_window():
    from ehgrn.metrics import window_metrics

    ring = _ring(4, 3.0)
    strayed = ring.copy()
    strayed[0] += [0.0, 0.8]  # robot 0 is 0.8 m off its slot at t = 2 only
    samples = [
        _with_obstacle(_sample(0.0, ring + 5.0, slots=ring, clearance=0.1), [20.0, 0.0]),
        _with_obstacle(_sample(1.0, ring, clearance=2.0), [0.0, 3.5]),
        _with_obstacle(_sample(2.0, strayed, slots=ring, clearance=1.2), [0.0, 3.5]),
        _with_obstacle(_sample(3.0, ring, clearance=1.5), [20.0, 0.0]),
        _with_obstacle(_sample(3.5, ring + 5.0, slots=ring, clearance=0.05), [20.0, 0.0]),
    ]
    window = window_metrics(samples, 1.0, 3.0, 2.0, 4.0, 2.0)
    assert window["start"] == 1.0 and window["end"] == 3.0
    assert window["min_obstacle_clearance"] == 1.2
    assert window["tracking_error_mean"] == pytest.approx(0.2 / 3)
    assert window["tracking_error_max"] == pytest.approx(0.2)
    assert window["robots_strayed"] == 1
    assert window["max_gap_deg"] == pytest.approx(90.0 + np.degrees(np.arctan2(0.8, 3.0)))
    # at t = 1 and 2 the robot at (0, 3) is 0.5 m from the obstacle: 1/4 inside 2 m
    assert window["obstacle_intrusion"] == pytest.approx((0.25 + 0.25 + 0.0) / 3)
    inside = np.mean([entrapped_fraction(strayed, np.zeros((1, 2)), 2, 4), 1.0, 1.0])
    assert window["entrapment_ratio"] == pytest.approx(inside)
    with pytest.raises(ValueError, match="no samples"):
        window_metrics(samples, 5.0, 6.0, 2.0, 4.0, 2.0)


def test_window_metrics_count_strays_strictly_beyond_half_a_metre_and_skip_slotless_robots():
    """Robot 0 is exactly 0.5 m off (not more: not strayed), robot 1 has no slot (not
    strayed), robot 2 is 0.6 m off; no clearance was measured, so none is reported."""
    from ehgrn.metrics import window_metrics

    ring = _ring(3, 3.0)
    slots = ring.copy()
    slots[0] += [0.5, 0.0]
    slots[1] = np.nan
    slots[2] += [0.0, 0.6]
    window = window_metrics([_sample(0.0, ring, slots=slots)], 0.0, 0.0, 2.0, 4.0, 4.0)
    assert window["robots_strayed"] == 1
    assert window["min_obstacle_clearance"] is None
    assert window["tracking_error_mean"] == pytest.approx(0.55)


def test_the_final_window_starts_at_three_quarters_of_the_duration_inclusive():
    """Duration 8 s: samples at 5.5 s are outside the window, 6.0 s (exactly 75 %) inside.
    In band (3 m) at 6 and 8 s, out (10 m) at 0 and 5.5 s: entrapment 1.0 over the window."""
    ring, far = _ring(4, 3.0), _ring(4, 10.0)
    samples = [_sample(0.0, far), _sample(5.5, far), _sample(6.0, ring), _sample(8.0, ring)]
    metrics = compute_metrics(samples, "window", 8.0, 2.0, 4.0, has_obstacles=False)
    assert metrics["entrapment_ratio"] == 1.0
    assert metrics["time_in_band"] == 0.5
    assert metrics["scene"] == "window" and metrics["duration"] == 8.0


def test_gaps_look_at_robots_within_twice_d_max_and_convergence_needs_less_than_half_a_metre():
    """d_max = 4: robots 10 m away (inside 3 d_max, outside 2 d_max) do not close the gap; a
    tracking error of exactly 0.5 m is not converged."""
    near = _ring(4, 3.0)
    around = np.vstack([near[:1], _ring(8, 10.0)])
    slots = around.copy()
    slots[:, 0] += 0.5
    metrics = compute_metrics(
        [_sample(0.0, around, slots=slots)], "s", 1.0, 2.0, 4.0, has_obstacles=False
    )
    assert metrics["max_gap_deg"] == 360.0
    assert metrics["convergence_time"] is None


def test_compute_metrics_gives_every_key_with_its_value():
    ring = _ring(4, 3.0)
    samples = [_sample(0.0, ring, clearance=0.7, patterns=2), _sample(4.0, ring, patterns=3)]
    metrics = compute_metrics(samples, "keys", 4.0, 2.0, 4.0, has_obstacles=True, wall_time=0.5)
    assert metrics == {
        "scene": "keys",
        "duration": 4.0,
        "robots": 4,
        "entrapment_ratio": 1.0,
        "max_gap_deg": pytest.approx(90.0),
        "pattern_count": 3,
        "min_obstacle_clearance": 0.7,
        "robot_collisions": 0,
        "obstacle_contacts": 0,
        "max_speed": 0.5,
        "tracking_error": 0.0,
        "convergence_time": 0.0,
        "gap_deg_per_target": [pytest.approx(90.0)],
        "time_in_band": 1.0,
        "samples": 2,
        "wall_time": 0.5,
        "real_time_factor": 8.0,
        "min_slot_spacing": None,  # no sample carries pattern slots
        "caged_fraction": 0.0,  # a 90-degree gap is not below 90
        "complete": True,
    }


def test_without_obstacles_clearance_is_null_and_without_slots_tracking_error_is_null():
    ring = _ring(4, 3.0)
    nowhere = np.full((4, 2), np.nan)
    samples = [_sample(t, ring, slots=nowhere, clearance=0.3) for t in (0.0, 1.0)]
    metrics = compute_metrics(samples, "s", 1.0, 2.0, 4.0, has_obstacles=False)
    assert metrics["min_obstacle_clearance"] is None
    assert metrics["tracking_error"] is None and metrics["convergence_time"] is None


def test_tracking_error_counts_active_robots_with_a_slot_only():
    import dataclasses

    from ehgrn.metrics import tracking_error

    positions = np.zeros((3, 2))
    slots = np.array([[1.0, 0.0], [np.nan, np.nan], [0.0, 5.0]])
    sample = dataclasses.replace(
        _sample(0.0, positions, slots=slots), active=np.array([True, True, False])
    )
    assert tracking_error(sample) == 1.0
    assert np.isnan(
        tracking_error(dataclasses.replace(sample, steering_to=np.full((3, 2), np.nan)))
    )


def test_a_target_with_one_robot_near_does_not_hide_the_next_targets_gap():
    targets = np.array([[0.0, 0.0], [30.0, 0.0]])
    positions = np.vstack([[[3.0, 0.0]], _ring(4, 3.0, centre=(30.0, 0.0))])
    assert largest_gaps(positions, targets, 8.0).tolist() == pytest.approx([360.0, 90.0])
