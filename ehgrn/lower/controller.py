"""The swarm's controllers, one per robot, computed for all robots at once.

Contract (ARGoS style): ``reset(rng)``, ``update_patterns(sensing)`` at the upper-layer rate
and ``control_step(sensing)`` at the control rate. Each robot uses only what it senses
(targets and obstacles within ``sensing_range``, stopped robots within r_n) and what its
radio neighbours (within ``comm_range``) told it: their positions and the pattern they hold.
The controller knows nothing of MuJoCo; only the simulator fills ``Sensing``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linear_sum_assignment
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from ehgrn.geometry import pairwise_distances
from ehgrn.lower.drive import wheel_speeds
from ehgrn.lower.grn import LowerLayerOptions, diffusion, grn_step
from ehgrn.lower.safety import SafetyLayer
from ehgrn.lower.slots import nearest_slots
from ehgrn.upper.genome import Genome
from ehgrn.upper.options import PatternRequirement, UpperLayerOptions
from ehgrn.upper.pattern import Pattern, PatternField, generate_patterns

NO_PATTERN = -1


@dataclass(frozen=True)
class Sensing:
    """What the robots' sensors and radios give at one instant (filled by the simulator)."""

    time: float  # s
    positions: NDArray  # (N, 2) m, own localisation
    headings: NDArray  # (N,) rad
    active: NDArray[np.bool_]  # (N,) robots still working (stopped ones neither move nor talk)
    target_positions: NDArray  # (T, 2) m, readable only where visible
    target_visible: NDArray[np.bool_]  # (N, T) within sensing range
    obstacle_positions: NDArray  # (O, 2) m
    obstacle_radii: NDArray  # (O,) m
    obstacle_visible: NDArray[np.bool_]  # (N, O) within sensing range
    radio_links: NDArray[np.bool_]  # (N, N) within comm range, both active, no self-links
    robot_distances: NDArray | None = None  # (N, N) m, range-and-bearing sensing of robots
    obstacle_distances: NDArray | None = None  # (N, O) m, to obstacle centres

    def __post_init__(self) -> None:
        """Distance tables the filler did not supply are derived once, here."""
        if self.robot_distances is None:
            object.__setattr__(
                self, "robot_distances", pairwise_distances(self.positions, self.positions)
            )
        if self.obstacle_distances is None:
            object.__setattr__(
                self,
                "obstacle_distances",
                pairwise_distances(self.positions, self.obstacle_positions),
            )


@dataclass(frozen=True)
class ControllerSettings:
    max_speed: float  # m/s
    neighbourhood_radius: float  # m, r_n
    control_period: float  # s
    axle_length: float  # m
    wheel_radius: float  # m
    obstacles_in_upper_layer: bool = True
    #: "assignment": slots assigned by the organisers (minimum total squared distance);
    #: "nearest": every robot takes its nearest slot, the paper's Eq. 20 alone.
    slot_rule: str = "assignment"
    #: Wheel rims are commanded to at most (1 - margin) * max_speed: contact dynamics were
    #: measured to carry the body up to 1 % past its rims (docs/model.md).
    speed_margin: float = 0.02
    #: The obstacle safety layer under the GRN (``lower.safety``); off: the paper's lower layer.
    safety: bool = True
    body_radius: float = 0.037  # m, for the safety layer's barrier


