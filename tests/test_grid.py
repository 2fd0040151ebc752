"""The upper layer's grid follows the scene: scale, per-cluster grids, the size limit,
degenerate fields, slot spacing and the NURBS evaluation."""

import numpy as np
import pytest

from ehgrn.errors import InputError
from ehgrn.metrics import MetricSample, compute_metrics
from ehgrn.scene import parse_scene
from ehgrn.upper.degenerate import clearing_radius
from ehgrn.upper.genome import preset
from ehgrn.upper.grid import MAX_CELLS, check_grid, target_clusters
from ehgrn.upper.nurbs import circular_arc, fit_curve, ordered_band
from ehgrn.upper.options import PatternRequirement, UpperLayerOptions
from ehgrn.upper.pattern import ClusterCache, generate_patterns
from ehgrn.upper.proteins import Grid, protein_field, protein_on_grid

PRESETS = ["default", "paper"]
SPAWN = "spawn = { center = [0.0, 0.0], radius = 1.0 }"


@pytest.mark.parametrize("name", PRESETS)
@pytest.mark.parametrize("band", [(0.3, 0.6), (2.0, 4.0), (6.0, 12.0)])
def test_the_band_forms_where_the_scene_asks(name, band):
    d_min, d_max = band
    requirement = PatternRequirement(d_min=d_min, d_max=d_max, d_obs_min=d_max)
    options = UpperLayerOptions(slot_spacing=0.05 * d_min)
    result = generate_patterns([[1.0, -2.0]], [], preset(name), 20, options, requirement)
    distances = np.hypot(*(result.candidate_points - [1.0, -2.0]).T)
    assert distances.min() >= d_min and distances.max() <= d_max
    slot_distances = np.hypot(*(result.slots - [1.0, -2.0]).T)
    assert np.all((slot_distances >= d_min) & (slot_distances <= d_max))


def test_the_cell_count_does_not_depend_on_the_scale():
    counts = {
        generate_patterns(
            [[0, 0]], [], preset("paper"), 5, requirement=PatternRequirement(s, 2 * s, 2 * s)
        ).grid.shape
        for s in (0.3, 2.0, 50.0)
    }
    assert len(counts) == 1


def test_targets_far_apart_get_one_small_grid_and_one_pattern_each():
    targets = [[0.0, 0.0], [1e5, 0.0], [0.0, 1e5], [1e5, 1e5]]
    result = generate_patterns(targets, [[5e4, 5e4]], preset("default"), 40)
    assert len(result.clusters) == 4
    assert all(c.grid.nx * c.grid.ny < 40_000 for c in result.clusters)
    assert sorted(p.targets.tolist() for p in result.patterns) == [[0], [1], [2], [3]]
    assert [len(p.slots) for p in result.patterns] == [10, 10, 10, 10]


def test_single_linkage_joins_a_chain_and_splits_far_groups():
    targets = np.array([[0.0, 0.0], [8.0, 0.0], [16.0, 0.0], [60.0, 0.0]])
    clusters = target_clusters(targets, 10.8)
    assert [c.tolist() for c in clusters] == [[0, 1, 2], [3]]


def test_a_cluster_too_large_for_the_grid_is_refused_before_the_run():
    lattice = np.array([[10.0 * i, 10.0 * j] for i in range(16) for j in range(16)])
    with pytest.raises(InputError, match=f"limit is {MAX_CELLS}"):
        check_grid(lattice[None], PatternRequirement(), source="lattice.toml")
    assert check_grid(lattice[None, :4], PatternRequirement()) < MAX_CELLS
    targets = "\n".join(f"[[targets]]\nposition = [{x}, {y}]" for x, y in lattice)
    text = f'name = "lattice"\nduration = 1.0\n[swarm]\ncount = 2\n{SPAWN}\n{targets}\n'
    with pytest.raises(InputError, match="lattice.toml: targets: .*limit is"):
        parse_scene(text, "lattice.toml")


