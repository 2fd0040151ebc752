"""Rewrite tests/golden/metrics.json from fresh runs of every shipped scene, once on each of
numpy's SIMD paths that this machine has.

    python tools/update_goldens.py [--jobs 2] [--paths]

numpy picks its vector code for exp, sin, sqrt and friends at import from the CPU's features
(``numpy.show_runtime()``), and those paths differ in the last bits; a swarm amplifies such
bits into other runs (Fig. 5a converges at 18.7 s on AVX2 and at 24.3 s on AVX-512). Each
key's golden is therefore the envelope (lowest, highest) of the runs over every path found
here: the highest first, then with the top one switched off (``NPY_DISABLE_CPU_FEATURES``),
down to numpy's baseline. A golden value changes only in a commit whose message says why.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from ehgrn.regression import GOLDEN_TOLERANCES, golden_envelope, golden_view

ROOT = Path(__file__).resolve().parents[1]
SCENES = sorted((ROOT / "scenes").glob("*.toml"))


def simd_paths() -> list[list[str]]:
    """For each SIMD path, the dispatch targets to switch off to reach it: none first, then
    the found targets from the top down, to numpy's baseline."""
    try:
        from numpy._core._multiarray_umath import __cpu_dispatch__, __cpu_features__
    except ImportError:  # numpy < 2
        from numpy.core._multiarray_umath import __cpu_dispatch__, __cpu_features__

    found = [target for target in __cpu_dispatch__ if __cpu_features__.get(target)]
    return [found[len(found) - off :] for off in range(len(found) + 1)]


def run_on_path(disabled: list[str]) -> dict:
    """Every scene's golden view, from a child process on that SIMD path."""
    environment = dict(os.environ, NPY_DISABLE_CPU_FEATURES=" ".join(disabled))
    child = subprocess.run(
        [sys.executable, __file__, "--one-path"], env=environment, capture_output=True, text=True
    )
    if child.returncode != 0:
        raise SystemExit(
            f"update_goldens: the run with {' '.join(disabled) or 'nothing'} switched off "
            f"failed:\n{child.stderr}"
        )
    return json.loads(child.stdout)


def one_path() -> None:
    from ehgrn.jobs import run_job

    print(json.dumps({scene.stem: golden_view(run_job(scene)) for scene in SCENES}))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2, help="paths run at once")
    parser.add_argument(
        "--paths", action="store_true", help="print the paths' switched-off targets, run none"
    )
    parser.add_argument("--one-path", action="store_true", help=argparse.SUPPRESS)
    arguments = parser.parse_args()
    if arguments.one_path:
        one_path()
        return
    paths = simd_paths()
    if arguments.paths:
        print(json.dumps(paths))
        return
    with ThreadPoolExecutor(arguments.jobs) as pool:
        runs = list(pool.map(run_on_path, paths))
    for disabled, run in zip(paths, runs, strict=True):
        print("switched off:", " ".join(disabled) or "nothing", flush=True)
        for scene, view in run.items():
            print(f"  {scene}: {view}")
    goldens = {
        scene.stem: {
            key: golden_envelope([run[scene.stem][key] for run in runs])
            for key in GOLDEN_TOLERANCES
        }
        for scene in SCENES
    }
    path = ROOT / "tests" / "golden" / "metrics.json"
    path.write_text(json.dumps(goldens, indent=2, sort_keys=True) + "\n")


if __name__ == "__main__":
    main()
