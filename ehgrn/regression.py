"""Golden metrics of the shipped scenes: which keys are kept, how far they may move, and the
envelope of one scene's runs on several floating-point paths."""

from __future__ import annotations

from collections.abc import Sequence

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


def golden_envelope(values: Sequence[float | None]) -> dict:
    """The lowest and highest of one key's values over runs of one scene (``None`` for both
    where no run has a value); ``sometimes_absent`` where some runs have one and some not."""
    numbers = [value for value in values if value is not None]
    envelope: dict = {
        "low": min(numbers) if numbers else None,
        "high": max(numbers) if numbers else None,
    }
    if numbers and len(numbers) < len(values):
        envelope["sometimes_absent"] = True
    return envelope


def within_envelope(key: str, value: float | None, envelope: dict) -> bool:
    """Whether ``value`` lies in ``envelope`` widened at each end by the key's tolerance
    (taken at that end)."""
    low, high = envelope["low"], envelope["high"]
    if value is None:
        return low is None or envelope.get("sometimes_absent", False)
    if low is None:
        return False
    nearest = min(max(value, low), high)
    return within_tolerance(key, value, nearest)
