"""Entrapment metrics (contract section 3), from the sampled state of a run.

One function serves ``ehgrn run --metrics`` and ``ehgrn metrics FILE.mcap``: both feed it
the same ``MetricSample`` rows. Definitions are in docs/metrics.md.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from ehgrn.geometry import pairwise_distances

CONVERGENCE_ERROR = 0.5  # m


@dataclass(frozen=True)
class MetricSample:
    """The part of a sample the metrics need (all that a log must keep)."""

    time: float
    positions: NDArray  # (N, 2)
    steering_to: NDArray  # (N, 2), NaN where none
    active: NDArray[np.bool_]
    target_positions: NDArray  # (T, 2)
    obstacle_positions: NDArray  # (O, 2)
    pattern_count: int
    new_robot_contacts: int
    max_speed_since_last: float
    min_clearance_since_last: float | None
    #: slots (m) of each held pattern, on samples after a regeneration (else None)
    pattern_slots: tuple[NDArray, ...] | None = None
    new_obstacle_contacts: int = 0


def entrapped_fraction(positions: NDArray, targets: NDArray, d_min: float, d_max: float) -> float:
    """Fraction of robots whose nearest target lies within [d_min, d_max] (m)."""
    nearest = pairwise_distances(positions, targets).min(axis=1)
    return float(np.mean((nearest >= d_min) & (nearest <= d_max)))


def largest_gaps(positions: NDArray, targets: NDArray, radius: float) -> NDArray:
    """Per target, the largest angular gap (deg) between robots within ``radius`` of it."""
    gaps = []
    for target in targets:
        offsets = positions - target
        near = np.hypot(offsets[:, 0], offsets[:, 1]) <= radius
        if near.sum() < 2:
            gaps.append(360.0)
            continue
        angles = np.sort(np.degrees(np.arctan2(offsets[near, 1], offsets[near, 0])))
        steps = np.diff(np.concatenate([angles, [angles[0] + 360.0]]))
        gaps.append(float(steps.max()))
    return np.array(gaps)


def min_slot_spacing(samples: Sequence[MetricSample]) -> float | None:
    """Over the run: smallest distance (m) between two slots of the same pattern (None if no
    pattern ever had two slots). A KD-tree per pattern, no slot x slot table."""
    spacings = [
        float(cKDTree(slots).query(slots, k=2)[0][:, 1].min())
        for sample in samples
        if sample.pattern_slots is not None
        for slots in sample.pattern_slots
        if len(slots) >= 2
    ]
    return min(spacings) if spacings else None


def tracking_error(sample: MetricSample) -> float:
    """Mean distance (m) of the active robots to the slots they steer to (NaN: none steer)."""
    steering = sample.active & np.all(np.isfinite(sample.steering_to), axis=1)
    if not steering.any():
        return float("nan")
    return float(
        np.mean(np.linalg.norm(sample.positions[steering] - sample.steering_to[steering], axis=1))
    )


#: Largest gap (deg) below which a target counts as caged (contract section 7).
CAGE_GAP = 90.0


def caged(sample: MetricSample, d_max: float) -> bool:
    """Whether, for every target, the largest angular gap between the robots within
    2 * d_max of it (as in ``max_gap_deg``) is below ``CAGE_GAP`` degrees."""
    gaps = largest_gaps(sample.positions, sample.target_positions, 2 * d_max)
    return bool(np.all(gaps < CAGE_GAP))


def sample_metrics(sample: MetricSample, d_min: float, d_max: float) -> dict:
    """The run's metrics at one sample, for plotting them over time (the ``/metrics``
    channel): the same functions as ``compute_metrics``, on this sample alone. A metric
    added later adds its per-sample value here. NaN becomes ``None`` (JSON has no NaN)."""
    gaps = largest_gaps(sample.positions, sample.target_positions, 2 * d_max)
    error = tracking_error(sample)
    return {
        "time": float(sample.time),
        "entrapment_ratio": entrapped_fraction(
            sample.positions, sample.target_positions, d_min, d_max
        ),
        "max_gap_deg": float(gaps.max()),
        "caged": bool(np.all(gaps < CAGE_GAP)),
        "tracking_error": error if np.isfinite(error) else None,
        "min_obstacle_clearance": sample.min_clearance_since_last,
        "pattern_count": int(sample.pattern_count),
        "robot_contacts": int(sample.new_robot_contacts),
        "max_speed": float(sample.max_speed_since_last),
        "min_slot_spacing": min_slot_spacing([sample]),
    }


def compute_metrics(
    samples: Sequence[MetricSample],
    scene_name: str,
    duration: float,
    d_min: float,
    d_max: float,
    has_obstacles: bool,
    wall_time: float | None = None,
    complete: bool = True,
) -> dict:
    """Every key of the contract's section 3, plus per-target gaps and time in band.

    A run cut short (``complete`` false, contract section 7) passes its simulated time as
    ``duration``: the final window is then the last quarter of what was simulated."""
    if not samples:
        raise ValueError("no samples to compute metrics from")
    times = np.array([s.time for s in samples])
    final = times >= duration * 0.75 - 1e-9
    if not final.any():
        final[-1] = True
    in_band = np.array(
        [entrapped_fraction(s.positions, s.target_positions, d_min, d_max) for s in samples]
    )
    errors = np.array([tracking_error(s) for s in samples])
    last = samples[-1]
    gaps = largest_gaps(last.positions, last.target_positions, 2 * d_max)
    below = np.isfinite(errors) & (errors < CONVERGENCE_ERROR)
    convergence = None
    if below[-1]:
        never_after = np.flatnonzero(~below)
        first = 0 if len(never_after) == 0 else never_after[-1] + 1
        convergence = float(times[first])
    clearances = [
        s.min_clearance_since_last for s in samples if s.min_clearance_since_last is not None
    ]
    metrics = {
        "scene": scene_name,
        "duration": float(duration),
        "robots": int(len(last.positions)),
        "entrapment_ratio": float(np.mean(in_band[final])),
        "max_gap_deg": float(gaps.max()),
        "pattern_count": int(last.pattern_count),
        "min_obstacle_clearance": (
            float(min(clearances)) if has_obstacles and clearances else None
        ),
        "robot_collisions": int(sum(s.new_robot_contacts for s in samples)),
        "obstacle_contacts": int(sum(s.new_obstacle_contacts for s in samples)),
        "max_speed": float(max(s.max_speed_since_last for s in samples)),
        "tracking_error": (
            float(np.nanmean(errors[final])) if np.isfinite(errors[final]).any() else None
        ),
        "convergence_time": convergence,
        "caged_fraction": float(
            np.mean(
                [
                    caged(s, d_max)
                    for s, last_window in zip(samples, final, strict=True)
                    if last_window
                ]
            )
        ),
        "min_slot_spacing": min_slot_spacing(samples),
        "gap_deg_per_target": [float(g) for g in gaps],
        "time_in_band": float(np.mean(in_band)),
        "samples": len(samples),
        "complete": bool(complete),
    }
    if wall_time is not None:
        metrics["wall_time"] = float(wall_time)
        metrics["real_time_factor"] = float(last.time / wall_time) if wall_time > 0 else None
    return metrics


def failed_criteria(metrics: dict, max_speed_cap: float) -> list[str]:
    """The success rule of contract section 6 (docs/metrics.md): the criteria a run's
    metrics miss; none means it succeeded."""
    failed = []
    if not metrics.get("complete", True):
        failed.append("incomplete")
    if metrics["entrapment_ratio"] < 0.85:
        failed.append("entrapment")
    if metrics["max_gap_deg"] > 90:
        failed.append("gap")
    clearance = metrics["min_obstacle_clearance"]
    if metrics.get("obstacle_contacts", 0) > 0 or (clearance is not None and clearance <= 0):
        failed.append("obstacle contact")
    if metrics["robot_collisions"] > 3 * metrics["robots"] / 20:
        failed.append("collisions")
    if metrics["max_speed"] > 1.025 * max_speed_cap:
        failed.append("speed")
    return failed


def intrusion(sample: MetricSample, d_obs_min: float) -> float:
    """Fraction of robots whose centre is nearer than ``d_obs_min`` (m) to an obstacle's."""
    if len(sample.obstacle_positions) == 0:
        return 0.0
    gaps = pairwise_distances(sample.positions, sample.obstacle_positions)
    return float(np.mean(gaps.min(axis=1) < d_obs_min))


