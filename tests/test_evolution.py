import json
import os
import subprocess
import sys

import numpy as np
import pytest

from ehgrn.cli import main
from ehgrn.evolution.cmaes import EvolutionOptions, evolve, result_record
from ehgrn.evolution.environments import HELD_OUT_SET, TRAINING_SET
from ehgrn.evolution.objective import Objective
from ehgrn.jobs import evolve_job
from ehgrn.upper.genome import (
    LOWER_BOUNDS,
    UPPER_BOUNDS,
    genome_from_vector,
    load_genome,
    preset,
)
from ehgrn.upper.options import PatternRequirement, UpperLayerOptions

from .conftest import ROOT, start_cli, wait_for

SMALL = EvolutionOptions(generations=6, popsize=24, parents=12, seed=5, workers=1)


def test_a_short_run_improves_on_its_first_generation():
    state = evolve(SMALL)
    first = state.history[0]["best"]
    assert state.best_fitness < first
    assert [h["generation"] for h in state.history] == list(range(1, 7))


def test_every_evaluated_genome_is_decoded_within_bounds(monkeypatch):
    seen = []
    original = Objective.per_environment

    def spy(self, vectors):
        seen.append(np.array(vectors))
        return original(self, vectors)

    monkeypatch.setattr(Objective, "per_environment", spy)
    evolve(EvolutionOptions(generations=3, popsize=16, parents=8, seed=1, workers=1))
    evaluated = np.vstack(seen)
    assert len(evaluated) == 48
    assert np.all(evaluated >= LOWER_BOUNDS - 1e-12) and np.all(evaluated <= UPPER_BOUNDS + 1e-12)


@pytest.mark.slow  # three evolution runs
def test_same_seed_reproduces_and_another_seed_differs():
    first, second = evolve(SMALL), evolve(SMALL)
    other = evolve(EvolutionOptions(**{**SMALL.__dict__, "seed": 6}))
    assert np.array_equal(first.best_vector, second.best_vector)
    assert first.history == second.history
    assert not np.array_equal(first.best_vector, other.best_vector)


@pytest.mark.slow  # two evolution runs, one on a process pool
def test_two_workers_give_the_same_result_as_one():
    one = evolve(SMALL)
    two = evolve(EvolutionOptions(**{**SMALL.__dict__, "workers": 2}))
    assert np.array_equal(one.best_vector, two.best_vector)


@pytest.mark.slow  # three evolution runs
def test_an_interrupted_run_resumes_to_the_same_result(tmp_path):
    checkpoint = tmp_path / "run.checkpoint"
    whole = evolve(SMALL)

    class Stop(Exception):
        pass

    def stop_after_three(state):
        if state.generation == 3:
            raise Stop

    with pytest.raises(Stop):
        evolve(SMALL, checkpoint, on_generation=stop_after_three)
    assert json.loads(checkpoint.read_text())["generation"] == 3  # data, not a pickle
    resumed = evolve(SMALL, checkpoint, resume=True)
    assert resumed.generation == 6
    assert np.array_equal(resumed.best_vector, whole.best_vector)
    assert np.array_equal(resumed.strategy.mean, whole.strategy.mean)
    assert resumed.strategy.sigma == whole.strategy.sigma
    assert np.array_equal(resumed.strategy.C, whole.strategy.C)


#: The small run whose checkpoint the damage cases spoil (each in a folder of its own).
DAMAGED_RUN = ["evolve", "--generations", "2", "--popsize", "6", "--parents", "3", "--workers", "1"]


@pytest.fixture(scope="module")
def whole_checkpoint(tmp_path_factory) -> bytes:
    """The checkpoint of a finished two-generation run, evolved once for every damage case."""
    out = tmp_path_factory.mktemp("checkpoint") / "evolved.json"
    assert main([*DAMAGED_RUN, "--out", str(out)]) == 0
    return out.with_name("evolved.json.checkpoint").read_bytes()


