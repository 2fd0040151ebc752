"""``DIR/results.parquet`` and ``DIR/summary.json``, rewritten whole after every finished run.

Each rewrite goes to a temporary file that replaces the old one, so a sweep killed at any
instant leaves the file as it was after its last finished run: no finished row is lost and
no half-written file is left.
"""

from __future__ import annotations

import math
import statistics
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq

from ehgrn.errors import InputError
from ehgrn.outputs import atomic_path, write_json

#: Bumped when a column changes meaning; stored in the parquet file's metadata.
SCHEMA_VERSION = "1"
RESULTS = "results.parquet"
SUMMARY = "summary.json"
LEADING = ("run", "scene", "seed")
OUTCOME = ("success", "error")


def columns(rows: list[dict], grid_fields: tuple[str, ...]) -> list[str]:
    """Column order: run, scene, seed, grid fields, success, error, metrics, scene_text."""
    order = [*LEADING, *grid_fields, *OUTCOME]
    for row in rows:
        order.extend(key for key in row if key not in order and key != "scene_text")
    return [*order, "scene_text"]


def read_rows(directory: str | Path) -> list[dict]:
    """The rows already in ``DIR/results.parquet`` (none if there is no such file).

    Read through one open file: ``pq.read_table(path)`` opens the path twice (schema, then
    data), so a running sweep that replaces the file in between gave a footer of one version
    with the pages of another ("Couldn't deserialize thrift"). An open file keeps its version.
    """
    path = Path(directory) / RESULTS
    if not path.exists():
        return []
    try:
        with pa.OSFile(str(path)) as stream:
            return pq.read_table(stream).to_pylist()
    except (OSError, pa.ArrowException) as error:
        raise InputError(str(path), "results", f"cannot be read ({error})") from None


def read_metadata(directory: str | Path) -> dict[str, str]:
    metadata = pq.read_schema(Path(directory) / RESULTS).metadata or {}
    return {key.decode(): value.decode() for key, value in metadata.items()}


def _numeric(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def summary(rows: list[dict]) -> dict:
    """Contract section 6's summary, over the runs without error."""
    clean = [row for row in rows if row.get("error") is None]
    succeeded = sum(bool(row.get("success")) for row in rows)
    keys = [key for key in columns(clean, ()) if key not in (*LEADING, *OUTCOME, "scene_text")]
    metrics = {}
    for key in keys:
        values = [row[key] for row in clean if _numeric(row.get(key))]
        if values:
            metrics[key] = {
                "min": min(values),
                "median": statistics.median(values),
                "max": max(values),
            }
    return {
        "runs": len(rows),
        "succeeded": succeeded,
        "failed": len(rows) - len(clean),
        "success_rate": succeeded / len(rows) if rows else 0.0,
        "metrics": metrics,
    }


class Results:
    """The rows of one sweep's folder; ``add`` appends one and rewrites both files."""

    def __init__(
        self, directory: str | Path, name: str, grid_fields: tuple[str, ...], rows: list[dict]
    ) -> None:
        self.directory = Path(directory)
        self.name, self.grid_fields = name, grid_fields
        self.rows = list(rows)

    @property
    def done(self) -> set[str]:
        return {row["run"] for row in self.rows}

    def add(self, row: dict, log: bytes | None = None) -> None:
        if log is not None:
            with atomic_path(self.directory / "logs" / f"{row['run']}.mcap") as temporary:
                temporary.write_bytes(log)
        self.rows.append(row)
        self.write()

    def write(self) -> None:
        names = columns(self.rows, self.grid_fields)
        table = pa.table({name: [row.get(name) for row in self.rows] for name in names})
        table = table.replace_schema_metadata(
            {"ehgrn_sweep_schema_version": SCHEMA_VERSION, "sweep": self.name}
        )
        with atomic_path(self.directory / RESULTS) as temporary:
            pq.write_table(table, temporary)
        write_json(self.directory / SUMMARY, summary(self.rows))
