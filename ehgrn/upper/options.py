"""Every setting of the upper layer in one frozen dataclass, each with its meaning and unit."""

from __future__ import annotations

from dataclasses import dataclass, field, fields


def option(default: float | int, description: str):
    """A dataclass field with its description (read back by ``describe``)."""
    return field(default=default, metadata={"description": description})


def describe(options: type) -> dict[str, str]:
    """Each field of an options dataclass with its description."""
    return {f.name: f.metadata["description"] for f in fields(options)}


@dataclass(frozen=True)
class UpperLayerOptions:
    """Settings the paper leaves open; defaults and their evidence are in docs/model.md.

    Lengths marked "reference m" are given at the paper's band (d_min 2, d_max 4, d_obs_min
    4 m) and scale with the scene (``ehgrn.upper.grid.SceneScale``).
    """

    resolution: float = option(0.1, "grid cell size of the morphogen field (reference m)")
    margin: float = option(7.0, "grid extent beyond a cluster's outermost target (reference m)")
    protein_sigma: float = option(
        1.4, "width of each source's Gaussian protein profile (reference m)"
    )
    slope: float = option(6.0, "slope k of every regulation sigmoid, Eq. 2 (unitless)")
    candidate_fraction: float = option(
        0.9, "cells with M >= this fraction of max(M) are candidates"
    )
    split_ratio: float = option(0.3, "accept k+1 patterns when k-means cost J(k+1)/J(k) is below")
    clustering_sample: int = option(400, "at most this many candidates enter k-means (strided)")
    angular_bins: int = option(36, "angular sectors that order a cluster's band into a curve")
    band_width: float = option(
        1.5, "radial depth of the band's outer layer averaged per sector (reference m)"
    )
    closure_gap_bins: int = option(
        1, "a band with no longer run of empty sectors is a closed curve"
    )
    control_points: int = option(12, "NURBS control points per curve (fewer for short bands)")
    degree: int = option(3, "NURBS degree")
    curve_samples: int = option(64, "curve evaluations used to measure arc length")
    slot_spacing: float = option(
        0.4, "smallest distance between two slots of one pattern (m); the controller sets r_n"
    )


@dataclass(frozen=True)
class PatternRequirement:
    """The distances of Eq. 7 (m) and its sigmoid slopes k1, k2, k3 (paper Section IV)."""

    d_min: float = 2.0
    d_max: float = 4.0
    d_obs_min: float = 4.0
    k1: float = 1.0
    k2: float = 2.0
    k3: float = 2.0
