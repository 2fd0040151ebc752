"""Figures drawn with matplotlib (the optional ``plot`` extra)."""

from __future__ import annotations

from pathlib import Path

from numpy.typing import NDArray

from ehgrn.outputs import atomic_path
from ehgrn.upper.pattern import PatternField


def _pyplot():
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as pyplot
    except ImportError as error:
        raise RuntimeError("drawing needs matplotlib: pip install 'ehgrn[plot]'") from error
    return pyplot


def draw_pattern_panels(
    result: PatternField, targets: NDArray, obstacles: NDArray, path: str | Path, title: str = ""
) -> None:
    """The paper's Fig. 2 for one regeneration: (a) morphogen M (every cluster's grid),
    (b) candidate points, (c) NURBS patterns with their slots (outer rings included)."""
    pyplot = _pyplot()
    figure, axes = pyplot.subplots(1, 3, figsize=(15, 5), constrained_layout=True)
    extents = []
    for cluster in result.clusters or []:
        grid = cluster.grid
        extents.append(
            (
                grid.x0,
                grid.x0 + grid.resolution * (grid.nx - 1),
                grid.y0,
                grid.y0 + grid.resolution * (grid.ny - 1),
            )
        )
        image = axes[0].imshow(
            cluster.morphogen, origin="lower", extent=extents[-1], cmap="viridis"
        )
        figure.colorbar(image, ax=axes[0], shrink=0.8, label="M")
    extent = (
        min(e[0] for e in extents),
        max(e[1] for e in extents),
        min(e[2] for e in extents),
        max(e[3] for e in extents),
    )
    axes[0].set_title("(a) morphogen field M")
    points = result.candidate_points
    axes[1].scatter(points[:, 0], points[:, 1], s=1, c=result.cluster_labels, cmap="tab10")
    axes[1].set_title(f"(b) {len(points)} candidate points")
    for pattern in result.patterns:
        samples = pattern.curve.samples
        axes[2].plot(samples[:, 0], samples[:, 1], "-", color="tab:blue")
        for ring in pattern.rings:
            axes[2].plot(ring.samples[:, 0], ring.samples[:, 1], ":", color="tab:blue")
        axes[2].plot(pattern.slots[:, 0], pattern.slots[:, 1], "o", color="tab:orange", ms=4)
    kind = ", ".join("closed" if p.closed else "open" for p in result.patterns) or "none"
    axes[2].set_title(f"(c) {len(result.patterns)} NURBS pattern(s): {kind}")
    for axis in axes:
        axis.plot(targets[:, 0], targets[:, 1], "r*", ms=12)
        if len(obstacles):
            axis.plot(obstacles[:, 0], obstacles[:, 1], "ks", ms=9)
        axis.set_xlim(extent[0], extent[1])
        axis.set_ylim(extent[2], extent[3])
        axis.set_aspect("equal")
        axis.set_xlabel("x (m)")
    axes[0].set_ylabel("y (m)")
    if title:
        figure.suptitle(f"{title}  (fitness {result.fitness:.3f})")
    with atomic_path(path) as temporary:
        figure.savefig(temporary, format="png", dpi=90)
    pyplot.close(figure)