class SwarmController:
    """EH-GRN controllers of N robots: upper layer on organising robots, lower layer on all."""

    def __init__(
        self,
        robot_count: int,
        genome: Genome,
        settings: ControllerSettings,
        requirement: PatternRequirement | None = None,
        upper_options: UpperLayerOptions | None = None,
        lower_options: LowerLayerOptions | None = None,
    ) -> None:
        self.robot_count = robot_count
        self.genome = genome
        self.settings = settings
        self.requirement = requirement or PatternRequirement()
        self.upper_options = upper_options or UpperLayerOptions()
        self.lower_options = lower_options or LowerLayerOptions()
        self.safety = SafetyLayer(robot_count, settings.body_radius) if settings.safety else None
        self.reset(np.random.default_rng(0))

    def reset(self, rng: np.random.Generator) -> None:
        """Forget every pattern and internal state. ``rng`` is kept for stochastic variants."""
        self.rng = rng
        count = self.robot_count
        self.internal_state = np.zeros((count, 2))
        self.pattern_of = np.full(count, NO_PATTERN, dtype=np.int64)
        self.rank = np.full(count, -1.0)
        self.assigned_pattern = np.full(count, NO_PATTERN, dtype=np.int64)
        self.assigned_slot = np.zeros(count, dtype=np.int64)
        self.organising = np.zeros(count, dtype=bool)
        self.steering_to = np.full((count, 2), np.nan)
        self.patterns: dict[int, PatternField] = {}  # by id, only while some robot holds it
        self.pattern_targets: dict[int, list[tuple[int, ...]]] = {}
        self._next_pattern = 0
        self.regenerations = 0
        self._cache: dict[bytes, int] = {}
        if self.safety is not None:
            self.safety.reset()

    # Upper layer -------------------------------------------------------------------------
    def update_patterns(self, sensing: Sensing) -> None:
        """Each organising robot regenerates the pattern from what its radio component knows.

        Sightings of targets and obstacles and the number of working robots flood through
        the radio graph, so every robot of a connected component ends with the same inputs
        (their converged value is taken here); the organising robots of a component then
        share one computation, whose result would be identical for each.
        """
        self.regenerations += 1
        self.organising = sensing.active & sensing.target_visible.any(axis=1)
        obstacle_seen = sensing.obstacle_visible
        if not self.settings.obstacles_in_upper_layer:
            obstacle_seen = np.zeros_like(obstacle_seen)
        links = sensing.radio_links & sensing.active[:, None] & sensing.active[None, :]
        _, component = connected_components(csr_matrix(links), directed=False)
        component = np.where(sensing.active, component, -1)
        for label in np.unique(component[self.organising]):
            members = component == label
            targets_known = sensing.target_visible[members].any(axis=0)
            obstacles_known = obstacle_seen[members].any(axis=0)
            index = self._pattern_index(
                sensing.target_positions[targets_known],
                sensing.obstacle_positions[obstacles_known],
                int(members.sum()),
                np.flatnonzero(targets_known),
            )
            organisers = members & self.organising
            self.pattern_of[organisers] = index
            self._assign(np.flatnonzero(members), index, sensing.positions)
            self.rank[organisers] = (
                self.regenerations * 1000.0 + targets_known.sum() + obstacles_known.sum()
            )
        self._forget_unheld()

    def _forget_unheld(self) -> None:
        """Drop patterns no robot holds any more, so a long run keeps only what is in use."""
        held = np.concatenate([self.pattern_of, self.assigned_pattern])
        live = set(np.unique(held[held >= 0]).tolist())
        for index in [index for index in self.patterns if index not in live]:
            del self.patterns[index]
            del self.pattern_targets[index]
        self._cache = {key: index for key, index in self._cache.items() if index in live}

    def _assign(self, members: NDArray[np.int64], index: int, positions: NDArray) -> None:
        """The organisers know every member's position from the component's messages; they
        give each member a slot, minimising the total squared distance (Hungarian method).
        The assignment stands while the pattern and the group stay the same."""
        slots = self.patterns[index].slots
        unchanged = np.all(self.assigned_pattern[members] == index) and (
            np.count_nonzero(self.assigned_pattern == index) == len(members)
        )
        if len(slots) == 0 or unchanged:
            return
        costs = np.sum((positions[members, None, :] - slots[None]) ** 2, axis=2)
        rows, columns = linear_sum_assignment(costs)
        self.assigned_pattern[members[rows]] = index
        self.assigned_slot[members[rows]] = columns

    def _pattern_index(
        self, targets: NDArray, obstacles: NDArray, swarm_size: int, target_ids: NDArray
    ) -> int:
        key = np.concatenate([targets.ravel(), [np.nan], obstacles.ravel(), [swarm_size]]).tobytes()
        if key not in self._cache:
            index = self._next_pattern
            self._next_pattern += 1
            field = generate_patterns(
                targets, obstacles, self.genome, swarm_size, self.upper_options, self.requirement
            )
            self.patterns[index] = field
            self.pattern_targets[index] = [
                tuple(target_ids[p.targets].tolist()) for p in field.patterns
            ]
            self._cache[key] = index
        return self._cache[key]

    def held_patterns(self) -> list[Pattern]:
        """Every distinct pattern the working swarm holds: those of all its radio components,
        a pattern enclosing the same targets as another counted once (for observers)."""
        seen: dict[tuple, Pattern] = {}
        for index in np.unique(self.pattern_of[self.pattern_of >= 0]):
            for pattern, targets in zip(
                self.patterns[index].patterns, self.pattern_targets[index], strict=True
            ):
                seen.setdefault(targets, pattern)
        return list(seen.values())

    @property
    def leading_pattern(self) -> PatternField | None:
        """The pattern held by most active robots (for observers)."""
        held, counts = np.unique(self.pattern_of[self.pattern_of >= 0], return_counts=True)
        if len(held) == 0:
            return None
        return self.patterns[int(held[np.argmax(counts)])]

    # Lower layer -------------------------------------------------------------------------
    def control_step(self, sensing: Sensing) -> tuple[NDArray, NDArray]:
        """Wheel angular speeds (rad/s) for every robot, left and right."""
        self._relay_patterns(sensing)
        self._assign_slots(sensing)
        diffused = self._diffusion(sensing)
        velocity, self.internal_state = grn_step(
            sensing.positions,
            self.internal_state,
            self.steering_to,
            diffused,
            self.lower_options,
            self.settings.control_period,
        )
        self.internal_state[~sensing.active] = 0.0
        cap = self.settings.max_speed * (1.0 - self.settings.speed_margin)
        limits = None
        if self.safety is not None:
            velocity, limits = self.safety.filter(
                velocity,
                sensing.positions,
                sensing.headings,
                sensing.obstacle_positions,
                sensing.obstacle_radii,
                sensing.obstacle_visible,
                cap,
                self.settings.control_period,
            )
        left, right = wheel_speeds(
            velocity,
            sensing.headings,
            cap,
            self.settings.axle_length,
            self.settings.wheel_radius,
            arrival_speed=self.lower_options.arrival_speed,
            forward_limits=limits,
            slot_distance=np.hypot(*(sensing.positions - self.steering_to).T),
            hold_distance=self.lower_options.hold_distance,
        )
        left[~sensing.active] = 0.0
        right[~sensing.active] = 0.0
        return left, right

    def _relay_patterns(self, sensing: Sensing) -> None:
        """One hop: each robot takes the best-ranked pattern among itself and its neighbours
        (the message carries the slots and the organisers' slot assignment)."""
        working = self.rank[sensing.active]
        if len(working) == 0 or np.all(working == working[0]):
            return
        heard = sensing.radio_links | np.eye(self.robot_count, dtype=bool)
        offered = np.where(heard, self.rank[None, :], -np.inf)
        best = np.argmax(offered, axis=1)
        better = (offered[np.arange(self.robot_count), best] > self.rank) & sensing.active
        self.pattern_of[better] = self.pattern_of[best[better]]
        self.rank[better] = self.rank[best[better]]

    def _assign_slots(self, sensing: Sensing) -> None:
        """Each robot steers to the slot its pattern's message assigns it; a robot the message
        has no slot for (or every robot, under ``slot_rule = "nearest"``) takes its nearest
        slot (Eq. 20)."""
        self.steering_to[:] = np.nan
        holding = (self.pattern_of >= 0) & sensing.active
        assigned = holding & (self.assigned_pattern == self.pattern_of)
        if self.settings.slot_rule != "assignment":
            assigned[:] = False
        for index in np.unique(self.pattern_of[holding]):
            slots = self.patterns[index].slots
            if len(slots) == 0:
                continue
            group = holding & (self.pattern_of == index)
            given = group & assigned
            self.steering_to[given] = slots[self.assigned_slot[given]]
            left = group & ~assigned
            if left.any():
                self.steering_to[left] = slots[nearest_slots(sensing.positions[left], slots)]
        self._follow_organisers(sensing)

    def _follow_organisers(self, sensing: Sensing) -> None:
        """Robots without a pattern head for the organising robots they hear, if any."""
        if np.all(self.pattern_of[sensing.active] >= 0):
            return
        leaders = sensing.radio_links & self.organising[None, :]
        heard = leaders.sum(axis=1)
        lost = sensing.active & (self.pattern_of < 0) & (heard > 0)
        self.steering_to[lost] = (leaders[lost] @ sensing.positions) / heard[lost, None]

    def _diffusion(self, sensing: Sensing) -> NDArray:
        """D of Eqs. 15-16 over robots and obstacles within r_n (obstacles by their surface)."""
        reach = self.settings.neighbourhood_radius
        positions = sensing.positions
        robot_gaps = sensing.robot_distances
        talking = sensing.radio_links & (robot_gaps < reach)
        stopped = (~sensing.active)[None, :] & (robot_gaps < reach)
        np.fill_diagonal(stopped, False)
        obstacle_gaps = sensing.obstacle_distances - sensing.obstacle_radii[None]
        near_obstacle = sensing.obstacle_visible & (obstacle_gaps < reach)
        sources = np.vstack([positions, sensing.obstacle_positions])
        mask = np.hstack([talking | stopped, near_obstacle])
        return diffusion(positions, sources, mask)