@pytest.mark.parametrize(
    "damage",
    [
        lambda d: b"\x80\x04\x95" + d[3:],  # a pickle header
        lambda d: d[: len(d) // 2],
        lambda d: d.replace(b'"format_version": 1', b'"format_version": true'),
        lambda d: d.replace(b'"generation": 2', b'"generation": 5'),
        lambda d: d.replace(b'"popsize": 6', b'"popsize": -6'),
    ],
)
def test_a_damaged_checkpoint_is_refused_in_one_line(tmp_path, damage, capsys, whole_checkpoint):
    out = tmp_path / "evolved.json"
    arguments = [*DAMAGED_RUN, "--out", str(out)]
    checkpoint = tmp_path / "evolved.json.checkpoint"
    checkpoint.write_bytes(damage(whole_checkpoint))
    capsys.readouterr()
    assert main([*arguments[:2], "3", *arguments[3:], "--resume"]) == 2
    error = capsys.readouterr().err
    assert len(error.strip().splitlines()) == 1 and "checkpoint" in error
    assert not out.exists()


def test_saved_result_loads_back_with_the_same_fitness(tmp_path):
    out = tmp_path / "evolved.json"
    record = evolve_job(2, 8, 4, 5, out, workers=1)  # any genome: the file must give it back
    data = json.loads(out.read_text())
    assert {"genome", "fitness", "history", "settings", "training_set", "versions"} <= set(data)
    assert len(data["training_set"]) == len(TRAINING_SET)
    genome = load_genome(out)
    objective = Objective(TRAINING_SET, UpperLayerOptions(resolution=0.2), PatternRequirement())
    assert objective(np.array(data["vector"]))[0] == pytest.approx(record["fitness"])
    assert np.allclose(genome.theta, np.clip(data["vector"][:13], 0, UPPER_BOUNDS[:13]))


def test_result_record_names_the_versions_and_settings():
    import dataclasses

    import cma

    import ehgrn

    options = EvolutionOptions(generations=1, popsize=8, parents=4, workers=1)
    state = evolve(options)
    record = result_record(state, SMALL, command="ehgrn evolve --popsize 24")
    assert record["versions"]["ehgrn"] == ehgrn.__version__
    assert record["versions"]["cma"] == cma.__version__
    assert record["versions"]["numpy"] == np.__version__
    assert record["versions"]["python"].startswith(f"{sys.version_info[0]}.{sys.version_info[1]}")
    assert record["settings"] == dataclasses.asdict(SMALL)
    assert (
        record["fitness"] == state.best_fitness and record["vector"] == state.best_vector.tolist()
    )
    assert record["genome"] == genome_from_vector(state.best_vector).to_dict()
    assert record["generations_run"] == 1 and record["history"] == state.history
    assert record["command"] == "ehgrn evolve --popsize 24" and record["interrupted"] is False
    assert len(record["training_set"]) == len(TRAINING_SET)


@pytest.mark.slow  # CLI subprocesses
@pytest.mark.parametrize(
    ("content", "field"),
    [("{broken", "params"), ('{"genome": {"format_version": 1, "theta": [9.0]}}', "theta")],
)
def test_bad_parameter_file_in_a_scene_exits_2(tmp_path, content, field):
    params = tmp_path / "params.json"
    params.write_text(content)
    scene = tmp_path / "scene.toml"
    scene.write_text(
        f'name = "s"\nduration = 1.0\n[swarm]\ncount = 2\n'
        f"spawn = {{ center = [0.0, -5.0], radius = 1.0 }}\n"
        f'[[targets]]\nposition = [0.0, 0.0]\n[pattern]\nparams = "{params}"\n'
    )
    process = subprocess.run(
        [sys.executable, "-m", "ehgrn.cli", "run", str(scene)], capture_output=True, text=True
    )
    assert process.returncode == 2
    assert str(params) in process.stderr and field in process.stderr
    assert len(process.stderr.strip().splitlines()) == 1


@pytest.mark.slow  # a CLI subprocess
def test_out_of_bounds_theta_is_refused(tmp_path):
    data = {"genome": preset("paper").to_dict()}
    data["genome"]["theta"][7] = 2.5
    path = tmp_path / "oob.json"
    path.write_text(json.dumps(data))
    scene = ROOT / "scenes" / "single_target.toml"
    process = subprocess.run(
        [sys.executable, "-m", "ehgrn.cli", "pattern", str(scene), "--params", str(path)],
        capture_output=True,
        text=True,
    )
    assert process.returncode == 2
    assert "theta[7]" in process.stderr and "outside [0, 2]" in process.stderr


def test_default_is_at_least_as_fit_as_paper_on_most_held_out_environments():
    objective = Objective(HELD_OUT_SET, UpperLayerOptions(), PatternRequirement())
    scores = objective(np.vstack([preset("paper").to_vector(), preset("default").to_vector()]))
    per_environment = objective.per_environment(
        np.vstack([preset("paper").to_vector(), preset("default").to_vector()])
    )
    wins = np.sum(per_environment[1] <= per_environment[0])
    assert wins > len(HELD_OUT_SET) / 2
    assert scores[1] < scores[0]


def test_evolve_refuses_more_parents_than_offspring(capsys):
    from ehgrn.cli import main

    assert main(["evolve", "--popsize", "10", "--parents", "20"]) == 2
    assert "--parents" in capsys.readouterr().err


@pytest.mark.slow  # a CLI in a subprocess or a pool of workers
def test_ctrl_c_keeps_the_best_genome_and_the_run_resumes(tmp_path):
    import signal

    out = tmp_path / "evolved.json"
    checkpoint = tmp_path / "evolved.json.checkpoint"
    options = ["--popsize", "16", "--parents", "8", "--out", out]
    # two workers: Ctrl-C reaches them too, and none may print a traceback
    process = start_cli(
        "evolve", "--generations", "400", *options, "--workers", "2", new_session=True
    )
    wait_for(checkpoint.exists, process, "the first generation's checkpoint")
    os.killpg(process.pid, signal.SIGINT)  # as a terminal's Ctrl-C: the whole process group
    _, stderr = process.communicate(timeout=120)
    assert process.returncode == 130, stderr
    assert b"Traceback" not in stderr and len(stderr.decode().strip().splitlines()) == 1
    interrupted = json.loads(out.read_text())
    assert interrupted["interrupted"] and 1 <= interrupted["generations_run"] < 400
    load_genome(out)
    more = str(interrupted["generations_run"] + 2)
    resumed = subprocess.run(
        [sys.executable, "-m", "ehgrn.cli", "evolve", "--generations", more, *map(str, options)]
        + ["--workers", "2", "--resume"],
        capture_output=True,
        text=True,
    )
    assert resumed.returncode == 0, resumed.stderr
    final = json.loads(out.read_text())
    assert not final["interrupted"]
    assert final["generations_run"] == interrupted["generations_run"] + 2
    assert final["fitness"] <= interrupted["fitness"]
