"""The success rule (``failed_criteria``) and the per-sample metrics (``sample_metrics``).

The thresholds are those of contract section 6 and docs/metrics.md ("Success rule"):
entrapment >= 0.85, gap <= 90 deg, no obstacle contact, collisions <= 3 per 20 robots,
speed <= 1.025 x the cap. Each case sits on one side of one threshold, the rest passing.
"""

import dataclasses

import numpy as np
import pytest

from ehgrn.metrics import MetricSample, failed_criteria, sample_metrics

CAP = 0.1  # m/s


def _passing(**changes):
    """Metrics that meet every criterion, then ``changes``."""
    metrics = {
        "complete": True,
        "entrapment_ratio": 0.9,
        "max_gap_deg": 60.0,
        "min_obstacle_clearance": 0.2,
        "obstacle_contacts": 0,
        "robot_collisions": 0,
        "robots": 20,
        "max_speed": CAP,
    }
    metrics.update(changes)
    return metrics


def test_a_run_meeting_every_criterion_fails_none():
    assert failed_criteria(_passing(), CAP) == []


def test_each_threshold_is_inclusive_on_the_passing_side():
    at_the_limits = _passing(
        entrapment_ratio=0.85,
        max_gap_deg=90.0,
        robot_collisions=3,  # 3 per 20 robots
        max_speed=1.025 * CAP,
    )
    assert failed_criteria(at_the_limits, CAP) == []


@pytest.mark.parametrize(
    ("changes", "criterion"),
    [
        ({"complete": False}, "incomplete"),
        ({"entrapment_ratio": 0.8499}, "entrapment"),
        ({"max_gap_deg": 90.01}, "gap"),
        ({"obstacle_contacts": 1}, "obstacle contact"),
        ({"min_obstacle_clearance": 0.0}, "obstacle contact"),
        ({"min_obstacle_clearance": -0.01}, "obstacle contact"),
        ({"robot_collisions": 4}, "collisions"),
        ({"max_speed": 1.026 * CAP}, "speed"),
    ],
)
def test_one_criterion_missed_is_named_alone(changes, criterion):
    assert failed_criteria(_passing(**changes), CAP) == [criterion]


def test_the_collision_allowance_scales_with_the_swarm():
    # 3 per 20 robots: 40 robots may have 6, not 7
    assert failed_criteria(_passing(robots=40, robot_collisions=6), CAP) == []
    assert failed_criteria(_passing(robots=40, robot_collisions=7), CAP) == ["collisions"]


def test_the_speed_limit_follows_the_given_cap():
    assert failed_criteria(_passing(max_speed=0.2), 0.2) == []
    assert failed_criteria(_passing(max_speed=0.2), CAP) == ["speed"]


def test_no_obstacles_and_no_complete_key_count_as_passing():
    metrics = _passing(min_obstacle_clearance=None)
    del metrics["complete"], metrics["obstacle_contacts"]
    assert failed_criteria(metrics, CAP) == []


def test_every_missed_criterion_is_named_in_the_rules_order():
    worst = _passing(
        complete=False,
        entrapment_ratio=0.1,
        max_gap_deg=360.0,
        obstacle_contacts=2,
        robot_collisions=50,
        max_speed=1.0,
    )
    assert failed_criteria(worst, CAP) == [
        "incomplete",
        "entrapment",
        "gap",
        "obstacle contact",
        "collisions",
        "speed",
    ]


def _sample(positions, steering_to, slots=None, active=None):
    positions = np.asarray(positions, float)
    return MetricSample(
        time=2.5,
        positions=positions,
        steering_to=np.asarray(steering_to, float),
        active=np.ones(len(positions), bool) if active is None else np.asarray(active),
        target_positions=np.zeros((1, 2)),
        obstacle_positions=np.zeros((0, 2)),
        pattern_count=3,
        new_robot_contacts=2,
        max_speed_since_last=0.07,
        min_clearance_since_last=0.31,
        pattern_slots=slots,
    )


def test_one_sample_gives_its_own_metrics():
    # four robots on a 1 m ring at 0, 90, 180 and 270 deg; one outside the [0.5, 0.9] band
    positions = [[1.0, 0.0], [0.0, 0.8], [-0.7, 0.0], [0.0, -0.6]]
    steering_to = [[1.0, 0.3], [0.0, 0.8], [-0.7, 0.0], [0.0, -0.6]]
    slots = (np.array([[0.0, 0.0], [0.3, 0.4], [2.0, 0.0]]),)
    row = sample_metrics(_sample(positions, steering_to, slots), d_min=0.5, d_max=0.9)
    assert row == {
        "time": 2.5,
        "entrapment_ratio": 0.75,
        "max_gap_deg": 90.0,
        "caged": False,  # a gap of exactly 90 deg is not below CAGE_GAP
        "tracking_error": pytest.approx(0.3 / 4),
        "min_obstacle_clearance": 0.31,
        "pattern_count": 3,
        "robot_contacts": 2,
        "max_speed": 0.07,
        "min_slot_spacing": pytest.approx(0.5),  # (0, 0) to (0.3, 0.4)
    }


