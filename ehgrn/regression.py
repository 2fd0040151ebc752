"""Golden metrics of the shipped scenes: which keys are kept, and how far they may move."""

from __future__ import annotations

#: key -> (absolute tolerance, relative tolerance); a golden value may move by the larger.
GOLDEN_TOLERANCES: dict[str, tuple[float, float]] = {
    "entrapment_ratio": (0.03, 0.0),
    "max_gap_deg": (8.0, 0.15),
    "pattern_count": (0.0, 0.0),
    "min_obstacle_clearance": (0.25, 0.15),
    "robot_collisions": (0.0, 0.0),
    "tracking_error": (0.05, 0.5),
    "convergence_time": (3.0, 0.15),
    "time_in_band": (0.05, 0.0),
}


def golden_view(metrics: dict) -> dict:
    return {key: metrics.get(key) for key in GOLDEN_TOLERANCES}


def within_tolerance(key: str, value: float | None, golden: float | None) -> bool:
    if value is None or golden is None:
        return value is None and golden is None
    absolute, relative = GOLDEN_TOLERANCES[key]
    return abs(value - golden) <= max(absolute, relative * abs(golden))
