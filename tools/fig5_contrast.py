"""The Fig. 5 table: adaptive pattern versus lower-layer-only avoidance during the obstacle's
passage, on the Fig. 4 scene (or another given scene).

    python tools/fig5_contrast.py [SCENE] [--markdown]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ehgrn.contrast import fig5_contrast, passage_window
from ehgrn.scene import load_scene

ROOT = Path(__file__).resolve().parents[1]
COLUMNS = [
    ("min_obstacle_clearance", "min clearance (m)"),
    ("tracking_error_mean", "mean tracking error (m)"),
    ("tracking_error_max", "max tracking error (m)"),
    ("max_gap_deg", "largest gap (deg)"),
    ("entrapment_ratio", "entrapment ratio"),
    ("robots_strayed", "robots > 0.5 m off slot"),
    ("obstacle_intrusion", "robots inside d_obs_min"),
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "scene", nargs="?", default=str(ROOT / "scenes" / "fig4_two_targets_moving_obstacle.toml")
    )
    arguments = parser.parse_args()
    scene = load_scene(arguments.scene)
    start, end = passage_window(scene)
    table = fig5_contrast(scene)
    print(f"{scene.name}: obstacle passage {start:.1f}-{end:.1f} s\n")
    print("| obstacle avoidance | " + " | ".join(title for _, title in COLUMNS) + " |")
    print("|---|" + "---|" * len(COLUMNS))
    for label, metrics in table.items():
        cells = [
            f"{metrics[key]:.3g}" if isinstance(metrics[key], float) else str(metrics[key])
            for key, _ in COLUMNS
        ]
        print(f"| {label} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
