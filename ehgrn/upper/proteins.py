"""The grid of the upper layer and the protein fields p1 (targets) and p2 (obstacles).

The paper says only that these proteins diffuse spatially (Section III). Here each source
emits a Gaussian profile of width ``sigma`` (the steady state of diffusion with decay is a
Bessel function of similar shape; the Gaussian was chosen for its closed form and
measured to give the bands described in docs/model.md), and the sources of one kind are
combined by a probabilistic OR, ``1 - prod(1 - p_j)``, which keeps the field in [0, 1] where
the regulation thresholds live.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


@dataclass(frozen=True)
class Grid:
    """A regular grid of cell centres: ``x = x0 + i * resolution``, ``y = y0 + j * resolution``."""

    x0: float
    y0: float
    resolution: float
    nx: int
    ny: int

    @classmethod
    def covering(cls, points: NDArray, margin: float, resolution: float) -> Grid:
        """The smallest grid that holds every point (m) with ``margin`` (m) on every side."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        low = points.min(axis=0) - margin
        high = points.max(axis=0) + margin
        nx, ny = (np.ceil((high - low) / resolution).astype(int) + 1).tolist()
        return cls(float(low[0]), float(low[1]), float(resolution), int(nx), int(ny))

    @property
    def shape(self) -> tuple[int, int]:
        return (self.ny, self.nx)

    def cell_centres(self) -> FloatArray:
        """All cell centres, (ny * nx, 2), row-major over ``shape``; built once per distinct
        grid (equal grids of successive regenerations share them) and shared read-only."""
        return _cell_centres(self)

    def contains(self, points: NDArray) -> NDArray[np.bool_]:
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        high = np.array([self.x0, self.y0]) + self.resolution * (np.array([self.nx, self.ny]) - 1)
        return np.all((points >= [self.x0, self.y0]) & (points <= high), axis=1)


@lru_cache(maxsize=32)
def _cell_centres(grid: Grid) -> FloatArray:
    xs = grid.x0 + grid.resolution * np.arange(grid.nx)
    ys = grid.y0 + grid.resolution * np.arange(grid.ny)
    grid_x, grid_y = np.meshgrid(xs, ys)
    centres = np.column_stack([grid_x.ravel(), grid_y.ravel()])
    centres.flags.writeable = False
    return centres


def protein_field(cells: FloatArray, sources: NDArray, sigma: float) -> FloatArray:
    """Concentration (unitless, [0, 1]) at ``cells`` (C, 2) of proteins from ``sources`` (S, 2).

    Each source contributes ``exp(-d^2 / (2 sigma^2))`` (d, sigma in m); sources combine by
    probabilistic OR. No source gives a zero field.
    """
    sources = np.asarray(sources, dtype=float).reshape(-1, 2)
    absent = np.ones(len(cells))
    for source in sources:
        squared = np.sum((cells - source) ** 2, axis=1)
        absent *= 1.0 - np.exp(-squared / (2.0 * sigma**2))
    return 1.0 - absent


def protein_on_grid(grid: Grid, sources: NDArray, sigma: float) -> FloatArray:
    """``protein_field`` at every cell centre of ``grid`` (row-major), computed with the
    Gaussian's separability: per source an outer product of two 1-D profiles, not one
    exponential per cell (equal to ``protein_field`` to rounding)."""
    sources = np.asarray(sources, dtype=float).reshape(-1, 2)
    xs = grid.x0 + grid.resolution * np.arange(grid.nx)
    ys = grid.y0 + grid.resolution * np.arange(grid.ny)
    absent = np.ones(grid.shape)
    for x, y in sources:
        along_y = np.exp(-((ys - y) ** 2) / (2.0 * sigma**2))
        along_x = np.exp(-((xs - x) ** 2) / (2.0 * sigma**2))
        absent -= absent * np.multiply.outer(along_y, along_x)
    return 1.0 - absent.ravel()
