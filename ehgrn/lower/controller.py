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
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from ehgrn.lower.drive import wheel_speeds
from ehgrn.lower.grn import LowerLayerOptions, diffusion, grn_step
from ehgrn.lower.slots import resolve_claims
from ehgrn.upper.genome import Genome
from ehgrn.upper.options import PatternRequirement, UpperLayerOptions
from ehgrn.upper.pattern import PatternField, generate_patterns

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


@dataclass(frozen=True)
class ControllerSettings:
    max_speed: float  # m/s
    neighbourhood_radius: float  # m, r_n
    control_period: float  # s
    axle_length: float  # m
    wheel_radius: float  # m
    obstacles_in_upper_layer: bool = True
    #: Wheel rims are commanded to at most (1 - margin) * max_speed: contact dynamics were
    #: measured to carry the body up to 1 % past its rims (docs/model.md).
    speed_margin: float = 0.02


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
        self.reset(np.random.default_rng(0))

    def reset(self, rng: np.random.Generator) -> None:
        """Forget every pattern and internal state. ``rng`` is kept for stochastic variants."""
        self.rng = rng
        count = self.robot_count
        self.internal_state = np.zeros((count, 2))
        self.pattern_of = np.full(count, NO_PATTERN, dtype=np.int64)
        self.rank = np.full(count, -1.0)
        self.claims = np.full(count, -1, dtype=np.int64)
        self.organising = np.zeros(count, dtype=bool)
        self.steering_to = np.full((count, 2), np.nan)
        self.patterns: list[PatternField] = []
        self.regenerations = 0
        self._cache: dict[bytes, int] = {}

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
            )
            organisers = np.flatnonzero(members & self.organising)
            self._adopt(organisers, np.full(len(organisers), index))
            self.rank[organisers] = (
                self.regenerations * 1000.0 + targets_known.sum() + obstacles_known.sum()
            )

    def _pattern_index(self, targets: NDArray, obstacles: NDArray, swarm_size: int) -> int:
        key = np.concatenate([targets.ravel(), [np.nan], obstacles.ravel(), [swarm_size]]).tobytes()
        if key not in self._cache:
            self.patterns.append(
                generate_patterns(
                    targets,
                    obstacles,
                    self.genome,
                    swarm_size,
                    self.upper_options,
                    self.requirement,
                )
            )
            self._cache[key] = len(self.patterns) - 1
        return self._cache[key]

    @property
    def leading_pattern(self) -> PatternField | None:
        """The pattern held by most active robots (for observers)."""
        held = self.pattern_of[self.pattern_of >= 0]
        if len(held) == 0:
            return None
        return self.patterns[int(np.bincount(held).argmax())]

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
        left, right = wheel_speeds(
            velocity,
            sensing.headings,
            self.settings.max_speed * (1.0 - self.settings.speed_margin),
            self.settings.axle_length,
            self.settings.wheel_radius,
            arrival_speed=self.lower_options.arrival_speed,
        )
        left[~sensing.active] = 0.0
        right[~sensing.active] = 0.0
        return left, right

    def _relay_patterns(self, sensing: Sensing) -> None:
        """One hop: each robot takes the best-ranked pattern among itself and its neighbours."""
        heard = sensing.radio_links | np.eye(self.robot_count, dtype=bool)
        offered = np.where(heard, self.rank[None, :], -np.inf)
        best = np.argmax(offered, axis=1)
        better = np.flatnonzero(
            (offered[np.arange(self.robot_count), best] > self.rank) & sensing.active
        )
        self._adopt(better, self.pattern_of[best[better]])
        self.rank[better] = self.rank[best[better]]

    def _adopt(self, robots: NDArray[np.int64], patterns: NDArray[np.int64]) -> None:
        """Robots switch to new patterns; each claim moves to the new slot nearest the slot it
        held, so claims follow a pattern that morphs, splits or merges."""
        previous = self.pattern_of[robots]
        self.pattern_of[robots] = patterns
        for old, new in {(int(a), int(b)) for a, b in zip(previous, patterns, strict=True)}:
            movers = robots[(previous == old) & (patterns == new)]
            if old == new:
                continue
            new_slots = self.patterns[new].slots
            held = self.claims[movers]
            if old < 0 or len(new_slots) == 0:
                self.claims[movers] = -1
                continue
            old_slots = self.patterns[old].slots
            valid = (held >= 0) & (held < len(old_slots))
            carried = np.full(len(movers), -1, dtype=np.int64)
            if valid.any():
                where = old_slots[held[valid]]
                carried[valid] = np.argmin(
                    np.linalg.norm(where[:, None] - new_slots[None], axis=2), axis=1
                )
            self.claims[movers] = carried

    def _assign_slots(self, sensing: Sensing) -> None:
        self.steering_to[:] = np.nan
        for index in np.unique(self.pattern_of[(self.pattern_of >= 0) & sensing.active]):
            slots = self.patterns[index].slots
            members = np.flatnonzero((self.pattern_of == index) & sensing.active)
            if len(slots) == 0:
                continue
            self.claims[members] = np.where(
                self.claims[members] >= len(slots), -1, self.claims[members]
            )
            links = sensing.radio_links[np.ix_(members, members)]
            self.claims[members] = resolve_claims(
                sensing.positions[members], slots, self.claims[members], links
            )
            self.steering_to[members] = slots[self.claims[members]]
        self._follow_organisers(sensing)

    def _follow_organisers(self, sensing: Sensing) -> None:
        """Robots without a pattern head for the organising robots they hear, if any."""
        leaders = sensing.radio_links & self.organising[None, :]
        heard = leaders.sum(axis=1)
        lost = sensing.active & (self.pattern_of < 0) & (heard > 0)
        self.steering_to[lost] = (leaders[lost] @ sensing.positions) / heard[lost, None]

    def _diffusion(self, sensing: Sensing) -> NDArray:
        """D of Eqs. 15-16 over robots and obstacles within r_n (obstacles by their surface)."""
        reach = self.settings.neighbourhood_radius
        positions = sensing.positions
        robot_gaps = np.linalg.norm(positions[:, None] - positions[None], axis=2)
        talking = sensing.radio_links & (robot_gaps < reach)
        stopped = (~sensing.active)[None, :] & (robot_gaps < reach)
        np.fill_diagonal(stopped, False)
        obstacle_gaps = (
            np.linalg.norm(positions[:, None] - sensing.obstacle_positions[None], axis=2)
            - sensing.obstacle_radii[None]
        )
        near_obstacle = sensing.obstacle_visible & (obstacle_gaps < reach)
        sources = np.vstack([positions, sensing.obstacle_positions])
        mask = np.hstack([talking | stopped, near_obstacle])
        return diffusion(positions, sources, mask)
