import numpy as np
import pytest

from ehgrn.upper.candidates import candidate_mask
from ehgrn.upper.clustering import cluster_candidates
from ehgrn.upper.genome import preset
from ehgrn.upper.nurbs import fit_curve, ordered_band
from ehgrn.upper.options import PatternRequirement, UpperLayerOptions
from ehgrn.upper.pattern import generate_patterns
from ehgrn.upper.proteins import Grid
from ehgrn.upper.slots import share_slots

PAPER = preset("paper")


def test_two_targets_three_metres_apart_make_one_closed_pattern():
    result = generate_patterns([[-1.5, 0], [1.5, 0]], [], PAPER, 20)
    assert len(result.patterns) == 1
    assert result.patterns[0].closed
    assert sorted(result.patterns[0].targets.tolist()) == [0, 1]


def test_two_targets_sixteen_metres_apart_make_two_patterns_sharing_the_swarm():
    result = generate_patterns([[-8, 0], [8, 0]], [], PAPER, 20)
    assert len(result.patterns) == 2
    assert [len(p.slots) for p in result.patterns] == [10, 10]
    owners = sorted(p.targets.tolist() for p in result.patterns)
    assert owners == [[0], [1]]


@pytest.mark.parametrize("count", [3, 4, 8])
def test_every_far_apart_target_gets_its_own_pattern(count):
    targets = [[12.0 * (i % 4), 12.0 * (i // 4)] for i in range(count)]
    result = generate_patterns(targets, [], PAPER, 24)
    assert len(result.patterns) == count
    assert sorted(p.targets.tolist() for p in result.patterns) == [[i] for i in range(count)]


@pytest.mark.parametrize("separation", [0.0, 3.0, 6.0, 8.0])
def test_one_connected_band_is_never_cut_in_two(separation):
    result = generate_patterns([[-separation / 2, 0], [separation / 2, 0]], [], PAPER, 20)
    assert len(result.patterns) == 1


def test_an_obstacle_cutting_the_band_opens_the_curve_on_its_side():
    result = generate_patterns([[0, 0]], [[4.5, 0]], PAPER, 20)
    assert len(result.patterns) == 1
    pattern = result.patterns[0]
    assert not pattern.closed
    angles = np.degrees(np.arctan2(pattern.slots[:, 1], pattern.slots[:, 0]))
    assert np.all(np.abs(angles) > 30), "no slot may face the obstacle"


def test_curve_passes_within_one_cell_of_the_candidate_band():
    result = generate_patterns([[-1.5, 0], [1.5, 0]], [[0, 6]], PAPER, 20)
    cell = UpperLayerOptions().resolution
    for pattern in result.patterns:
        gaps = np.min(
            np.linalg.norm(pattern.curve.samples[:, None] - result.candidate_points[None], axis=2),
            axis=1,
        )
        assert gaps.max() <= cell * np.sqrt(2) + 1e-9


@pytest.mark.parametrize("swarm_size", [1, 7, 20, 33])
def test_slot_count_equals_swarm_size(swarm_size):
    result = generate_patterns([[-8, 0], [8, 0], [0, 12]], [], PAPER, swarm_size)
    assert len(result.slots) == swarm_size


def test_slots_are_evenly_spaced_on_a_closed_curve():
    slots = generate_patterns([[0, 0]], [], PAPER, 20).slots
    spacing = np.linalg.norm(slots - np.roll(slots, 1, axis=0), axis=1)
    assert spacing.max() / spacing.min() < 1.1


def test_share_slots_is_proportional_to_length():
    assert share_slots(np.array([10.0, 10.0]), 20).tolist() == [10, 10]
    assert share_slots(np.array([30.0, 10.0]), 20).tolist() == [15, 5]
    assert share_slots(np.array([100.0, 1.0]), 5).tolist() == [4, 1]
    assert share_slots(np.array([1.0, 1.0, 1.0]), 2).sum() == 2


def test_a_flat_field_has_no_candidate_and_gives_the_scene_ring():
    assert not candidate_mask(np.full(100, 0.3), 0.9).any()
    flat = UpperLayerOptions(slope=0.0)  # every sigmoid is 1/2 everywhere
    result = generate_patterns([[0, 0]], [], PAPER, 20, options=flat)
    assert len(result.candidate_points) == 0 and result.fitness == 3.0
    assert result.clusters[0].degenerate
    (pattern,) = result.patterns
    assert pattern.closed and len(pattern.slots) == 20
    assert np.hypot(*pattern.slots.T) == pytest.approx(PatternRequirement().d_min, abs=1e-6)


def test_a_single_candidate_point_gives_no_curve_and_no_crash():
    point = np.array([[1.0, 2.0]])
    labels = cluster_candidates(point, np.array([1]), 3, 0.3, 400)
    assert labels.tolist() == [0]
    ordered, _ = ordered_band(point, np.zeros(2), UpperLayerOptions())
    assert fit_curve(ordered, True, UpperLayerOptions()) is None


def test_a_handful_of_candidates_still_gives_a_full_set_of_slots():
    options = UpperLayerOptions(candidate_fraction=1.0)
    result = generate_patterns([[0, 0]], [], PAPER, 20, options=options)
    assert 1 <= len(result.candidate_points) <= 16
    assert len(result.slots) == 20
    assert np.ptp(np.linalg.norm(result.slots, axis=1)) < 1.0, "the slots ring the target"


def test_target_outside_a_given_grid_is_refused():
    grid = Grid(0.0, 0.0, 0.1, 50, 50)
    with pytest.raises(ValueError, match="outside"):
        generate_patterns([[20.0, 20.0]], [], PAPER, 10, grid=grid)


def test_non_finite_target_is_refused():
    with pytest.raises(ValueError, match="finite"):
        generate_patterns([[np.nan, 0.0]], [], PAPER, 10)
