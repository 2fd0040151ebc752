"""The obstacle safety layer: a control-barrier filter under the lower layer's GRN.

Whatever velocity Eqs. 13-19 command, each robot keeps a barrier
``h = |x - p| - (R + r_b + margin) >= 0`` to every obstacle it senses (centre ``p``, radius
``R``; ``r_b`` the robot's body radius). With the obstacle's velocity ``v`` *estimated from
the robot's own successive sightings*, the barrier condition ``dh/dt >= -gamma h`` is the
half-plane ``n . u >= n . v - gamma h`` on the robot's velocity ``u`` (``n`` the unit vector
from the obstacle to the robot). Per robot the filter solves

    min |u - u_des|^2  subject to those half-planes and |u| <= cap

in closed form (a 2-D problem: the optimum is the unconstrained point, a projection on one
line, a line's crossing with the speed circle, or two lines' crossing; every candidate is
built for all robots at once and the cheapest feasible kept). A command heading into an
obstacle is first turned along its surface (``route_distance``), so robots go around
obstacles rather than stop in front of them. Two obstacles closing on a robot from
opposite sides leave no velocity that keeps both barriers once their grown discs overlap;
``pinch_constraint`` looks ahead and steers the robot sideways out of the lens first.

The differential drive cannot move sideways: the filter also returns, per robot, the
interval of forward speeds along its present heading that keeps every half-plane
(``forward_limits``); ``lower.drive.wheel_speeds`` clamps the forward speed into it,
reversing if need be, so the barrier holds for the velocity the wheels produce, not only
for the planar command. The guarantee and its condition on speeds and sensing range are
derived in docs/model.md ("Safety layer").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ehgrn.lower.messages import Detections
from ehgrn.lower.safety_kernels import (
    brake_bounds,
    obstacle_tables,
    update_velocities,
)
from ehgrn.upper.options import option

_EPS = 1e-9


@dataclass(frozen=True)
class SafetyOptions:
    """Settings of the safety filter (evidence in docs/model.md)."""

    margin: float = option(0.08, "clearance kept beyond body contact (m)")
    gamma: float = option(2.0, "barrier rate: the gap may close at most gamma * h (1/s)")
    route_distance: float = option(
        1.0, "within this gap (m) a command into an obstacle is turned along its surface"
    )
    velocity_window: int = option(
        4, "control steps between the two sightings an obstacle's velocity is estimated from"
    )
    max_constraints: int = option(4, "nearest obstacles each robot keeps a barrier to")
    spare_speed: float = option(
        0.1, "headings kept while escaping leave this much speed to spare (m/s)"
    )
    pinch_horizon: float = option(
        3.0, "two obstacles closing on a robot are looked at this far ahead (s); 0: never"
    )
    pinch_share: float = option(
        0.5, "the pinch asks a robot to leave sideways at most at this share of the cap"
    )

    @classmethod
    def for_sensing_noise(cls, sensing: float) -> SafetyOptions:
        """The defaults widened for sensed obstacle positions with ``sensing`` (m) std per
        axis: three std more margin (the barrier is kept on the estimated gap), and a
        velocity window that grows with the noise so that the velocity estimate's noise
        (about sqrt(2) sensing / (window * period)) stays near that of 0.01 m at 4 steps."""
        base = cls()
        if sensing <= 0.0:
            return base
        window = int(np.clip(np.ceil(base.velocity_window * sensing / 0.01), 4, 20))
        return cls(margin=base.margin + 3.0 * sensing, velocity_window=window)


def pinch_constraint(
    positions: NDArray,
    centres: NDArray,
    radii: NDArray,
    velocities: NDArray,
    active: NDArray,
    body_radius: float,
    options: SafetyOptions,
) -> tuple[NDArray, NDArray, NDArray]:
    """The half-plane that takes a robot out from between its two nearest obstacles before
    they close on it from opposite sides (where the two barriers of ``barrier_constraints``
    face each other and no velocity keeps both).

    ``centres`` (N, 2, 2), ``radii`` (N, 2) and ``velocities`` (N, 2, 2) of each robot's two
    nearest sensed obstacles, ``active`` (N,) where both are sensed. Each obstacle grown by
    the robot's clearance (``R + r_b + margin``) is a disc; where the two discs overlap or
    will within ``pinch_horizon`` (their centre distance predicted from the closing speed),
    the points near the line through the centres within the half-height ``y`` of their
    overlap (the lens where the two barriers cannot both hold; the widest lens of the
    distances between now and the horizon) are barred: with ``l`` the robot's distance to
    that line, the barrier ``h = l - y`` gives ``n . u >= n . v - gamma h``, ``n`` the unit
    normal from the line to the robot and ``v`` the line's velocity there.
    Returns normals (N, 2), bounds (N, m/s) and the mask of robots it binds (N,).
    """
    grown = radii + body_radius + options.margin
    axis = centres[:, 1] - centres[:, 0]
    distance = np.maximum(np.hypot(axis[:, 0], axis[:, 1]), _EPS)
    unit = axis / distance[:, None]
    closing = -np.einsum("nd,nd->n", unit, velocities[:, 1] - velocities[:, 0])
    ahead = distance - options.pinch_horizon * np.maximum(closing, 0.0)
    first, second = grown[:, 0], grown[:, 1]
    widest = np.sqrt(np.abs(second**2 - first**2))  # the distance of the widest lens
    at = np.clip(widest, np.maximum(ahead, np.abs(first - second) + _EPS), distance)
    foot = (at**2 + first**2 - second**2) / (2.0 * at)  # the lens's chord from centre 0
    half_height = np.sqrt(np.maximum(first**2 - foot**2, 0.0))
    across = np.stack([-unit[:, 1], unit[:, 0]], axis=1)
    offset = positions - centres[:, 0]
    along = np.einsum("nd,nd->n", offset, unit)
    lateral = np.einsum("nd,nd->n", offset, across)
    side = np.where(lateral >= 0.0, 1.0, -1.0)
    normal = side[:, None] * across
    share = np.clip(along / distance, 0.0, 1.0)[:, None]
    line_velocity = (1.0 - share) * velocities[:, 0] + share * velocities[:, 1]
    binds = (
        active
        & (options.pinch_horizon > 0)
        & (ahead < first + second)
        & (distance > np.abs(first - second))
        & (along > np.minimum(foot, 0.0))
        & (along < np.maximum(foot, distance))
    )
    gap = np.abs(lateral) - half_height
    bound = np.einsum("nd,nd->n", normal, line_velocity) - options.gamma * gap
    return normal, np.where(binds, bound, -np.inf), binds


class ObstacleVelocityEstimator:
    """Each robot's estimate of each obstacle's velocity from its own sightings: the
    displacement over the last ``window`` control steps in which it saw the obstacle
    (fewer at first; zero after a single sighting)."""

    def __init__(self, robot_count: int, obstacle_count: int, window: int) -> None:
        self.window = max(1, window)
        self.history = np.full((self.window + 1, robot_count, obstacle_count, 2), np.nan)
        self.steps = 0

    def advance(self) -> int:
        """Count one more step; returns the history row it writes."""
        self.steps += 1
        return self.steps % len(self.history)

    def update(self, positions: NDArray, visible: NDArray, period: float) -> NDArray:
        """``positions`` (N, O, 2) sensed now (m), ``visible`` (N, O); returns (N, O, 2) m/s."""
        return update_velocities(
            self.history,
            self.advance(),
            np.asarray(positions, dtype=float),
            np.asarray(visible, dtype=np.bool_),
            float(period),
        )


def barrier_constraints(
    positions: NDArray,
    obstacle_positions: NDArray,
    obstacle_radii: NDArray,
    visible: NDArray,
    obstacle_velocities: NDArray,
    body_radius: float,
    options: SafetyOptions,
) -> tuple[NDArray, NDArray, NDArray, NDArray, NDArray]:
    """The half-planes ``n . u >= b`` of each robot's nearest sensed obstacles.

    ``positions`` (N, 2); ``obstacle_positions`` (N, O, 2) as each robot senses them;
    ``obstacle_radii`` (O,); ``visible`` (N, O); ``obstacle_velocities`` (N, O, 2).
    Returns normals (N, K, 2), bounds (N, K, m/s), gaps h (N, K, m), obstacle velocities
    (N, K, 2) and the mask of real constraints (N, K).
    """
    offsets = positions[:, None, :] - obstacle_positions
    distances = np.maximum(np.hypot(offsets[..., 0], offsets[..., 1]), _EPS)
    gaps = distances - obstacle_radii[None] - body_radius - options.margin
    gaps = np.where(visible, gaps, np.inf)
    count = min(options.max_constraints, gaps.shape[1])
    nearest = np.argsort(gaps, axis=1)[:, :count]
    gaps = np.take_along_axis(gaps, nearest, axis=1)
    normals = np.take_along_axis(offsets / distances[..., None], nearest[..., None], axis=1)
    velocities = np.take_along_axis(obstacle_velocities, nearest[..., None], axis=1)
    active = np.isfinite(gaps)
    bounds = np.einsum("nkd,nkd->nk", normals, velocities) - options.gamma * np.where(
        active, gaps, 0.0
    )
    return normals, np.where(active, bounds, -np.inf), gaps, velocities, active


def route_around(
    velocity: NDArray,
    normals: NDArray,
    gaps: NDArray,
    obstacle_velocities: NDArray,
    active: NDArray,
    route_distance: float,
) -> NDArray:
    """Turn the part of each command that heads into its nearest obstacle along the
    obstacle's surface, fully at contact and not at all from ``route_distance`` on. The side
    is the command's own; a head-on command passes behind the obstacle's motion."""
    normal, gap = normals[:, 0], np.where(active[:, 0], gaps[:, 0], np.inf)
    tangent = np.stack([-normal[:, 1], normal[:, 0]], axis=1)
    into = -np.einsum("nd,nd->n", normal, velocity)
    side = np.sign(np.einsum("nd,nd->n", tangent, velocity))
    behind = -np.sign(np.einsum("nd,nd->n", tangent, obstacle_velocities[:, 0]))
    side = np.where(side != 0, side, np.where(behind != 0, behind, 1.0))
    weight = np.clip(1.0 - gap / route_distance, 0.0, 1.0) * (into > 0)
    shift = (weight * into)[:, None] * (normal + side[:, None] * tangent)
    return velocity + shift


def _slack(candidates: NDArray, normals: NDArray, bounds: NDArray, active: NDArray) -> NDArray:
    """Smallest ``n . u - b`` over each robot's real constraints, per candidate (N, M)."""
    values = np.einsum("nmd,nkd->nmk", candidates, normals) - bounds[:, None, :]
    return np.where(active[:, None, :], values, np.inf).min(axis=2)


