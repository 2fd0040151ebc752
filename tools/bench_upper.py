"""Benchmark one full upper-layer regeneration (fields, M, candidates, k-means, NURBS, slots).

    python tools/bench_upper.py [--repeats N]

Prints the median for the reference case (two targets, one obstacle, 0.1 m cells) and how
it grows with cell size and with the number of targets, and, with the per-cluster cache, a
regeneration of 8 far-apart targets of which one moved, the curve fit, and the settled field
alone with an obstacle over the band and far away, all in one run.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ehgrn.upper.genome import preset
from ehgrn.upper.options import UpperLayerOptions
from ehgrn.upper.pattern import generate_patterns


def median_ms(targets, obstacles, options, repeats: int) -> tuple[float, int, int]:
    genome = preset("default")
    generate_patterns(targets, obstacles, genome, 20, options=options)
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        result = generate_patterns(targets, obstacles, genome, 20, options=options)
        times.append(time.perf_counter() - started)
    grids = [cluster.grid for cluster in getattr(result, "clusters", [])] or [result.grid]
    cells = sum(grid.nx * grid.ny for grid in grids)  # over every cluster's grid
    return 1000 * float(np.median(times)), cells, len(result.patterns)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=30)
    repeats = parser.parse_args().repeats
    reference = ([[-1.5, 0.0], [1.5, 0.0]], [[0.0, 6.0]])
    ms, cells, patterns = median_ms(*reference, UpperLayerOptions(), repeats)
    print(
        f"reference: 2 targets + 1 obstacle, 0.1 m cells ({cells} cells, {patterns} pattern): "
        f"median {ms:.1f} ms"
    )
    print("\ncell size (m) | cells  | median ms")
    for resolution in (0.2, 0.1, 0.05):
        ms, cells, _ = median_ms(*reference, UpperLayerOptions(resolution=resolution), repeats)
        print(f"{resolution:13.2f} | {cells:6d} | {ms:9.1f}")
    print("\ntargets (12 m apart, 0.1 m cells) | cells  | patterns | median ms")
    for count in (1, 2, 4, 8):
        targets = [[12.0 * (i % 4), 12.0 * (i // 4)] for i in range(count)]
        ms, cells, patterns = median_ms(targets, [], UpperLayerOptions(), repeats)
        print(f"{count:32d} | {cells:6d} | {patterns:8d} | {ms:9.1f}")
    moved_one(repeats)
    curve_fit(repeats)
    settled_field(repeats)


def curve_fit(repeats: int) -> None:
    """One curve fit with its 64-sample arc-length table and 20 slots: geomdl's pure-Python
    least squares and evaluation (the earlier code) against the scipy fit, on the same band."""
    from geomdl import fitting

    from ehgrn.upper.nurbs import fit_curve, ordered_band
    from ehgrn.upper.slots import curve_slots

    options = UpperLayerOptions()
    band = generate_patterns([[-1.5, 0.0], [1.5, 0.0]], [], preset("default"), 20)
    ordered, _ = ordered_band(band.candidate_points, np.zeros(2), options)
    closed_points = np.vstack([ordered, ordered[:1]]).tolist()

    def with_geomdl() -> None:
        spline = fitting.approximate_curve(closed_points, 3, ctrlpts_size=12)
        spline.evaluate_list(np.linspace(0.0, 1.0, 64).tolist())
        spline.evaluate_list(np.linspace(0.0, 1.0, 20).tolist())

    def with_scipy() -> None:
        curve_slots(fit_curve(ordered, True, options), 20)

    for name, work in (("geomdl", with_geomdl), ("scipy", with_scipy)):
        times = []
        for _ in range(repeats):
            started = time.perf_counter()
            work()
            times.append(time.perf_counter() - started)
        print(f"curve fit + 64 samples + 20 slots, {name}: median {1000 * np.median(times):.2f} ms")


def settled_field(repeats: int) -> None:
    """The settled M alone (``morphogen_settled``) on the reference grid, the target terms
    kept, while the obstacle moves 2 cm a field: over the band (Fig. 4's obstacle reaches
    almost every cell) and 30 m away (its protein reaches almost none)."""
    from ehgrn.upper.morphogen import TargetTerms, morphogen_settled
    from ehgrn.upper.pattern import PatternRequirement, SceneScale, cluster_grid
    from ehgrn.upper.proteins import protein_on_grid

    genome, options = preset("default"), UpperLayerOptions()
    targets = np.array([[-1.5, 0.0], [1.5, 0.0]])
    scale = SceneScale.of(PatternRequirement(), options)
    grid = cluster_grid(targets, scale)
    target_protein = protein_on_grid(grid, targets, scale.target_sigma)
    print()
    for name, height in (("over the band", 3.0), ("30 m away", 30.0)):
        terms = TargetTerms(
            target_protein, genome.theta, genome.regulation, genome.logic, options.slope
        )
        times = []
        for step in range(repeats + 2):
            obstacle = np.array([[-4.0 + 0.02 * step, height]])
            protein = protein_on_grid(grid, obstacle, scale.obstacle_sigma)
            started = time.perf_counter()
            morphogen_settled(protein, terms)
            times.append(time.perf_counter() - started)
        print(
            f"settled M, {grid.nx * grid.ny} cells, obstacle {name}: "
            f"median {1e6 * np.median(times[2:]):.0f} us"
        )


def moved_one(repeats: int) -> None:
    """8 targets 12 m apart; one moves between regenerations, the cache keeps the other 7."""
    try:
        from ehgrn.upper.pattern import ClusterCache
    except ImportError:
        return
    genome = preset("default")
    targets = np.array([[12.0 * (i % 4), 12.0 * (i // 4)] for i in range(8)])
    cache = ClusterCache()
    times = []
    for step in range(repeats + 1):
        moved = targets.copy()
        moved[0, 0] += 0.01 * step
        started = time.perf_counter()
        generate_patterns(moved, [], genome, 20, cache=cache)
        times.append(time.perf_counter() - started)
    print(f"\n8 targets, one moved, per-cluster cache: median {1000 * np.median(times[1:]):.1f} ms")


if __name__ == "__main__":
    main()