def test_a_sample_is_caged_when_every_gap_is_below_ninety_degrees():
    angles = np.radians(np.arange(0, 360, 72))  # five robots: gaps of 72 deg
    positions = np.column_stack([np.cos(angles), np.sin(angles)]) * 0.7
    row = sample_metrics(_sample(positions, positions), d_min=0.5, d_max=0.9)
    assert row["caged"] is True
    assert row["max_gap_deg"] == pytest.approx(72.0)
    assert row["entrapment_ratio"] == 1.0
    assert row["tracking_error"] == 0.0
    assert row["min_slot_spacing"] is None  # no regeneration in this sample


def test_gaps_of_a_sample_look_at_robots_within_twice_d_max():
    # a robot 1.7 m out (inside 2 x 0.9 m) closes the gap at 180 deg; at 1.9 m it does not
    ring = [[0.7, 0.0], [0.0, 0.7], [0.0, -0.7]]
    near = sample_metrics(_sample(ring + [[-1.7, 0.0]], ring + [[-1.7, 0.0]]), 0.5, 0.9)
    far = sample_metrics(_sample(ring + [[-1.9, 0.0]], ring + [[-1.9, 0.0]]), 0.5, 0.9)
    assert near["max_gap_deg"] == pytest.approx(90.0)
    assert far["max_gap_deg"] == pytest.approx(180.0)


def test_a_sample_where_no_robot_steers_has_a_null_tracking_error():
    positions = [[0.7, 0.0], [-0.7, 0.0]]
    nowhere = np.full((2, 2), np.nan)
    row = sample_metrics(_sample(positions, nowhere), d_min=0.5, d_max=0.9)
    assert row["tracking_error"] is None
    stopped = sample_metrics(
        _sample(positions, [[1.0, 0.0], [-0.7, 0.0]], active=[False, True]), 0.5, 0.9
    )
    assert stopped["tracking_error"] == 0.0  # the stopped robot's 0.3 m is not counted


def test_window_gaps_look_at_robots_within_twice_d_max():
    """d_max = 0.9: one robot 2.0 m out (inside 3 d_max, outside 2 d_max) leaves the gap
    at 180 deg open, as ``max_gap_deg`` does (docs/metrics.md)."""
    from ehgrn.metrics import window_metrics

    ring = [[0.7, 0.0], [0.0, 0.7], [0.0, -0.7], [-2.0, 0.0]]
    window = window_metrics([_sample(ring, ring)], 2.5, 2.5, 0.5, 0.9, 0.1)
    assert window["max_gap_deg"] == pytest.approx(180.0)


def _ring_sample(time, angles_deg, radius=0.7, extra=()):
    angles = np.radians(angles_deg)
    positions = np.vstack([np.column_stack([np.cos(angles), np.sin(angles)]) * radius, *extra])
    return dataclasses.replace(_sample(positions, positions), time=time)


def test_the_caged_fraction_counts_final_samples_with_every_gap_below_ninety_degrees():
    from ehgrn.metrics import compute_metrics

    square = [[0.7, 0.0], [0.0, 0.7], [-0.7, 0.0], [0.0, -0.7]]  # bearings exact in floats

    samples = [
        _ring_sample(0.0, [0, 72, 144, 216, 288]),  # caged, but before the final window
        dataclasses.replace(_sample(square, square), time=6.0),  # gaps of exactly 90 deg
        _ring_sample(7.0, [0, 72, 144, 216, 288]),  # caged
        # a gap of 144 deg: the robot at 288 deg is 2.0 m out, beyond 2 d_max = 1.8 m
        _ring_sample(8.0, [0, 72, 144, 216], extra=[[2.0 * np.cos(np.radians(288)),
                                                     2.0 * np.sin(np.radians(288))]]),
    ]  # fmt: skip
    metrics = compute_metrics(samples, "cage", 8.0, 0.5, 0.9, has_obstacles=False)
    assert metrics["caged_fraction"] == pytest.approx(1 / 3)


def test_a_sample_at_exactly_three_quarters_of_the_duration_is_in_the_final_window():
    from ehgrn.metrics import compute_metrics

    far = [[5.0, 0.0], [-5.0, 0.0]]
    samples = [
        _sample(far, far),  # at 2.5 s
        _ring_sample(6.0, [0, 180]),  # in the band
        dataclasses.replace(_sample(far, far), time=8.0),
    ]
    metrics = compute_metrics(samples, "window", 8.0, 0.5, 0.9, has_obstacles=False)
    assert metrics["entrapment_ratio"] == 0.5  # the samples at 6 s and 8 s


def test_a_wall_time_of_zero_gives_no_real_time_factor():
    from ehgrn.metrics import compute_metrics

    samples = [_ring_sample(2.0, [0, 180])]
    assert (
        compute_metrics(samples, "s", 2.0, 0.5, 0.9, False, wall_time=0.0)["real_time_factor"]
        is None
    )
    timed = compute_metrics(samples, "s", 2.0, 0.5, 0.9, False, wall_time=0.5)
    assert timed["real_time_factor"] == 4.0 and timed["wall_time"] == 0.5
