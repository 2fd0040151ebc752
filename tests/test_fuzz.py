"""Fuzzing the command line (issue 13): every invalid case exits 2 with one stderr line, leaves
no output and answers within its time limit; damaged and cut logs are read as far as they go.

The cases live in ``tests/fuzz_cases.py``. A fixed seeded sample of the scene mutants runs in
CI; ``-m slow`` runs every mutant. ``python tools/fuzz_report.py`` counts them per group.
"""

import pytest

from .fuzz_cases import all_cases, all_scene_cases, make_source_log, run_case

SAMPLE = 40  # scene mutants in the fast set (of several hundred)

FAST = [case for case in all_cases(sample=SAMPLE, seed=13)]
FULL_SCENES = all_scene_cases()


@pytest.fixture(scope="module")
def source_log(tmp_path_factory):
    return make_source_log(tmp_path_factory.mktemp("fuzz") / "source.mcap")


@pytest.mark.parametrize("case", FAST, ids=[f"{c.group}: {c.name}" for c in FAST])
def test_fuzz_case_meets_the_contract(case, tmp_path, source_log):
    assert run_case(case, tmp_path, source_log) is None


@pytest.mark.slow
@pytest.mark.parametrize("case", FULL_SCENES, ids=[c.name for c in FULL_SCENES])
def test_every_scene_mutant_is_refused(case, tmp_path, source_log):
    assert run_case(case, tmp_path, source_log) is None
