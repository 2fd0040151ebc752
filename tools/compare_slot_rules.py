"""Decentralised claims against the central assignment on the paper's scenes (docs/model.md).

Usage: python tools/compare_slot_rules.py [SCENE.toml ...] (default: every scene in scenes/
that uses the paper profile). Prints a markdown table: largest gap, convergence time,
tracking error and entrapment per scene and slot rule.
"""

from __future__ import annotations

import sys
from dataclasses import replace
from pathlib import Path

from ehgrn.observers.metrics_observer import MetricsObserver
from ehgrn.scene import load_scene
from ehgrn.sim.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]
RULES = ("claims", "assignment")
KEYS = ("max_gap_deg", "convergence_time", "tracking_error", "entrapment_ratio")


def run(scene) -> dict:
    metrics = MetricsObserver()
    Simulation(scene, observers=[metrics]).run()
    return metrics.metrics


def main(paths: list[str]) -> None:
    paths = paths or [str(p) for p in sorted((ROOT / "scenes").glob("*.toml"))]
    print("| scene | rule | " + " | ".join(KEYS) + " |")
    print("|---|---|" + "---|" * len(KEYS))
    for path in paths:
        scene = load_scene(path)
        if scene.profile != "paper":
            continue
        for rule in RULES:
            metrics = run(replace(scene, slot_rule=rule))
            cells = ["-" if metrics[k] is None else f"{metrics[k]:.3g}" for k in KEYS]
            print(f"| `{Path(path).name}` | {rule} | " + " | ".join(cells) + " |", flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