def filter_velocity(
    desired: NDArray, normals: NDArray, bounds: NDArray, active: NDArray, cap: float
) -> NDArray:
    """The closest velocity to ``desired`` (N, 2) within every half-plane and ``|u| <= cap``.

    When no velocity keeps every half-plane (an obstacle faster than the cap, or two
    closing from opposite sides), the one that violates the worst of them least is taken.
    """
    count, constraints = bounds.shape
    finite = np.where(active, bounds, 0.0)
    tangents = np.stack([-normals[..., 1], normals[..., 0]], axis=-1)
    speed = np.hypot(desired[:, 0], desired[:, 1])
    clipped = desired * np.minimum(1.0, cap / np.maximum(speed, _EPS))[:, None]
    along = np.einsum("nd,nkd->nk", desired, normals)
    projected = desired[:, None, :] + (finite - along)[..., None] * normals
    chord = np.sqrt(np.maximum(cap**2 - finite**2, 0.0))[..., None] * tangents
    feet = finite[..., None] * normals
    candidates = [clipped[:, None, :], projected, feet + chord, feet - chord, cap * normals]
    valid = [np.ones((count, 1), bool), active, active, active, active]
    for first in range(constraints):
        for second in range(first + 1, constraints):
            n1, n2 = normals[:, first], normals[:, second]
            det = n1[:, 0] * n2[:, 1] - n1[:, 1] * n2[:, 0]
            safe = np.where(np.abs(det) > 1e-6, det, 1.0)
            b1, b2 = finite[:, first], finite[:, second]
            crossing = np.stack(
                [(b1 * n2[:, 1] - b2 * n1[:, 1]) / safe, (n1[:, 0] * b2 - n2[:, 0] * b1) / safe],
                axis=1,
            )
            candidates.append(crossing[:, None, :])
            ok = active[:, first] & active[:, second] & (np.abs(det) > 1e-6)
            valid.append(ok[:, None])
    candidates = np.concatenate(candidates, axis=1)
    valid = np.concatenate(valid, axis=1)
    within = np.hypot(candidates[..., 0], candidates[..., 1]) <= cap * (1 + 1e-9) + 1e-12
    valid &= within
    slack = np.where(valid, _slack(candidates, normals, bounds, active), -np.inf)
    feasible = valid & (slack >= -1e-9)
    cost = np.sum((candidates - desired[:, None, :]) ** 2, axis=2)
    best_feasible = np.argmin(np.where(feasible, cost, np.inf), axis=1)
    least_bad = np.argmax(slack, axis=1)
    choice = np.where(feasible.any(axis=1), best_feasible, least_bad)
    return candidates[np.arange(count), choice]


