"""The lower-layer GRN that drives each robot onto its slot (paper Section III.B, Eqs. 13-19).

Vectorised over robots: every array has a leading robot axis. G is the robot's position (m),
P its internal state; the paper's constants a, m, c, r, b come from its Section IV.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ehgrn.lower.grn_kernels import euler_step, pushes, saturated_error
from ehgrn.upper.options import option


@dataclass(frozen=True)
class LowerLayerOptions:
    """Constants of Eqs. 13-17 (paper Section IV) and the two the paper leaves open."""

    a: float = option(6.4986, "gain of z on dG/dt, Eq. 13")
    m: float = option(4.2417, "gain of P on dG/dt, Eq. 13")
    c: float = option(9.9003, "decay of P, Eq. 14")
    r: float = option(4.2886, "gain of f(z) on dP/dt, Eq. 14")
    b: float = option(3.5392, "gain of D on dP/dt, Eq. 14")
    alpha: float = option(2.0, "slope of f(z), Eq. 17 (1/m)")
    attraction_limit: float = option(
        0.12, "|z| is saturated here (m) so that far slots do not drown D"
    )
    arrival_speed: float = option(0.02, "commands below this speed (m/s) stop the wheels")
    hold_distance: float = option(
        0.05, "nearer its slot than this (m) a robot turns less, down to not at all (no spin)"
    )


def sigmoid_shape(z: NDArray, alpha: float) -> NDArray:
    """Eq. 17, ``(1 - exp(alpha z)) / (1 + exp(alpha z))``, i.e. ``-tanh(alpha z / 2)``."""
    return -np.tanh(0.5 * alpha * z)


def diffusion(positions: NDArray, observers: NDArray[np.int64], sources: NDArray) -> NDArray:
    """Eqs. 15-16: the sum of unit vectors pointing away from each neighbour within r_n.

    ``positions`` (N, 2) m; pair k says robot ``observers[k]`` has a neighbour (robot or
    obstacle) at ``sources[k]`` (m), already within r_n. Only these pairs are computed.
    """
    none = np.zeros(0, dtype=np.int64)
    return pushes(
        np.asarray(positions, dtype=float),
        np.asarray(observers, dtype=np.int64),
        np.asarray(sources, dtype=float).reshape(-1, 2),
        none,
        none,
        np.zeros((0, 2)),
        np.zeros(0),
        0.0,
    )


def grn_step(
    positions: NDArray,
    internal_state: NDArray,
    slots: NDArray,
    diffused: NDArray,
    options: LowerLayerOptions,
    time_step: float,
) -> tuple[NDArray, NDArray]:
    """One control step of Eqs. 13-14 for every robot.

    ``positions`` G (N, 2, m), ``internal_state`` P (N, 2), ``slots`` C(u_i) (N, 2, m),
    ``diffused`` D (N, 2). Returns the commanded velocity dG/dt (N, 2, m/s) and the next P
    (explicit Euler over ``time_step`` s). Robots without a slot (NaN) get only diffusion.
    z is saturated at ``attraction_limit``: beyond it a robot heads for its slot at full
    command while D can still turn it away from a neighbour (docs/model.md).
    """
    error, has_slot = saturated_error(
        np.asarray(positions, dtype=float),
        np.asarray(slots, dtype=float),
        float(options.attraction_limit),
    )
    o = options
    return euler_step(
        error,
        np.tanh(0.5 * o.alpha * error),
        has_slot,
        np.asarray(internal_state, dtype=float),
        np.asarray(diffused, dtype=float),
        float(o.a),
        float(o.m),
        float(o.c),
        float(o.r),
        float(o.b),
        float(time_step),
    )
