"""``ehgrn sweep-report``: success rate with its 95 % Wilson interval, and the median and
worst of each metric, per value of one grid field."""

from __future__ import annotations

import math
import statistics
from pathlib import Path

from ehgrn.errors import InputError
from ehgrn.sweep.results import RESULTS, read_rows

Z_95 = 1.959963984540054  # standard normal quantile of 0.975

#: Metrics shown (when present) and whether a smaller value is the worse one.
METRICS = {
    "entrapment_ratio": True,
    "max_gap_deg": False,
    "caged_fraction": True,
    "min_obstacle_clearance": True,
    "obstacle_contacts": False,
    "robot_collisions": False,
    "max_speed": False,
    "tracking_error": False,
    "convergence_time": False,
}


def wilson_interval(successes: int, runs: int, z: float = Z_95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (Wilson 1927)."""
    if runs == 0:
        return 0.0, 1.0
    if successes == 0:  # the closed form is exact at the ends; spare it the rounding
        return 0.0, z * z / (runs + z * z)
    if successes == runs:
        return runs / (runs + z * z), 1.0
    rate = successes / runs
    denominator = 1 + z * z / runs
    centre = (rate + z * z / (2 * runs)) / denominator
    half = z * math.sqrt(rate * (1 - rate) / runs + z * z / (4 * runs * runs)) / denominator
    return max(0.0, centre - half), min(1.0, centre + half)


def _number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def fields_of(by: str | None) -> list[str]:
    """``--by`` names one column, or several joined by commas (``scene,pattern.params``)."""
    return [name.strip() for name in by.split(",") if name.strip()] if by else []


def group_rows(rows: list[dict], by: str | None) -> dict[str, dict]:
    """Per group (values of the ``by`` columns, or "all"): runs, successes, interval, median
    and worst of each metric."""
    fields = fields_of(by)
    groups: dict[str, list[dict]] = {}
    for row in rows:
        key = " / ".join(str(row.get(name)) for name in fields) if fields else "all"
        groups.setdefault(key, []).append(row)
    table = {}
    for key, members in groups.items():
        successes = sum(bool(row.get("success")) for row in members)
        low, high = wilson_interval(successes, len(members))
        clean = [row for row in members if row.get("error") is None]
        metrics = {}
        for name, lower_is_worse in METRICS.items():
            values = [row[name] for row in clean if _number(row.get(name))]
            if values:
                worst = min(values) if lower_is_worse else max(values)
                metrics[name] = {"median": statistics.median(values), "worst": worst}
        table[key] = {
            "runs": len(members),
            "succeeded": successes,
            "errors": len(members) - len(clean),
            "success_rate": successes / len(members),
            "interval": (low, high),
            "metrics": metrics,
        }
    return table


def load_report(directory: str | Path, by: str | None = None) -> dict[str, dict]:
    rows = read_rows(directory)
    if not rows:
        raise InputError(str(Path(directory) / RESULTS), "results", "holds no runs")
    for name in fields_of(by):
        if name not in rows[0]:
            known = ", ".join(k for k in rows[0] if "." in k or k in ("scene", "seed"))
            raise InputError(str(directory), "--by", f"{name!r} is not a column (try {known})")
    return group_rows(rows, by)


def format_report(table: dict[str, dict], by: str | None) -> str:
    """A Markdown table: one line per group."""
    names = [n for n in METRICS if any(n in group["metrics"] for group in table.values())]
    header = [" / ".join(fields_of(by)) or "group", "runs", "errors", "success (95 % CI)"]
    header += [f"{name} median / worst" for name in names]
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    for key in sorted(table, key=_sort_key):
        group = table[key]
        low, high = group["interval"]
        cells = [
            key,
            str(group["runs"]),
            str(group["errors"]),
            f"{group['success_rate']:.2f} ({low:.2f}-{high:.2f})",
        ]
        for name in names:
            entry = group["metrics"].get(name)
            cells.append(f"{entry['median']:.3g} / {entry['worst']:.3g}" if entry else "-")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def _sort_key(key: str):
    try:
        return (0, float(key), key)
    except ValueError:
        return (1, 0.0, key)


def plot_report(table: dict[str, dict], by: str | None, path: str | Path) -> None:
    """Success rate (with its interval) and each metric's median against the group field."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from ehgrn.outputs import atomic_path

    keys = sorted(table, key=_sort_key)
    names = [n for n in METRICS if any(n in table[k]["metrics"] for k in keys)]
    figure, axes = plt.subplots(1, 1 + len(names), figsize=(3.2 * (1 + len(names)), 3.0))
    axes = list(axes) if len(names) else [axes]
    positions = range(len(keys))
    rates = [table[k]["success_rate"] for k in keys]
    errors = [
        [max(0.0, rate - table[k]["interval"][0]) for k, rate in zip(keys, rates, strict=True)],
        [max(0.0, table[k]["interval"][1] - rate) for k, rate in zip(keys, rates, strict=True)],
    ]
    axes[0].errorbar(positions, rates, yerr=errors, fmt="o", capsize=4)
    axes[0].set_ylim(-0.05, 1.05)
    axes[0].set_title("success rate (95 % CI)")
    for axis, name in zip(axes[1:], names, strict=True):
        medians = [table[k]["metrics"].get(name, {}).get("median", math.nan) for k in keys]
        worst = [table[k]["metrics"].get(name, {}).get("worst", math.nan) for k in keys]
        axis.plot(positions, medians, "o-", label="median")
        axis.plot(positions, worst, "x--", label="worst")
        axis.set_title(name)
    for axis in axes:
        axis.set_xticks(list(positions), keys, rotation=30, fontsize=8)
        axis.set_xlabel(by or "")
    axes[-1].legend(fontsize=8)
    figure.tight_layout()
    with atomic_path(path) as temporary:
        figure.savefig(temporary, dpi=100)
    plt.close(figure)
