import json

import numpy as np
import pytest

from ehgrn.errors import InputError
from ehgrn.upper.genome import (
    LOWER_BOUNDS,
    N_PARAMETERS,
    UPPER_BOUNDS,
    Genome,
    decode,
    genome_from_vector,
    load_genome,
    preset,
    save_genome,
)


def test_there_are_26_parameters_with_the_papers_bounds():
    assert N_PARAMETERS == 26
    theta_upper = UPPER_BOUNDS[:13]
    assert theta_upper[[6, 7, 8, 12]].tolist() == [2, 2, 2, 2]
    assert np.all(np.delete(theta_upper, [6, 7, 8, 12]) == 1)
    assert np.all(UPPER_BOUNDS[13:] == 1) and np.all(LOWER_BOUNDS == 0)


def test_decoding_thresholds_discrete_genes_at_one_half_and_clips_to_bounds():
    vector = np.full(26, 0.49)
    vector[13] = 0.5
    vector[22] = 0.51
    vector[6] = 5.0
    theta, regulation, logic = decode(vector)
    assert regulation[0] == 1 and np.all(regulation[1:] == 0)
    assert logic[0] == 1 and np.all(logic[1:] == 0)
    assert theta[6] == 2.0


def test_decoding_is_vectorised_over_a_population():
    """Each row decodes as it would alone: clipped theta, genes 13-21 to t, 22-25 to c."""
    population = np.random.default_rng(1).uniform(-1, 3, size=(50, 26))
    theta, regulation, logic = decode(population)
    assert theta.shape == (50, 13) and regulation.shape == (50, 9) and logic.shape == (50, 4)
    assert np.array_equal(theta, np.clip(population[:, :13], 0, UPPER_BOUNDS[:13]))
    assert np.array_equal(regulation, (population[:, 13:22] >= 0.5).astype(int))
    assert np.array_equal(logic, (population[:, 22:] >= 0.5).astype(int))
    assert theta[theta > 1].size > 0 and np.any(theta == 0) and np.any(theta == 2)
    for row in (0, 17, 49):
        alone = decode(population[row])
        assert all(
            np.array_equal(a, b[row])
            for a, b in zip(alone, (theta, regulation, logic), strict=True)
        )


def test_vector_round_trip():
    genome = preset("paper")
    again = genome_from_vector(genome.to_vector())
    assert np.array_equal(again.theta, genome.theta)
    assert np.array_equal(again.regulation, genome.regulation)
    assert np.array_equal(again.logic, genome.logic)


def test_json_round_trip_keeps_every_value_and_extras(tmp_path):
    genome = Genome(np.linspace(0, 1, 13), np.arange(9) % 2, np.array([0, 1, 2, 0]))
    path = tmp_path / "g.json"
    save_genome(genome, path, fitness=0.25)
    loaded = load_genome(path)
    assert np.array_equal(loaded.theta, genome.theta)
    assert np.array_equal(loaded.logic, [0, 1, 2, 0])
    assert json.loads(path.read_text())["fitness"] == 0.25


def test_paper_preset_holds_the_published_theta():
    theta = preset("paper").theta
    assert theta[0] == pytest.approx(0.0891) and theta[12] == pytest.approx(1.4299)
    assert theta[4] == 0 and theta[5] == 0


@pytest.mark.parametrize(
    ("mutate", "field"),
    [
        (lambda d: d["genome"].__setitem__("theta", [0.1] * 12), "theta"),
        (lambda d: d["genome"]["theta"].__setitem__(6, 2.5), "theta[6]"),
        (lambda d: d["genome"]["theta"].__setitem__(0, -0.1), "theta[0]"),
        (lambda d: d["genome"]["regulation"].__setitem__(2, "sideways"), "regulation[2]"),
        (lambda d: d["genome"].__setitem__("format_version", 99), "format_version"),
    ],
)
def test_bad_parameter_files_name_the_field(tmp_path, mutate, field):
    data = {"genome": preset("paper").to_dict()}
    mutate(data)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(data))
    with pytest.raises(InputError) as caught:
        load_genome(path)
    assert caught.value.field == field and str(path) in str(caught.value)


def test_unreadable_parameter_file_is_an_input_error(tmp_path):
    path = tmp_path / "broken.json"
    path.write_text("{not json")
    with pytest.raises(InputError, match="not valid JSON"):
        load_genome(path)