def keep_in_cone(
    velocity: NDArray,
    normals: NDArray,
    bounds: NDArray,
    active: NDArray,
    cap: float,
    spare: float,
) -> NDArray:
    """Where the nearest barrier demands moving away (``b > 0``), tilt the velocity toward
    its normal until every heading between it and the normal can still meet the barrier by
    driving straight: ``|n . e| >= (b + spare) / cap``. A robot turning toward such a command
    (or, backing up, toward its reverse) never passes through the headings at right angles
    to the obstacle, where its wheels cannot move it away."""
    normal, bound = normals[:, 0], np.where(active[:, 0], bounds[:, 0], -np.inf)
    tangent = np.stack([-normal[:, 1], normal[:, 0]], axis=1)
    away = np.einsum("nd,nd->n", velocity, normal)
    across = np.einsum("nd,nd->n", velocity, tangent)
    cosine = np.clip((bound + spare) / cap, 0.0, 1.0)
    tan_limit = np.sqrt(np.maximum(1.0 - cosine**2, 0.0)) / np.maximum(cosine, _EPS)
    room = np.maximum(away, 0.0) * tan_limit
    tilted = np.clip(across, -room, room)
    demanding = bound > 0
    return np.where(
        demanding[:, None], away[:, None] * normal + tilted[:, None] * tangent, velocity
    )


