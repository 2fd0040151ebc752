"""Tables behind docs/model.md's upper-layer grid: where the band forms at several scales, and
the candidate share that separates degenerate fields (a target on or next to an obstacle)
from banded ones.

    python tools/upper_grid_table.py
"""

from __future__ import annotations

import numpy as np

from ehgrn.upper.candidates import above_threshold
from ehgrn.upper.genome import preset
from ehgrn.upper.options import PatternRequirement, UpperLayerOptions
from ehgrn.upper.pattern import generate_patterns, morphogen_field

BANDS = ((0.3, 0.6), (1.0, 2.0), (2.0, 4.0), (2.0, 3.0), (6.0, 12.0))
OFFSETS = (None, 0.0, 0.25, 0.5, 1.0, 2.0, 5.0)


def main() -> None:
    print("| params | asked d_min-d_max (m) | candidates from-to (m) | grid cells |")
    print("|---|---|---|---|")
    for name in ("paper", "default"):
        for d_min, d_max in BANDS:
            requirement = PatternRequirement(d_min, d_max, d_max)
            result = generate_patterns([[0, 0]], [], preset(name), 20, requirement=requirement)
            radii = np.hypot(*result.candidate_points.T)
            cells = result.grid.nx * result.grid.ny
            print(
                f"| {name} | {d_min:g}-{d_max:g} | {radii.min():.3f}-{radii.max():.3f} | {cells} |"
            )
    print("\n| params | margin (m) | obstacle offset (m) | candidate share | degenerate |")
    print("|---|---|---|---|---|")
    for name in ("paper", "default"):
        for margin in (7.0, 10.0):
            for offset in OFFSETS:
                obstacles = np.zeros((0, 2)) if offset is None else np.array([[offset, 0.0]])
                options = UpperLayerOptions(margin=margin)
                _, morphogen = morphogen_field(np.zeros((1, 2)), obstacles, preset(name), options)
                share = above_threshold(morphogen, options.candidate_fraction).mean()
                result = generate_patterns(np.zeros((1, 2)), obstacles, preset(name), 20, options)
                shown = "none" if offset is None else f"{offset:g}"
                flag = result.clusters[0].degenerate
                print(f"| {name} | {margin:g} | {shown} | {share:.4f} | {flag} |")


if __name__ == "__main__":
    main()
