"""The swarm's controllers, one per robot, computed for all robots at once.

Contract (ARGoS style): ``reset(rng)``, ``update_patterns(sensing)`` at the upper-layer rate,
``control_step(sensing)`` at the control rate and ``outbox()`` after it. Each robot uses only
its estimates (its own pose, the targets, obstacles and neighbours it senses, all noisy) and
the messages that reached it (``lower/messages.py``): sightings, the leader and robot count,
the pattern and the slot claims travel one radio hop per control step. The controller knows
nothing of MuJoCo or of the truth; only the simulator fills ``Sensing``.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import linear_sum_assignment

from ehgrn.lower import claims_kernels
from ehgrn.lower.claim_memo import ClaimMemo
from ehgrn.lower.claims import UNCLAIMED, NeighbourClaims, SlotBook, SlotIndex
from ehgrn.lower.drive import wheel_speeds
from ehgrn.lower.drive_kernels import hold_stopped, slot_distances
from ehgrn.lower.grn import LowerLayerOptions, grn_step
from ehgrn.lower.grn_kernels import organisers_heard, pushes
from ehgrn.lower.message_kernels import (
    leaders_of,
    newest_versions,
    organisers,
    record_sightings,
    settle_counts,
)
from ehgrn.lower.messages import (
    NOBODY,
    Detections,
    Election,
    Inbox,
    KnownSightings,
    NeighbourMemory,
    merge_sightings,
    rows_of,
    run_starts,
    subtree_counts,
)
from ehgrn.lower.safety import SafetyLayer, SafetyOptions, neighbour_brake
from ehgrn.upper.genome import Genome
from ehgrn.upper.options import PatternRequirement, UpperLayerOptions
from ehgrn.upper.pattern import ClusterCache, Pattern, PatternField, generate_patterns

NO_PATTERN = -1

#: m, the gap beyond body contact a robot keeps to the robots it senses ahead, plus three
#: sensing standard deviations (``_brake_for_neighbours``)
NEIGHBOUR_MARGIN = 0.02

#: Slot rules: "claims" (decentralised, ``lower/claims.py``), "assignment" (a central
#: minimum-total-squared-distance solve over each pattern's holders, for comparison only),
#: "nearest" (Eq. 20 alone).
SLOT_RULES = ("claims", "assignment", "nearest")


@dataclass(frozen=True)
class Sensing:
    """What one control step gives the robots: estimates and messages only (no truth).

    Positions are world-frame estimates (m) made from each robot's own noisy pose estimate.
    """

    time: float  # s, the shared clock
    positions: NDArray  # (N, 2) m, each robot's estimate of its own position
    headings: NDArray  # (N,) rad, each robot's estimate of its own heading
    active: NDArray[np.bool_]  # (N,) robots still working (stopped ones neither move nor talk)
    targets: Detections  # targets each robot senses within its sensing range
    obstacles: Detections  # obstacles sensed (by their surface) within the sensing range
    obstacle_radii: NDArray  # (O,) m, known sizes of the obstacles, by id
    neighbours: Detections  # robots each robot senses within r_n (range and bearing)
    inbox: Inbox  # the messages that arrived this round


@dataclass(frozen=True)
class ControllerSettings:
    max_speed: float  # m/s
    neighbourhood_radius: float  # m, r_n
    control_period: float  # s
    axle_length: float  # m
    wheel_radius: float  # m
    obstacles_in_upper_layer: bool = True
    #: one of ``SLOT_RULES``
    slot_rule: str = "claims"
    #: Wheel rims are commanded to at most (1 - margin) * max_speed: on the planar base the
    #: body was measured up to 2.5 % past its rims when it re-accelerates (docs/model.md).
    speed_margin: float = 0.04
    #: The obstacle safety layer under the GRN (``lower.safety``); off: the paper's lower layer.
    safety: bool = True
    body_radius: float = 0.037  # m, for the safety layer's barrier
    #: m, std per axis of the sensed positions (the sensor's spec): widens the safety margin
    sensing_noise: float = 0.0
    #: m, the radio's nominal range: a robot takes a slot nobody claims without a neighbour
    #: vouching for it only within this range less r_n (``lower/claims.py``)
    comm_range: float = np.inf
    #: s, how long a robot trusts what it last heard (sightings, leader, neighbours' claims)
    message_memory: float = 1.0
    #: rounds the convergecast count must hold still before a leader uses it (it swings
    #: while the spanning tree rearranges), plus twice the radio's latency in rounds
    count_settle_rounds: int = 10
    #: s, a child counts toward its parent's subtree only if heard this recently
    count_memory: float = 0.25
    #: s, the radio's nominal delay (its spec): a pattern version nobody holds any more is
    #: kept this long plus ``message_memory``, while messages naming it may still arrive
    radio_latency: float = 0.0


class SwarmController:
    """EH-GRN controllers of N robots: upper layer on leading robots, lower layer on all."""

    def __init__(
        self,
        robot_count: int,
        genome: Genome,
        settings: ControllerSettings,
        requirement: PatternRequirement | None = None,
        upper_options: UpperLayerOptions | None = None,
        lower_options: LowerLayerOptions | None = None,
        target_count: int = 1,
        obstacle_count: int = 0,
    ) -> None:
        if settings.slot_rule not in SLOT_RULES:
            raise ValueError(f"slot_rule must be one of {SLOT_RULES}, got {settings.slot_rule!r}")
        self.robot_count = robot_count
        self.genome = genome
        self.settings = settings
        self.requirement = requirement or PatternRequirement()
        # Slots of one pattern stay r_n apart: the neighbour term and the pull agree there.
        self.upper_options = replace(
            upper_options or UpperLayerOptions(), slot_spacing=settings.neighbourhood_radius
        )
        self.lower_options = lower_options or LowerLayerOptions()
        self.safety = (
            SafetyLayer(
                robot_count,
                settings.body_radius,
                SafetyOptions.for_sensing_noise(settings.sensing_noise),
            )
            if settings.safety
            else None
        )
        self.target_count, self.obstacle_count = target_count, obstacle_count
        self.reset(np.random.default_rng(0))

    def reset(self, rng: np.random.Generator) -> None:
        """Forget every pattern, message and internal state. ``rng`` is kept for stochastic
        variants."""
        self.rng = rng
        count = self.robot_count
        self.internal_state = np.zeros((count, 2))
        self.positions = np.zeros((count, 2))
        self.pattern_of = np.full(count, NO_PATTERN, dtype=np.int64)
        self.pattern_stamp = np.full(count, -np.inf)
        self.claim = np.full(count, UNCLAIMED, dtype=np.int64)
        self.claim_distance = np.full(count, np.inf)
        self.swap_with = np.full(count, NOBODY, dtype=np.int64)
        self.vacancy = np.full((count, 2), np.nan)
        self.vacancy_hops = np.zeros(count, dtype=np.int64)
        self.organising = np.zeros(count, dtype=bool)
        self.steering_to = np.full((count, 2), np.nan)
        self.target_stamps = np.full((count, self.target_count), -np.inf)
        self.target_estimates = np.zeros((count, self.target_count, 2))
        self.obstacle_stamps = np.full((count, self.obstacle_count), -np.inf)
        self.obstacle_estimates = np.zeros((count, self.obstacle_count, 2))
        self.election = Election.start(count)
        self.subtree = np.ones(count)
        self.robot_count_estimate = np.zeros(count)  # 0: not settled yet
        self._steady_rounds = np.zeros(count, dtype=np.int64)
        self.memory = NeighbourMemory(
            count,
            self.settings.message_memory,
            (
                "parent",
                "leader",
                "subtree",
                "claim",
                "claim_distance",
                "swap_with",
                "vacancy",
                "vacancy_hops",
                "organising",
                "position",
            ),
        )
        self.patterns: dict[int, PatternField] = {}  # by id, while held or still in flight
        self._held_at: dict[int, float] = {}  # s, when each version was last seen held
        self._slot_indices: dict[int, SlotIndex] = {}  # by pattern id, built on first use
        self._slot_table_cache: tuple | None = None  # see _slot_table
        self._slot_book_cache: tuple | None = None  # see _slot_book
        self._claim_memo = ClaimMemo()  # the last claim round (claim_memo.py)
        self._versions_cache: tuple | None = None  # see _versions
        self.pattern_targets: dict[int, list[tuple[int, ...]]] = {}
        self.pattern_leader: dict[int, int] = {}
        self._next_pattern = 0
        self.regenerations = 0
        self.generations = 0
        self._cache: dict[bytes, int] = {}
        self._clusters = ClusterCache()
        self._listened_at: float | None = None
        self._held_before = (self.pattern_of.copy(), self.claim.copy())
        if self.safety is not None:
            self.safety.reset()

    # Messages ----------------------------------------------------------------------------
    def _listen(self, sensing: Sensing) -> None:
        """One message round: own sightings, then what arrived (one hop)."""
        now, active = sensing.time, sensing.active
        self._listened_at = now
        self._held_before = (self.pattern_of.copy(), self.claim.copy())
        self._make_room(sensing.targets.count, sensing.obstacles.count)
        self.positions = sensing.positions
        for seen, stamps, estimates in (
            (sensing.targets, self.target_stamps, self.target_estimates),
            (sensing.obstacles, self.obstacle_stamps, self.obstacle_estimates),
        ):
            record_sightings(seen.observers, seen.items, seen.positions, stamps, estimates, now)
        inbox = sensing.inbox
        merge_sightings(self.target_stamps, self.target_estimates, inbox, "target_sightings")
        merge_sightings(self.obstacle_stamps, self.obstacle_estimates, inbox, "obstacle_sightings")
        self.organising = organisers(active, sensing.targets.observers)
        self.election.step(
            inbox,
            self.organising,
            active,
            now,
            self.settings.message_memory,
            self.settings.radio_latency,
        )
        self.memory.update(inbox, now)
        if not active.all():
            self.memory.forget(~active)
        subtree = subtree_counts(
            self.memory, self.election.leader, active, now, self.settings.count_memory
        )
        settle_counts(
            subtree,
            self.subtree,
            self._steady_rounds,
            self._settle_rounds(),
            self.robot_count_estimate,
        )
        self.subtree = subtree
        self._adopt_patterns(inbox, active)

    def _settle_rounds(self) -> int:
        """Rounds the count must hold still: ``count_settle_rounds`` plus twice the radio's
        latency in rounds. The convergecast's partial sum grows by one hop of depth per
        round trip (the heartbeat out, the subtree back: 2 (1 + latency rounds)), so each
        partial sum lasts that long and must not pass for the whole count."""
        settings = self.settings
        return settings.count_settle_rounds + 2 * int(
            round(settings.radio_latency / settings.control_period)
        )

    def _make_room(self, targets: int, obstacles: int) -> None:
        """Grow the sightings tables if the world holds more targets or obstacles than the
        controller was built for."""
        count = self.robot_count
        if targets > self.target_count:
            extra = targets - self.target_count
            self.target_stamps = np.hstack([self.target_stamps, np.full((count, extra), -np.inf)])
            self.target_estimates = np.hstack([self.target_estimates, np.zeros((count, extra, 2))])
            self.target_count = targets
        if obstacles > self.obstacle_count:
            extra = obstacles - self.obstacle_count
            self.obstacle_stamps = np.hstack(
                [self.obstacle_stamps, np.full((count, extra), -np.inf)]
            )
            self.obstacle_estimates = np.hstack(
                [self.obstacle_estimates, np.zeros((count, extra, 2))]
            )
            self.obstacle_count = obstacles

    def _adopt_patterns(self, inbox: Inbox, active: NDArray[np.bool_]) -> None:
        """Each robot takes the newest pattern version among its own and those it heard
        (ties: the smaller leader id); its claim moves to the new pattern's nearest slot."""
        if len(inbox) == 0:
            return
        offered, rows = rows_of(inbox.fields, "pattern")
        # a version still in flight after every robot moved past it is outdated: dropped
        ids, leaders = self._versions()
        count = self.robot_count
        robots, versions = np.empty(count, dtype=np.int64), np.empty(count, dtype=np.int64)
        stamps = np.empty(count)
        taken = newest_versions(
            inbox.receivers,
            rows,
            offered,
            rows_of(inbox.fields, "pattern_stamp")[0],
            ids,
            leaders,
            active,
            self.pattern_stamp,
            robots,
            versions,
            stamps,
        )
        if taken:
            self._hold(robots[:taken], versions[:taken], stamps[:taken])

    def _versions(self) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        """The pattern copies' ids (ascending) and their leaders, rebuilt only when the set
        of copies changed."""
        key = tuple(self.patterns)
        if self._versions_cache is None or self._versions_cache[0] != key:
            ids = np.array(sorted(key), dtype=np.int64)
            leaders = np.array([self.pattern_leader[int(i)] for i in ids], dtype=np.int64)
            self._versions_cache = (key, (ids, leaders))
        return self._versions_cache[1]

    def _hold(self, robots: NDArray[np.int64], patterns: NDArray[np.int64], stamps) -> None:
        """``robots`` take pattern copies ``patterns``; a robot keeps its claim until then,
        and carries it to the new copy's slot nearest the old one (issue 9, item 5)."""
        changed = self.pattern_of[robots] != patterns
        for index in np.unique(patterns[changed]):
            movers = robots[changed & (patterns == index)]
            slot_index = self._slot_index(int(index))
            slots = slot_index.slots
            if len(slots) == 0:
                self.claim[movers] = UNCLAIMED
                continue
            old = self._claimed_points(movers)
            anchor = np.where(np.isfinite(old), old, self.positions[movers])
            _, nearest = slot_index.tree.query(anchor)
            self.claim[movers] = nearest
            self.claim_distance[movers] = np.linalg.norm(
                self.positions[movers] - slots[nearest], axis=1
            )
        self.pattern_of[robots] = patterns
        self.pattern_stamp[robots] = stamps

    def _slot_index(self, pattern: int) -> SlotIndex:
        """Pattern ``pattern``'s slots with their KD-tree (built once per pattern copy)."""
        if pattern not in self._slot_indices:
            self._slot_indices[pattern] = SlotIndex.of(self.patterns[pattern].slots)
        return self._slot_indices[pattern]

    def _claimed_points(self, robots: NDArray[np.int64]) -> NDArray:
        """The position (m) of each robot's claimed slot on the copy it holds (NaN: none)."""
        return claims_kernels.claimed_points(
            robots, self.pattern_of, self.claim, *self._slot_table()
        )

    def _slot_table(self) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray, NDArray]:
        """Every pattern copy's slots stacked (ids ascending; first row and count of each),
        rebuilt only when the set of copies changed: one lookup serves all robots."""
        key = tuple(self.patterns)
        if self._slot_table_cache is None or self._slot_table_cache[0] != key:
            ids = np.array(sorted(key), dtype=np.int64)
            slots = [self.patterns[int(index)].slots for index in ids]
            sizes = np.array([len(s) for s in slots], dtype=np.int64)
            starts = np.cumsum(sizes) - sizes
            table = np.vstack([*slots, np.zeros((0, 2))])
            self._slot_table_cache = (key, (ids, starts, sizes, table))
        return self._slot_table_cache[1]

    def outbox(self) -> dict[str, NDArray]:
        """Every robot's broadcast for this round (one bounded row per robot)."""
        claim = self._claimed_points(np.arange(self.robot_count))
        return {
            "position": self.positions.copy(),
            "organising": self.organising.copy(),
            "target_sightings": KnownSightings.of(self.target_stamps, self.target_estimates),
            "obstacle_sightings": KnownSightings.of(self.obstacle_stamps, self.obstacle_estimates),
            "leader": self.election.leader.copy(),
            "leader_stamp": self.election.stamp.copy(),
            "hop": self.election.hop.copy(),
            "parent": self.election.parent.copy(),
            "subtree": self.subtree.copy(),
            "pattern": self.pattern_of.copy(),
            "pattern_stamp": self.pattern_stamp.copy(),
            "claim": claim,
            "claim_distance": np.where(np.isfinite(claim[:, 0]), self.claim_distance, np.inf),
            "swap_with": self.swap_with.copy(),
            "vacancy": self.vacancy.copy(),
            "vacancy_hops": self.vacancy_hops.copy(),
        }

    # Upper layer -------------------------------------------------------------------------
    def update_patterns(self, sensing: Sensing) -> None:
        """Each leading robot (an organiser that heard of no organiser with a smaller id)
        regenerates the pattern from what it knows: its fresh sightings and its subtree's
        robot count. Other robots receive it hop by hop."""
        self._listen(sensing)
        self.regenerations += 1
        self._regenerate(self._leaders())

    def _leaders(self) -> NDArray[np.int64]:
        """Organisers that heard of no organiser with a smaller id and know the count."""
        return leaders_of(self.organising, self.election.leader, self.robot_count_estimate)

    def _regenerate(self, leaders: NDArray[np.int64]) -> None:
        """Each of ``leaders`` takes the pattern of what it knows now (a kept copy when its
        inputs did not change). They take them in one ``_hold``, which equals one after
        another: a robot's move to its new copy reads only its own claim and copy."""
        now = self._listened_at
        fresh = now - self.settings.message_memory - 1e-9
        indices = np.empty(len(leaders), dtype=np.int64)
        for at, robot in enumerate(leaders):
            targets_known = self.target_stamps[robot] >= fresh
            obstacles_known = self.obstacle_stamps[robot] >= fresh
            if not self.settings.obstacles_in_upper_layer:
                obstacles_known[:] = False
            indices[at] = self._pattern_index(
                self.target_estimates[robot, targets_known],
                self.obstacle_estimates[robot, obstacles_known],
                int(round(self.robot_count_estimate[robot])),
                np.flatnonzero(targets_known),
                int(robot),
            )
        self._hold(leaders, indices, np.full(len(leaders), now))
        self._forget_unheld()

    def _forget_unheld(self) -> None:
        """Drop patterns no robot holds any more, so a long run keeps only what is in use;
        but not while a message naming one may still be in flight (``_in_flight``)."""
        held = set(np.unique(self.pattern_of[self.pattern_of >= 0]).tolist())
        live = self._in_flight(held)
        for index in [index for index in self.patterns if index not in live]:
            del self.patterns[index]
            del self.pattern_targets[index]
            del self.pattern_leader[index]
            self._slot_indices.pop(index, None)
            self._held_at.pop(index, None)
        self._cache = {key: index for key, index in self._cache.items() if index in held}

    def _in_flight(self, held: set[int]) -> set[int]:
        """The versions ``held`` now, and under a radio latency those held within the
        latency plus the message memory (s; the memory covers the time between two checks):
        a version dropped sooner is refused by every robot it reaches later, and with a
        latency of an upper-layer period or more no copy would ever travel a hop
        (docs/model.md, "Latency"). Without latency a message is read the round after it
        was sent, before any check, so only held versions are kept. Only held versions are
        reused for a regeneration with the same inputs: a kept one never changes ids."""
        if self.settings.radio_latency <= 0:
            return held
        now = self._listened_at
        for index in held:
            self._held_at[index] = now
        horizon = now - self.settings.radio_latency - self.settings.message_memory - 1e-9
        return held | {index for index, at in self._held_at.items() if at >= horizon}

    def _pattern_index(
        self,
        targets: NDArray,
        obstacles: NDArray,
        swarm_size: int,
        target_ids: NDArray,
        leader: int,
    ) -> int:
        key = np.concatenate(
            [targets.ravel(), [np.nan], obstacles.ravel(), [swarm_size, leader]]
        ).tobytes()
        if key not in self._cache:
            index = self._next_pattern
            self._next_pattern += 1
            self.generations += 1
            field = generate_patterns(
                targets,
                obstacles,
                self.genome,
                swarm_size,
                self.upper_options,
                self.requirement,
                cache=self._clusters,
            )
            self.patterns[index] = field
            self.pattern_targets[index] = [
                tuple(target_ids[p.targets].tolist()) for p in field.patterns
            ]
            self.pattern_leader[index] = leader
            self._cache[key] = index
        return self._cache[key]

    def held_patterns(self) -> list[Pattern]:
        """Every distinct pattern the working swarm holds, newest version first; a pattern
        enclosing the same targets as another counted once (for observers)."""
        seen: dict[tuple, Pattern] = {}
        held = np.unique(self.pattern_of[self.pattern_of >= 0])
        for index in sorted(held.tolist(), reverse=True):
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
        if sensing.time != self._listened_at:
            self._listen(sensing)
            waiting = self._leaders()
            waiting = waiting[self.pattern_of[waiting] < 0]
            if len(waiting):  # a new leader does not wait for the upper-layer tick
                self._regenerate(waiting)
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
        cap = self.settings.max_speed * (1.0 - self.settings.speed_margin)
        limits = None
        if self.safety is not None:
            velocity, limits = self.safety.filter(
                velocity,
                sensing.positions,
                sensing.headings,
                sensing.obstacles,
                sensing.obstacle_radii,
                cap,
                self.settings.control_period,
            )
        if self.safety is not None:
            limits = self._brake_for_neighbours(sensing, limits)
        left, right = wheel_speeds(
            velocity,
            sensing.headings,
            cap,
            self.settings.axle_length,
            self.settings.wheel_radius,
            arrival_speed=self.lower_options.arrival_speed,
            forward_limits=limits,
            slot_distance=slot_distances(sensing.positions, self.steering_to),
            hold_distance=self.lower_options.hold_distance,
        )
        hold_stopped(sensing.active, self.internal_state, left, right)
        return left, right

    def _brake_for_neighbours(
        self, sensing: Sensing, limits: tuple[NDArray, NDArray] | None
    ) -> tuple[NDArray, NDArray]:
        """The safety layer's forward limits tightened so that no robot drives into a robot
        it senses (``lower.safety.neighbour_brake``): the D term of Eqs. 15-16 alone let
        robots crossing the ring under latency run into the ones on it (docs/model.md,
        "Robot collisions")."""
        options = self.safety.options
        return neighbour_brake(
            sensing.positions,
            sensing.headings,
            sensing.neighbours,
            self.settings.body_radius,
            NEIGHBOUR_MARGIN + 3.0 * self.settings.sensing_noise,
            options.gamma,
            limits,
        )

    def _assign_slots(self, sensing: Sensing) -> None:
        """Each robot steers to the slot it claims on the pattern copy it holds."""
        self.steering_to[:] = np.nan
        holding = (self.pattern_of >= 0) & sensing.active
        rule = self.settings.slot_rule
        self.vacancy[:] = np.nan
        if rule == "claims":
            self._claim_all(sensing.positions, holding)
        else:
            self._assign_centrally(sensing.positions, holding, rule)
        self._follow_organisers(sensing)

    def _assign_centrally(self, positions: NDArray, holding: NDArray[np.bool_], rule: str) -> None:
        """The comparison rules, pattern by pattern: "assignment" (one central solve over a
        pattern's holders) or "nearest" (Eq. 20)."""
        for index, group in _groups(self.pattern_of, holding):
            slots = self._slot_index(int(index)).slots
            if len(slots) == 0:
                continue
            if rule == "assignment":
                claims = _central_assignment(positions[group], slots)
            else:
                _, claims = self._slot_index(index).tree.query(positions[group])
            self.claim[group] = claims
            given = claims >= 0
            self.steering_to[group[given]] = slots[claims[given]]
            self.claim_distance[group] = np.linalg.norm(
                positions[group] - slots[np.maximum(claims, 0)], axis=1
            )

    def _claim_all(self, positions: NDArray, holding: NDArray[np.bool_]) -> None:
        """One claim round over the holders of every pattern copy at once
        (``claims.claim_round``, not recomputed on the last round's inputs: ``ClaimMemo``);
        a robot left without a claim steers to its nearest slot (Eq. 20) without claiming
        it, so it stays by the pattern until it learns of a free slot. Holders of a copy
        without slots keep their state."""
        ids, book = self._slot_book(claims_kernels.held_copies(holding, self.pattern_of))
        if book is None:
            return
        pattern_before, claim_before = self._held_before
        robots, groups, current, previous, steady = claims_kernels.claim_holders(
            holding, self.pattern_of, ids, pattern_before, claim_before, self.claim, self.swap_with
        )
        result = self._claim_memo.claim_round(
            positions,
            robots,
            groups,
            current,
            book,
            self._heard_claims(),
            previous,
            steady,
            self._verify_range(),
        )
        claims_kernels.keep_claims(
            robots,
            groups,
            book.slots,
            book.starts,
            positions,
            result.claims,
            result.proposals,
            result.vacancies,
            result.vacancy_hops,
            result.nearest,
            self.claim,
            self.swap_with,
            self.vacancy,
            self.vacancy_hops,
            self.steering_to,
            self.claim_distance,
        )

    def _slot_book(self, ids: NDArray[np.int64]) -> tuple[NDArray[np.int64], SlotBook | None]:
        """The pattern copies among ``ids`` (ascending) that have slots, and their slots in
        one book (None: no slots at all), rebuilt only when the set of copies changed."""
        key = tuple(ids.tolist())
        if self._slot_book_cache is None or self._slot_book_cache[0] != key:
            indices = {index: self._slot_index(index) for index in key}
            kept = [index for index in key if len(indices[index].slots)]
            book = SlotBook.of([indices[index] for index in kept]) if kept else None
            self._slot_book_cache = (key, (np.array(kept, dtype=np.int64), book))
        return self._slot_book_cache[1]

    def _verify_range(self) -> float:
        """m: a robot on a slot this near is heard (radio range less r_n, at least r_n)."""
        reach = self.settings.neighbourhood_radius
        return max(self.settings.comm_range - reach, reach)

    def _heard_claims(self) -> NeighbourClaims:
        memory = self.memory
        if len(memory) == 0:
            none = np.zeros(0, dtype=np.int64)
            return NeighbourClaims(
                none, none, np.zeros((0, 2)), np.zeros(0), np.zeros((0, 2)), none
            )
        return NeighbourClaims(
            memory.receivers,
            memory.senders,
            memory.values["claim"],
            memory.values["claim_distance"],
            memory.values["position"],
            memory.values["swap_with"],
            memory.values["vacancy"],
            memory.values["vacancy_hops"],
        )

    def _follow_organisers(self, sensing: Sensing) -> None:
        """Robots without a pattern head for the organising robots they heard of lately."""
        lost = sensing.active & (self.pattern_of < 0)
        if not lost.any() or len(self.memory) == 0:
            return
        memory = self.memory
        organisers_heard(
            memory.receivers,
            memory.values["organising"],
            memory.values["position"],
            lost,
            self.steering_to,
        )

    def _diffusion(self, sensing: Sensing) -> NDArray:
        """D of Eqs. 15-16 over the robots and obstacles each robot senses within r_n
        (obstacles by their surface), from its own estimates."""
        robots, obstacles = sensing.neighbours, sensing.obstacles
        return pushes(
            sensing.positions,
            robots.observers,
            robots.positions,
            obstacles.observers,
            obstacles.items,
            obstacles.positions,
            sensing.obstacle_radii,
            self.settings.neighbourhood_radius,
        )


def _groups(keys: NDArray[np.int64], where: NDArray[np.bool_]):
    """``(key, rows)`` for each distinct value of ``keys`` among the rows ``where`` is true,
    ascending by key; ``rows`` ascending (one sort: O(n log n), not one pass per key)."""
    rows = np.flatnonzero(where)
    if len(rows) == 0:
        return iter(())
    rows = rows[np.argsort(keys[rows], kind="stable")]
    starts = run_starts(keys[rows])
    return zip(keys[rows[starts]].tolist(), np.split(rows, starts[1:]), strict=True)


def _central_assignment(positions: NDArray, slots: NDArray) -> NDArray[np.int64]:
    """The central comparison: one solve minimising the total squared distance (O(N^3))."""
    costs = np.sum((positions[:, None, :] - slots[None]) ** 2, axis=2)
    rows, columns = linear_sum_assignment(costs)
    claims = np.full(len(positions), UNCLAIMED, dtype=np.int64)
    claims[rows] = columns
    return claims