def forward_limits(
    headings: NDArray, normals: NDArray, bounds: NDArray, active: NDArray, cap: float
) -> tuple[NDArray, NDArray]:
    """The forward speeds ``f`` (m/s) along each robot's heading for which the velocity
    ``f e`` keeps every half-plane: ``[low, high]`` (N,), within ``[-cap, cap]``. A
    constraint the heading is nearly perpendicular to cannot be met by ``f`` and is left to
    the turn; where the interval is empty its middle is taken."""
    facing = np.stack([np.cos(headings), np.sin(headings)], axis=1)
    along = np.einsum("nd,nkd->nk", facing, normals)
    usable = active & (np.abs(along) > 1e-3)
    ratio = np.where(usable, bounds / np.where(usable, along, 1.0), 0.0)
    low = np.where(usable & (along > 0), ratio, -np.inf).max(axis=1, initial=-np.inf)
    high = np.where(usable & (along < 0), ratio, np.inf).min(axis=1, initial=np.inf)
    empty = low > high
    middle = 0.5 * (np.clip(low, -cap, cap) + np.clip(high, -cap, cap))
    low = np.where(empty, middle, np.clip(low, -cap, cap))
    high = np.where(empty, middle, np.clip(high, -cap, cap))
    return low, high


class SafetyLayer:
    """The filter with each robot's obstacle-velocity estimates: ``filter`` once per control
    step, between the GRN and the wheel conversion."""

    def __init__(
        self, robot_count: int, body_radius: float, options: SafetyOptions | None = None
    ) -> None:
        self.robot_count, self.body_radius = robot_count, body_radius
        self.options = options or SafetyOptions()
        self.estimator: ObstacleVelocityEstimator | None = None

    def reset(self) -> None:
        self.estimator = None

    def filter(
        self,
        velocity: NDArray,
        positions: NDArray,
        headings: NDArray,
        detections: Detections,
        obstacle_radii: NDArray,
        cap: float,
        period: float,
    ) -> tuple[NDArray, tuple[NDArray, NDArray] | None]:
        """The safe velocity (N, 2) and the forward-speed limits for ``wheel_speeds``, from
        each robot's own obstacle detections this step (never what it was told)."""
        obstacles = len(obstacle_radii)
        if obstacles == 0:
            return velocity, None
        if self.estimator is None:
            self.estimator = ObstacleVelocityEstimator(
                self.robot_count, obstacles, self.options.velocity_window
            )
        options = self.options
        sensed, obstacle_visible, estimates, near = obstacle_tables(
            detections.observers,
            detections.items,
            detections.positions,
            self.estimator.history,
            self.estimator.advance(),
            float(period),
            positions,
            obstacle_radii,
            self.body_radius,
            options.route_distance,
            cap,
            options.gamma,
            options.margin,
        )
        if len(near) == 0:
            return velocity, None
        normals, bounds, gaps, velocities, active = barrier_constraints(
            positions[near],
            sensed[near],
            obstacle_radii,
            obstacle_visible[near],
            estimates[near],
            self.body_radius,
            self.options,
        )
        routed = route_around(
            velocity[near], normals, gaps, velocities, active, self.options.route_distance
        )
        planar = filter_velocity(routed, normals, bounds, active, cap)
        if obstacles > 1:
            planar = self._out_of_pinch(
                planar,
                routed,
                positions[near],
                sensed[near],
                obstacle_radii,
                obstacle_visible[near],
                estimates[near],
                (normals, bounds, active),
                cap,
            )
        safe = velocity.copy()
        safe[near] = keep_in_cone(planar, normals, bounds, active, cap, self.options.spare_speed)
        low = np.full(self.robot_count, -np.inf)
        high = np.full(self.robot_count, np.inf)
        low[near], high[near] = forward_limits(headings[near], normals, bounds, active, cap)
        return safe, (low, high)

    def _out_of_pinch(
        self,
        planar: NDArray,
        routed: NDArray,
        positions: NDArray,
        sensed: NDArray,
        obstacle_radii: NDArray,
        visible: NDArray,
        estimates: NDArray,
        barriers: tuple[NDArray, NDArray, NDArray],
        cap: float,
    ) -> NDArray:
        """``planar`` (the filtered command) re-filtered with the pinch constraint of each
        robot's two nearest sensed obstacles (``pinch_constraint``) where that keeps every
        barrier too. The pinch looks ahead and only steers: where it and the barriers
        cannot all hold, the barriers alone decide, and the wheels' forward limits never
        include it."""
        offsets = positions[:, None, :] - sensed
        surface = np.hypot(offsets[..., 0], offsets[..., 1]) - obstacle_radii
        pair = np.argsort(np.where(visible, surface, np.inf), axis=1)[:, :2]
        rows = np.arange(len(positions))[:, None]
        normal, bound, binds = pinch_constraint(
            positions,
            sensed[rows, pair],
            obstacle_radii[pair],
            estimates[rows, pair],
            visible[rows, pair].all(axis=1),
            self.body_radius,
            self.options,
        )
        pinched = np.flatnonzero(binds)
        if len(pinched) == 0:
            return planar
        bound = np.minimum(bound, self.options.pinch_share * cap)
        normals, bounds, active = (
            np.concatenate([part[pinched], extra[pinched, None]], axis=1)
            for part, extra in zip(barriers, (normal, bound, binds), strict=True)
        )
        steered = filter_velocity(routed[pinched], normals, bounds, active, cap)
        keeps = _slack(steered[:, None, :], normals, bounds, active)[:, 0] >= -1e-9
        out = planar.copy()
        out[pinched[keeps]] = steered[keeps]
        return out