def test_targets_whose_paths_gather_them_into_a_giant_cluster_are_refused():
    paths = "\n".join(
        f"[[targets]]\npath = [[0.0, {500.0 * i}, {500.0 * j}], [5.0, {10.0 * i}, {10.0 * j}]]"
        for i in range(16)
        for j in range(16)
    )
    text = f'name = "gather"\nduration = 10.0\n[swarm]\ncount = 2\n{SPAWN}\n{paths}\n'
    with pytest.raises(InputError, match="limit is"):
        parse_scene(text, "gather.toml")
    spread = text.replace("duration = 10.0", "duration = 1.0")
    assert parse_scene(spread, "gather.toml").robot_count == 2


@pytest.mark.parametrize("margin", [5.0, 7.0, 10.0, 14.0])
def test_a_target_half_a_metre_from_an_obstacle_gets_the_scene_ring(margin):
    requirement = PatternRequirement()
    options = UpperLayerOptions(margin=margin)
    result = generate_patterns([[0, 0]], [[0.5, 0]], preset("paper"), 20, options, requirement)
    assert result.clusters[0].degenerate and len(result.candidate_points) == 0
    (pattern,) = result.patterns
    # The ring clearing d_obs_min would need 4.5 m > d_max: the band's edge, opened.
    assert not pattern.closed
    assert np.hypot(*pattern.curve.samples.T) == pytest.approx(requirement.d_max, abs=1e-9)
    clearance = np.hypot(*(pattern.slots - [0.5, 0]).T)
    assert clearance.min() >= requirement.d_obs_min - 1e-6
    reference = generate_patterns(
        [[0, 0]], [[0.5, 0]], preset("paper"), 20, requirement=requirement
    )
    np.testing.assert_allclose(pattern.slots, reference.slots, atol=1e-9)


@pytest.mark.parametrize("name", PRESETS)
def test_a_target_on_an_obstacle_gets_a_closed_ring_at_the_clearing_radius(name):
    requirement = PatternRequirement(d_min=2.0, d_max=4.0, d_obs_min=4.0)
    result = generate_patterns([[1, 1]], [[1, 1]], preset(name), 20, requirement=requirement)
    assert result.clusters[0].degenerate
    (pattern,) = result.patterns
    assert pattern.closed
    assert np.hypot(*(pattern.slots - [1, 1]).T) == pytest.approx(4.0, abs=1e-9)


def test_clearing_radius_skips_every_blocked_interval():
    centre = np.zeros(2)
    assert clearing_radius(centre, 2.0, np.array([[0.5, 0.0]]), 1.0) == 2.0
    assert clearing_radius(centre, 2.0, np.array([[2.5, 0.0]]), 1.0) == 3.5
    assert clearing_radius(centre, 2.0, np.array([[2.5, 0.0], [0.0, 4.0]]), 1.0) == 5.0


@pytest.mark.parametrize("name", PRESETS)
def test_forty_robots_with_an_obstacle_a_metre_away_keep_their_spacing(name):
    spacing = 0.4
    options = UpperLayerOptions(slot_spacing=spacing)
    result = generate_patterns([[0, 0]], [[1.0, 0]], preset(name), 40, options)
    assert len(result.slots) == 40
    assert result.min_slot_spacing >= spacing
    packed = generate_patterns(
        [[0, 0]], [[1.0, 0]], preset(name), 40, UpperLayerOptions(slot_spacing=0.0)
    )
    assert packed.min_slot_spacing < spacing, "the obstacle's arc is too short for 40 robots"
    assert result.patterns[0].rings, "the surplus goes on outer rings"


def test_slots_of_two_rings_keep_the_spacing_on_a_figure_eight_band():
    options = UpperLayerOptions(slot_spacing=0.5)
    result = generate_patterns([[-1.5, 0], [1.5, 0]], [], preset("paper"), 80, options)
    assert len(result.slots) == 80 and result.min_slot_spacing >= 0.5


def _band_points():
    result = generate_patterns([[-1.5, 0], [1.5, 0]], [[0, 4.5]], preset("paper"), 20)
    return ordered_band(result.candidate_points, np.zeros(2), UpperLayerOptions())