def window_metrics(
    samples: Sequence[MetricSample],
    start: float,
    end: float,
    d_min: float,
    d_max: float,
    d_obs_min: float,
) -> dict:
    """Metrics over the samples with ``start <= time <= end`` (s), for comparing behaviours
    during an event such as an obstacle's passage: smallest obstacle clearance, mean and
    largest tracking error, largest gap seen at any instant, mean entrapment ratio, and how
    many robots strayed more than ``CONVERGENCE_ERROR`` from their slots at some instant,
    and the mean fraction of robots inside ``d_obs_min`` of an obstacle."""
    chosen = [s for s in samples if start - 1e-9 <= s.time <= end + 1e-9]
    if not chosen:
        raise ValueError(f"no samples between {start} and {end} s")
    errors = np.array([tracking_error(s) for s in chosen])
    clearances = [
        s.min_clearance_since_last for s in chosen if s.min_clearance_since_last is not None
    ]
    strayed = np.zeros(len(chosen[0].positions), dtype=bool)
    for s in chosen:
        distance = np.linalg.norm(s.positions - s.steering_to, axis=1)
        strayed |= np.nan_to_num(distance, nan=0.0) > CONVERGENCE_ERROR
    return {
        "start": start,
        "end": end,
        "min_obstacle_clearance": float(min(clearances)) if clearances else None,
        "tracking_error_mean": float(np.nanmean(errors)),
        "tracking_error_max": float(np.nanmax(errors)),
        "max_gap_deg": float(
            max(largest_gaps(s.positions, s.target_positions, 2 * d_max).max() for s in chosen)
        ),
        "entrapment_ratio": float(
            np.mean(
                [entrapped_fraction(s.positions, s.target_positions, d_min, d_max) for s in chosen]
            )
        ),
        "robots_strayed": int(strayed.sum()),
        "obstacle_intrusion": float(np.mean([intrusion(s, d_obs_min) for s in chosen])),
    }
