"""Benchmark a sweep's overhead, in one run: 20 short runs as ``ehgrn sweep --workers 2``
against the same 20 run one after another with ``ehgrn run`` (one process each).

    python tools/bench_sweep.py [--runs 20] [--workers 2] [--duration 4]

Both arms start from a fresh process and include everything a user waits for (imports,
model building, results files). Prints both wall times and their ratio (target <= 0.6 on
two cores), and checks that both arms computed the same metrics.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pyarrow.parquet as pq

SCENE = """
name = "bench-sweep"
duration = {duration}
seed = 0
[swarm]
count = 10
spawn = {{ center = [-4.0, -5.0], radius = 2.0 }}
[[targets]]
position = [0.0, 0.0]
"""
TIMING = ("wall_time", "real_time_factor")


def ehgrn(*arguments: str) -> None:
    subprocess.run([sys.executable, "-m", "ehgrn.cli", *arguments], check=True, capture_output=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=20)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--duration", type=float, default=4.0, help="scene duration (s)")
    options = parser.parse_args()
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        scene = folder / "scene.toml"
        scene.write_text(SCENE.format(duration=options.duration))
        sweep = folder / "sweep.toml"
        sweep.write_text(f'scenes = ["scene.toml"]\nseeds = {list(range(options.runs))}\n')

        started = time.perf_counter()
        for seed in range(options.runs):
            ehgrn("run", str(scene), "--set", f"seed={seed}", "--metrics", f"{folder}/{seed}.json")
        one_by_one = time.perf_counter() - started

        started = time.perf_counter()
        ehgrn("sweep", str(sweep), "--out", str(folder / "out"), "--workers", str(options.workers))
        swept = time.perf_counter() - started

        rows = {
            row["seed"]: row
            for row in pq.read_table(folder / "out" / "results.parquet").to_pylist()
        }
        same = all(
            rows[seed][key] == value
            for seed in range(options.runs)
            for key, value in json.loads((folder / f"{seed}.json").read_text()).items()
            if key not in (*TIMING, "scene")
        )
    print(
        f"{options.runs} runs of a {options.duration:g} s, 10-robot scene: one after another "
        f"with ehgrn run {one_by_one:.1f} s; ehgrn sweep on {options.workers} workers "
        f"{swept:.1f} s; ratio {swept / one_by_one:.2f} (target <= 0.6); same metrics: {same}"
    )


if __name__ == "__main__":
    main()
