"""Benchmark pacing: a 10 s scene run with ``--pace 1`` (and the live view) should take 10 s.

    python tools/bench_pace.py [--pace F] [--repeats N]

Runs the Fig. 4 scene cut to 10 s of sim time with the live view on a free local port and
the given pace (default 1), and once unpaced for comparison. Prints the loop's wall time
(the ``wall_time`` metric: first sample to last), its ratio to duration / pace (the target
is 1 +- 0.05), and the unpaced wall time. A run slower than the pace cannot be held, so the
unpaced run shows the headroom.
"""

from __future__ import annotations

import argparse
import socket
import tempfile
from pathlib import Path

from ehgrn.jobs import run_job

SCENE = Path(__file__).resolve().parents[1] / "scenes" / "fig4_two_targets_moving_obstacle.toml"
DURATION = 10.0  # s of sim time


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pace", type=float, default=1.0)
    parser.add_argument("--repeats", type=int, default=3)
    arguments = parser.parse_args()
    text = SCENE.read_text()
    duration_line = next(line for line in text.splitlines() if line.startswith("duration"))
    with tempfile.TemporaryDirectory() as folder:
        scene = Path(folder) / "ten_seconds.toml"
        scene.write_text(text.replace(duration_line, f"duration = {DURATION}"))
        unpaced = run_job(scene)["wall_time"]
        target = DURATION / arguments.pace
        for repeat in range(arguments.repeats):
            wall = run_job(scene, live=f"127.0.0.1:{free_port()}", pace=arguments.pace)["wall_time"]
            print(
                f"run {repeat + 1}: {DURATION:g} s of sim time at pace {arguments.pace:g} "
                f"with --live: {wall:.3f} s wall, {wall / target:.4f} x the target {target:g} s"
            )
    print(f"unpaced: {unpaced:.3f} s wall ({DURATION / unpaced:.1f} x real time)")


if __name__ == "__main__":
    main()
