"""Where ``resolve_genome`` looks for a parameter file (its docstring's rule): a relative
path of a scene file is read beside the scene, else from the current directory; a scene
that is not a file (text with a made-up name) reads it from the current directory."""

import numpy as np
import pytest

from ehgrn.errors import InputError
from ehgrn.upper.genome import preset, resolve_genome, save_genome


@pytest.fixture
def two_folders(tmp_path, monkeypatch):
    """``scenes/g.json`` holds the paper's genome, ``./g.json`` (the cwd) the default one."""
    scenes = tmp_path / "scenes"
    scenes.mkdir()
    save_genome(preset("paper"), scenes / "g.json")
    save_genome(preset("default"), tmp_path / "g.json")
    (scenes / "s.toml").write_text('name = "s"\n')
    monkeypatch.chdir(tmp_path)
    assert not np.array_equal(preset("paper").theta, preset("default").theta)
    return scenes


def test_a_relative_path_of_a_scene_file_is_read_beside_the_scene(two_folders):
    genome = resolve_genome("g.json", str(two_folders / "s.toml"))
    assert np.array_equal(genome.theta, preset("paper").theta)


def test_a_relative_path_missing_beside_the_scene_is_read_from_the_current_folder(two_folders):
    (two_folders / "g.json").unlink()
    genome = resolve_genome("g.json", str(two_folders / "s.toml"))
    assert np.array_equal(genome.theta, preset("default").theta)


def test_a_scene_that_is_no_file_reads_a_relative_path_from_the_current_folder(two_folders):
    genome = resolve_genome("g.json", str(two_folders / "not-written.toml"))
    assert np.array_equal(genome.theta, preset("default").theta)


def test_an_absolute_path_is_read_as_it_is(two_folders, tmp_path):
    genome = resolve_genome(str(tmp_path / "g.json"), str(two_folders / "s.toml"))
    assert np.array_equal(genome.theta, preset("default").theta)


def test_a_spec_that_is_neither_names_the_presets_and_by_default_the_scene():
    with pytest.raises(InputError) as caught:
        resolve_genome("nope.json")
    assert str(caught.value) == (
        "<scene>: params: nope.json is neither a preset (default, paper) nor a file"
    )
