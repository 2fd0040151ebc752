"""The pattern record written as JSON (``PatternField.to_dict``): every field read back
against the pattern it describes."""

import dataclasses
import json

import numpy as np
import pytest

from ehgrn.upper.genome import preset
from ehgrn.upper.options import UpperLayerOptions
from ehgrn.upper.pattern import generate_patterns


@pytest.fixture(scope="module")
def field():
    """Two targets 16 m apart (two patterns, the first opened by an obstacle near it), 60
    robots 1 m apart: both patterns need further rings."""
    targets = np.array([[0.0, 0.0], [16.0, 0.0]])
    options = dataclasses.replace(UpperLayerOptions(), slot_spacing=1.0)
    return generate_patterns(targets, np.array([[0.0, 5.0]]), preset("paper"), 60, options)


def test_the_record_holds_every_pattern_as_generated(field):
    record = json.loads(json.dumps(field.to_dict()))  # plain JSON types only
    assert len(record["patterns"]) == len(field.patterns) == 2
    for written, pattern in zip(record["patterns"], field.patterns, strict=True):
        assert written["closed"] == pattern.closed
        assert written["targets"] == pattern.targets.tolist()
        assert np.allclose(written["points"], pattern.curve.samples, atol=1e-4)
        assert np.allclose(written["slots"], pattern.slots, atol=1e-4)
        assert written["length"] == pytest.approx(pattern.curve.length, abs=1e-4)
        assert len(written["rings"]) == len(pattern.rings) > 0
        for ring, curve in zip(written["rings"], pattern.rings, strict=True):
            assert np.allclose(ring, curve.samples, atol=1e-4)
        assert written["min_slot_spacing"] == pattern.min_slot_spacing
    assert sorted(t for p in record["patterns"] for t in p["targets"]) == [0, 1]
    assert sorted(p["closed"] for p in record["patterns"]) == [False, True]
    assert record["candidate_points"] == len(field.candidate_points) > 0
    assert record["fitness"] == field.fitness and np.isfinite(record["fitness"])
    assert record["elapsed_ms"] == field.elapsed_ms > 0
    assert record["min_slot_spacing"] == field.min_slot_spacing


def test_the_record_holds_every_clusters_grid(field):
    record = field.to_dict()
    assert len(record["clusters"]) == len(field.clusters) == 2
    for written, cluster in zip(record["clusters"], field.clusters, strict=True):
        grid = cluster.grid
        assert (written["x0"], written["y0"], written["resolution"]) == (
            grid.x0,
            grid.y0,
            grid.resolution,
        )
        assert (written["nx"], written["ny"]) == (grid.nx, grid.ny)
        assert written["targets"] == cluster.targets.tolist()
        assert written["degenerate"] is cluster.degenerate
    assert record["grid"] == record["clusters"][0]
    # the clusters hold the targets in order, one each
    assert [c["targets"] for c in record["clusters"]] == [[0], [1]]
