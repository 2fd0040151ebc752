"""Run every scene of a family (``ehgrn family``) and report its success rate by the rule of
contract section 6, with a table of the failures and the criteria they miss.

    nice -n 5 python tools/run_family.py sweeps/family --out runs/family.jsonl [--workers 2]
    python tools/run_family.py --sweep runs/family      # the table of an ``ehgrn sweep``

Finished runs are appended to ``--out`` as JSON lines; a second call runs only the missing
scenes. ``--sweep DIR`` only prints the table of a finished (or partial) ``ehgrn sweep``.
"""

from __future__ import annotations

import argparse
import json
from multiprocessing import Pool
from pathlib import Path

import numpy as np

from ehgrn.family import required_gap
from ehgrn.metrics import failed_criteria
from ehgrn.scene import Scene, load_scene


def _end_columns(scene: Scene) -> dict:
    """The required gap and the nearest obstacle surface to a target (m) at the end."""
    end = scene.duration
    surfaces = [
        float(np.linalg.norm(o.trajectory.at(end) - t.at(end))) - o.radius
        for o in scene.obstacles
        for t in scene.targets
    ]
    return {
        "required_gap": required_gap(scene, end),
        "end_obstacle_surface": min(surfaces) if surfaces else None,
    }


def _run(path: str) -> dict:
    from ehgrn.errors import SimulationError
    from ehgrn.jobs import run_job

    scene = load_scene(path)
    row = {
        "scene": path,
        "robots": scene.robot_count,
        "targets": len(scene.targets),
        "obstacles": len(scene.obstacles),
        "cap": scene.max_speed,
        **_end_columns(scene),
    }
    try:
        row["metrics"] = run_job(path)
        row["failed"] = failed_criteria(row["metrics"], scene.max_speed)
    except SimulationError as error:
        row["metrics"], row["failed"] = None, [f"error: {error}"]
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("family", nargs="?", help="folder of scene files")
    parser.add_argument("--out", help="JSON lines, one per finished run")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--sweep", help="print the table of this ehgrn sweep output folder")
    arguments = parser.parse_args()
    if arguments.sweep:
        report(sweep_rows(Path(arguments.sweep)))
        return
    out = Path(arguments.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    done = (
        {json.loads(line)["scene"] for line in out.read_text().splitlines()}
        if out.exists()
        else set()
    )
    paths = [str(p) for p in sorted(Path(arguments.family).glob("*.toml")) if str(p) not in done]
    with Pool(arguments.workers) as pool, out.open("a") as sink:
        for row in pool.imap_unordered(_run, paths):
            sink.write(json.dumps(row) + "\n")
            sink.flush()
            print(Path(row["scene"]).name, row["failed"] or "ok", flush=True)
    rows = [json.loads(line) for line in out.read_text().splitlines()]
    report(rows)


def sweep_rows(folder: Path) -> list[dict]:
    """The rows of an ``ehgrn sweep`` in this script's form (the scene from its text)."""
    import pyarrow.parquet as parquet

    from ehgrn.scene import parse_scene

    rows = []
    for record in parquet.read_table(folder / "results.parquet").to_pylist():
        scene = parse_scene(record["scene_text"], record["scene"])
        row = {
            "scene": record["scene"],
            "robots": scene.robot_count,
            "targets": len(scene.targets),
            "obstacles": len(scene.obstacles),
            **_end_columns(scene),
        }
        if record.get("error"):
            row.update(metrics=None, failed=[f"error: {record['error']}"])
        else:
            row.update(metrics=record, failed=failed_criteria(record, scene.max_speed))
        rows.append(row)
    return rows


def report(rows: list[dict]) -> None:
    succeeded = sum(not row["failed"] for row in rows)
    contacts = sum((row["metrics"] or {}).get("obstacle_contacts", 0) for row in rows)
    print(
        f"\n{succeeded}/{len(rows)} succeeded ({100 * succeeded / len(rows):.1f} %), "
        f"{contacts} obstacle contacts in all\n"
    )
    print(
        "| scene | robots | targets | obstacles | entrapment | max gap (deg) | obstacle contacts "
        "| min clearance (m) | collisions | max speed (m/s) | nearest obstacle at end (m) "
        "| required gap at end (deg) | failed |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for row in sorted(rows, key=lambda row: row["scene"]):
        if not row["failed"]:
            continue
        m = row["metrics"] or {}
        clearance = m.get("min_obstacle_clearance")
        print(
            f"| {Path(row['scene']).stem} | {row['robots']} | {row['targets']} | "
            f"{row['obstacles']} | {m.get('entrapment_ratio', float('nan')):.3f} | "
            f"{m.get('max_gap_deg', float('nan')):.0f} | {m.get('obstacle_contacts')} | "
            f"{'-' if clearance is None else f'{clearance:.3f}'} | {m.get('robot_collisions')} | "
            f"{m.get('max_speed', float('nan')):.3f} | "
            f"{_number(row.get('end_obstacle_surface'))} | "
            f"{_number(row.get('required_gap'), 0)} | {', '.join(row['failed'])} |"
        )


def _number(value: float | None, digits: int = 1) -> str:
    return "-" if value is None else f"{value:.{digits}f}"


if __name__ == "__main__":
    main()
