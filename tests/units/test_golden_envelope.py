"""The golden envelope: one key's lowest and highest value over runs of a scene on several
floating-point paths, widened at each end by the key's tolerance."""

import pytest

from ehgrn.regression import golden_envelope, within_envelope


def test_the_envelope_spans_the_runs_and_notes_a_missing_value():
    assert golden_envelope([18.7, 24.3, 18.4]) == {"low": 18.4, "high": 24.3}
    assert golden_envelope([None, None]) == {"low": None, "high": None}
    assert golden_envelope([None, 3.0]) == {"low": 3.0, "high": 3.0, "sometimes_absent": True}


@pytest.mark.parametrize(
    ("value", "inside"),
    [
        (21.0, True),  # between the runs
        (18.4 - 3.0 + 1e-9, True),  # the absolute tolerance (3 s) below the lowest run
        (18.4 - 3.0 - 1e-6, False),
        (24.3 * 1.15 - 1e-9, True),  # the relative tolerance (15 %) above the highest run
        (24.3 * 1.15 + 1e-6, False),
        (None, False),  # every run converged
    ],
)
def test_a_value_is_inside_within_the_tolerance_taken_at_the_nearer_end(value, inside):
    envelope = golden_envelope([18.7, 24.3, 18.4])
    assert within_envelope("convergence_time", value, envelope) is inside


def test_a_missing_value_passes_only_where_a_run_had_none():
    assert within_envelope("convergence_time", None, golden_envelope([None, 20.0]))
    assert within_envelope("convergence_time", None, golden_envelope([None]))
    assert not within_envelope("convergence_time", 20.0, golden_envelope([None]))
    assert within_envelope("convergence_time", 20.0, golden_envelope([None, 20.0]))


def test_an_exact_key_admits_only_the_runs_values():
    envelope = golden_envelope([0, 0])
    assert within_envelope("robot_collisions", 0, envelope)
    assert not within_envelope("robot_collisions", 1, envelope)
