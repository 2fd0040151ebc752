"""Robustness curves (issue 10): success rate and caged_fraction against packet loss,
latency and sensing noise, from the sweeps in sweeps/robustness/.

Usage: python tools/robustness_plot.py RUNS_DIR [--png docs/figures/robustness.png]
                                      [--baseline IDEAL_SWEEP_DIR]
RUNS_DIR holds one sweep output per axis (packet_loss/, latency/, sensing/), each from
``ehgrn sweep sweeps/robustness/AXIS.toml --out RUNS_DIR/AXIS`` (30 family scenes per
point). The zero point of every axis is the ideal run (packet_loss = 0, every other field
0): the packet-loss sweep's 0.0 rows, or with ``--baseline DIR`` the rows of an ideal sweep
(e.g. the whole family, ``ehgrn sweep sweeps/family.toml``) for the axis sweeps' scenes. A
run that failed with an error counts as a failure. Prints the table (with the success
rate's 95 % Wilson interval) and writes the figure (the interval as error bars).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from ehgrn.sweep.report import wilson_interval

AXES = {"packet_loss": "packet loss", "latency": "latency (s)", "sensing": "sensing noise (m)"}


def curve(folder: Path, axis: str, baseline: list[dict], loss: list[dict]) -> list[tuple]:
    """(value, success rate, mean caged_fraction, runs, 95 % interval) per point of ``axis``;
    ``loss``: the packet-loss rows (with the zero point)."""
    if axis == "packet_loss":
        rows = loss
    else:
        rows = pq.read_table(folder / axis / "results.parquet").to_pylist()
    column = f"noise.{axis}"
    points = {0.0: baseline} if axis != "packet_loss" else {}
    for row in rows:
        points.setdefault(float(row[column]), []).append(row)
    table = []
    for value in sorted(points):
        runs = points[value]
        caged = [r.get("caged_fraction") for r in runs]
        caged = [c for c in caged if c is not None and np.isfinite(c)]
        successes = sum(bool(r["success"]) for r in runs)
        table.append(
            (
                value,
                successes / len(runs),
                float(np.mean(caged)) if caged else float("nan"),
                len(runs),
                wilson_interval(successes, len(runs)),
            )
        )
    return table


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", type=Path)
    parser.add_argument("--png", type=Path, default=Path("docs/figures/robustness.png"))
    parser.add_argument("--baseline", type=Path, help="an ideal sweep's output: the zero point")
    arguments = parser.parse_args()
    loss = pq.read_table(arguments.runs / "packet_loss" / "results.parquet").to_pylist()
    if arguments.baseline is None:
        baseline = [row for row in loss if float(row["noise.packet_loss"]) == 0.0]
    else:
        scenes = {Path(row["scene"]).name for row in loss}
        ideal = pq.read_table(arguments.baseline / "results.parquet").to_pylist()
        baseline = [row for row in ideal if Path(row["scene"]).name in scenes]
        for row in baseline:
            row["noise.packet_loss"] = 0.0
        loss = baseline + loss
    curves = {axis: curve(arguments.runs, axis, baseline, loss) for axis in AXES}
    print("| axis | value | success rate (95 % interval) | caged_fraction (mean) | runs |")
    print("|---|---|---|---|---|")
    for axis, table in curves.items():
        for value, success, caged, runs, (low, high) in table:
            print(
                f"| {axis} | {value:g} | {success:.2f} ({low:.2f}-{high:.2f}) | {caged:.2f} "
                f"| {runs} |"
            )
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, panels = plt.subplots(1, 3, figsize=(11, 3.2), sharey=True)
    for panel, (axis, table) in zip(panels, curves.items(), strict=True):
        values = [t[0] for t in table]
        rates = np.array([t[1] for t in table])
        low, high = np.array([t[4] for t in table]).T
        panel.errorbar(
            values, rates, yerr=[rates - low, high - rates], fmt="o-", label="success rate"
        )
        panel.plot(values, [t[2] for t in table], "s--", label="caged_fraction")
        panel.set_xlabel(AXES[axis])
        panel.set_ylim(-0.05, 1.05)
        panel.grid(alpha=0.3)
    panels[0].set_ylabel("fraction")
    panels[0].legend(loc="lower left")
    figure.tight_layout()
    arguments.png.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(arguments.png, dpi=110)


if __name__ == "__main__":
    main()
