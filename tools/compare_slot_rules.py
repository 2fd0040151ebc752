"""Decentralised claims against the central assignment on the paper's scenes (docs/model.md).

Usage: python tools/compare_slot_rules.py [SCENE.toml | FOLDER ...] (default: every scene in
scenes/ that uses the paper profile; a folder: its *.toml, e.g. one written by ``ehgrn
family``). Prints a markdown table per scene and slot rule: largest gap, convergence time,
tracking error, entrapment, collisions and the closest obstacle approach; then, per rule, the
mean of each over the scenes and the largest gap's worst difference.

    python tools/compare_slot_rules.py --sweep DIR   # the same table from an ``ehgrn sweep``
                                                     # over "swarm.slot_rule" (no runs)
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
KEYS = (
    "max_gap_deg",
    "convergence_time",
    "tracking_error",
    "entrapment_ratio",
    "robot_collisions",
    "min_obstacle_clearance",
)


def run(scene) -> dict:
    metrics = MetricsObserver()
    Simulation(scene, observers=[metrics]).run()
    return metrics.metrics


def scenes(paths: list[str]) -> list[Path]:
    found = []
    for path in map(Path, paths or [str(ROOT / "scenes")]):
        found += sorted(path.glob("*.toml")) if path.is_dir() else [path]
    return found


def measured(paths: list[str]):
    """(scene name, rule, metrics) for each paper-profile scene and rule, run here."""
    for path in scenes(paths):
        scene = load_scene(path)
        if scene.profile == "paper":
            for rule in RULES:
                yield f"`{path.name}`", rule, run(replace(scene, slot_rule=rule))


def swept(folder: str):
    """The same from a finished ``ehgrn sweep`` with "swarm.slot_rule" in its grid."""
    from ehgrn.sweep.results import read_rows

    found = {(row["scene"], row["swarm.slot_rule"]): row for row in read_rows(folder)}
    for scene in sorted({scene for scene, _ in found}):
        if all((scene, rule) in found for rule in RULES):
            for rule in RULES:
                yield f"`{Path(scene).stem}`", rule, found[scene, rule]


def main(arguments: list[str]) -> None:
    print("| scene | rule | " + " | ".join(KEYS) + " |")
    print("|---|---|" + "---|" * len(KEYS))
    rows: dict[str, list[dict]] = {rule: [] for rule in RULES}
    source = swept(arguments[1]) if arguments[:1] == ["--sweep"] else measured(arguments)
    for name, rule, metrics in source:
        rows[rule].append(metrics)
        cells = ["-" if metrics.get(k) is None else f"{metrics[k]:.3g}" for k in KEYS]
        print(f"| {name} | {rule} | " + " | ".join(cells) + " |", flush=True)
    for rule, found in rows.items():
        means = []
        for key in KEYS:
            values = [m[key] for m in found if m.get(key) is not None]
            means.append(f"{sum(values) / len(values):.3g}" if values else "-")
        print(f"| mean of {len(found)} | {rule} | " + " | ".join(means) + " |")
    worse = [c["max_gap_deg"] - a["max_gap_deg"] for c, a in zip(*rows.values(), strict=True)]
    if worse:
        print(f"\nlargest gap, claims minus assignment: worst {max(worse):+.1f} deg")


if __name__ == "__main__":
    main(sys.argv[1:])