@pytest.mark.parametrize("closed", [True, False])
def test_the_vectorised_curve_matches_geomdl(closed):
    ordered, _ = _band_points()
    curve = fit_curve(ordered, closed, UpperLayerOptions())
    reference = curve.to_geomdl()
    low, high = reference.domain
    parameters = np.linspace(0.0, 1.0, 57)
    expected = np.array(reference.evaluate_list((low + (high - low) * parameters).tolist()))
    np.testing.assert_allclose(curve.evaluate(parameters), expected[:, :2], atol=1e-9)
    if closed:
        np.testing.assert_allclose(curve.evaluate([0.0]), curve.evaluate([1.0]), atol=1e-12)


def test_a_rational_arc_is_an_exact_circle_and_matches_geomdl():
    arc = circular_arc(np.array([2.0, -1.0]), 3.0, 0.3, 4.0, 64)
    parameters = np.linspace(0.0, 1.0, 41)
    points = arc.evaluate(parameters)
    assert np.hypot(*(points - [2.0, -1.0]).T) == pytest.approx(3.0, abs=1e-12)
    expected = np.array(arc.to_geomdl().evaluate_list(parameters.tolist()))
    np.testing.assert_allclose(points, expected[:, :2], atol=1e-9)
    assert arc.length == pytest.approx(12.0, rel=1e-3)


def test_a_cluster_whose_inputs_stand_is_taken_from_the_cache():
    cache = ClusterCache()
    genome = preset("default")
    targets = [[0.0, 0.0], [40.0, 0.0]]
    first = generate_patterns(targets, [[4.5, 0.0]], genome, 20, cache=cache)
    assert (cache.hits, cache.misses) == (0, 2)
    moved = generate_patterns(targets, [[4.0, 0.5]], genome, 20, cache=cache)
    assert (cache.hits, cache.misses) == (1, 3)
    uncached = generate_patterns(targets, [[4.0, 0.5]], genome, 20)
    np.testing.assert_array_equal(moved.slots, uncached.slots)
    assert not np.array_equal(first.patterns[0].slots, moved.patterns[0].slots)


def _sample(time, slots):
    return MetricSample(
        time=time,
        positions=np.zeros((2, 2)),
        steering_to=np.zeros((2, 2)),
        active=np.ones(2, dtype=bool),
        target_positions=np.zeros((1, 2)),
        obstacle_positions=np.zeros((0, 2)),
        pattern_count=1,
        new_robot_contacts=0,
        max_speed_since_last=0.0,
        min_clearance_since_last=None,
        pattern_slots=slots,
    )


def test_min_slot_spacing_is_the_smallest_over_the_run_within_one_pattern():
    wide = (np.array([[0.0, 0.0], [1.0, 0.0]]), np.array([[1.2, 0.0], [3.0, 0.0]]))
    narrow = (np.array([[0.0, 0.0], [0.3, 0.4], [2.0, 0.0]]),)
    samples = [_sample(0.0, wide), _sample(0.1, None), _sample(0.2, narrow)]
    metrics = compute_metrics(samples, "s", 0.2, 2.0, 4.0, False)
    assert metrics["min_slot_spacing"] == pytest.approx(0.5)
    assert compute_metrics(samples[:2], "s", 0.2, 2.0, 4.0, False)["min_slot_spacing"] == 1.0
    assert compute_metrics([samples[1]], "s", 0.2, 2.0, 4.0, False)["min_slot_spacing"] is None


def test_separable_protein_on_a_grid_equals_the_per_cell_field():
    grid = Grid.covering(np.array([[-1.5, 0.0], [1.5, 2.0]]), 3.0, 0.25)
    sources = np.array([[-1.5, 0.0], [1.5, 2.0], [0.3, -0.7]])
    expected = protein_field(grid.cell_centres(), sources, 1.1)
    np.testing.assert_allclose(protein_on_grid(grid, sources, 1.1), expected, atol=1e-14)
    assert np.all(protein_on_grid(grid, np.zeros((0, 2)), 1.1) == 0)
