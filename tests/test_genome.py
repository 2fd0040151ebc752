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
    resolve_genome,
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


def test_parameter_files_name_their_regulations_and_logics_in_lower_case(tmp_path):
    genome = Genome(np.linspace(0, 1, 13), np.arange(9) % 2, np.array([0, 1, 2, 0]))
    data = genome.to_dict()
    assert data["regulation"][:2] == ["positive", "negative"]
    assert data["logic"] == ["and", "or", "xor", "and"]


def test_the_continuous_encoding_lies_within_the_bounds_and_refuses_xor():
    """to_vector is CMA-ES's starting point: inside the bounds, and decoded back unchanged;
    XOR has no continuous code (the paper evolves AND/OR only)."""
    genome = Genome(np.linspace(0, 1, 13), np.arange(9) % 2, np.array([0, 1, 1, 0]))
    vector = genome.to_vector()
    assert np.all(vector >= LOWER_BOUNDS) and np.all(vector <= UPPER_BOUNDS)
    assert vector[13:15].tolist() == [0.25, 0.75]
    assert vector[22:].tolist() == [0.25, 0.75, 0.75, 0.25]
    with pytest.raises(ValueError, match="^XOR gates have no place"):
        Genome(np.zeros(13), np.zeros(9), np.array([0, 2, 0, 0])).to_vector()


def test_decoding_gives_float_thresholds_and_integer_genes_with_one_half_included():
    vector = [0] * 13 + [0, 1] * 4 + [1] + [1, 0, 0, 0]
    vector[24] = 0.5
    theta, regulation, logic = decode(vector)
    assert theta.dtype == np.float64 and regulation.dtype == logic.dtype == np.int64
    assert logic.tolist() == [1, 0, 1, 0]
    assert decode(np.array(vector))[0].dtype == np.float64


def test_missing_and_malformed_parameter_files_name_the_file_and_the_params_field(tmp_path):
    missing = tmp_path / "nowhere.json"
    with pytest.raises(InputError) as caught:
        load_genome(missing)
    assert caught.value.field == "params" and str(caught.value).startswith(f"{missing}: ")
    broken = tmp_path / "broken.json"
    broken.write_text("{not json")
    with pytest.raises(InputError) as caught:
        load_genome(broken)
    assert caught.value.field == "params" and str(caught.value).startswith(f"{broken}: ")


def test_a_preset_or_a_file_resolves_and_anything_else_is_refused(tmp_path):
    assert np.array_equal(resolve_genome("paper").theta, preset("paper").theta)
    path = tmp_path / "mine.json"
    save_genome(preset("paper"), path)
    assert np.array_equal(resolve_genome(str(path)).theta, preset("paper").theta)
    with pytest.raises(InputError) as caught:
        resolve_genome("nope", "scene.toml", "pattern.params")
    assert caught.value.field == "pattern.params" and "neither a preset" in caught.value.problem
    assert str(caught.value).startswith("scene.toml: ")
    with pytest.raises(KeyError):
        preset("nope")


def test_options_carry_their_default_and_description():
    import dataclasses

    from ehgrn.upper.options import describe, option

    @dataclasses.dataclass(frozen=True)
    class Settings:
        length: float = option(1.5, "a length (m)")

    assert Settings().length == 1.5
    assert describe(Settings) == {"length": "a length (m)"}


@pytest.mark.parametrize(
    ("data", "field", "problem"),
    [
        ([1, 2], "genome", "must be a JSON object"),
        ({"format_version": 2}, "format_version", "must be 1, got 2"),
        (
            {**preset("paper").to_dict(), "logic": ["and", "or"]},
            "logic",
            "must be a list of 4 entries",
        ),
        (
            {**preset("paper").to_dict(), "logic": "and"},
            "logic",
            "must be a list of 4 entries",
        ),
        (
            {**preset("paper").to_dict(), "logic": ["and", "or", "and", 7]},
            "logic[3]",
            "must be one of and, or, xor, got 7",
        ),
        (
            {**preset("paper").to_dict(), "regulation": [True] + ["positive"] * 8},
            "regulation[0]",
            "must be one of positive, negative, got True",
        ),
    ],
)
def test_parameter_errors_name_the_source_field_and_problem_exactly(data, field, problem):
    from ehgrn.upper.genome import genome_from_dict

    with pytest.raises(InputError) as caught:
        genome_from_dict(data, "p.json")
    assert (caught.value.source, caught.value.field, caught.value.problem) == (
        "p.json",
        field,
        problem,
    )


def test_integer_codes_are_accepted_for_regulations_and_logics():
    from ehgrn.upper.genome import genome_from_dict

    data = {**preset("paper").to_dict(), "regulation": [0, 1] * 4 + [1], "logic": [1, 0, 2, 0]}
    genome = genome_from_dict(data, "p.json")
    assert genome.regulation.tolist() == [0, 1] * 4 + [1] and genome.logic.tolist() == [1, 0, 2, 0]
