"""The metrics table of every shipped scene, from real runs (the README's table).

python tools/scene_table.py
"""

from __future__ import annotations

from pathlib import Path

from ehgrn.jobs import run_job

ROOT = Path(__file__).resolve().parents[1]
COLUMNS = (
    ("robots", "robots", "{}"),
    ("duration", "s", "{:g}"),
    ("entrapment_ratio", "entrapment", "{:.3f}"),
    ("max_gap_deg", "max gap (deg)", "{:.1f}"),
    ("pattern_count", "patterns", "{}"),
    ("min_obstacle_clearance", "min clearance (m)", "{:.2f}"),
    ("robot_collisions", "collisions", "{}"),
    ("max_speed", "max speed (m/s)", "{:.3f}"),
    ("tracking_error", "tracking (m)", "{:.3f}"),
    ("convergence_time", "converged (s)", "{:.1f}"),
    ("real_time_factor", "x real time", "{:.0f}"),
)


def cell(value, form: str) -> str:
    return "-" if value is None else form.format(value)


def main() -> None:
    print("| scene | " + " | ".join(title for _, title, _ in COLUMNS) + " |")
    print("|---|" + "---|" * len(COLUMNS))
    for path in sorted((ROOT / "scenes").glob("*.toml")):
        metrics = run_job(path)
        print(
            f"| `{path.name}` | "
            + " | ".join(cell(metrics[key], form) for key, _, form in COLUMNS)
            + " |",
            flush=True,
        )


if __name__ == "__main__":
    main()