def neighbour_brake(
    positions: NDArray,
    headings: NDArray,
    neighbours: Detections,
    body_radius: float,
    margin: float,
    gamma: float,
    limits: tuple[NDArray, NDArray] | None,
) -> tuple[NDArray, NDArray]:
    """Forward-speed limits (m/s) that keep each robot from driving into the robots it
    senses (range and bearing, never what it was told): toward a neighbour ahead the forward
    speed ``f`` obeys ``f (n . e) >= -gamma h`` with ``h`` the gap beyond contact less
    ``margin`` (m), ``n`` the unit vector from the neighbour to the robot, ``e`` its heading.
    Each robot answers for its own motion only (turning and backing stay free), so two
    robots closing on each other both brake. Combined with ``limits`` (the obstacle layer's,
    or None): the brake lowers the upper bound, but never below the obstacle layer's lower
    one (an obstacle closing in comes first: braking for a neighbour then let it touch)."""
    count = len(positions)
    low = np.full(count, -np.inf) if limits is None else limits[0].copy()
    high = np.full(count, np.inf) if limits is None else limits[1].copy()
    if len(neighbours) == 0:
        return low, high
    return low, brake_bounds(
        positions,
        np.cos(headings),
        np.sin(headings),
        neighbours.observers,
        neighbours.positions,
        body_radius,
        margin,
        gamma,
        low,
        high,
    )
