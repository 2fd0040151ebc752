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

from ehgrn.geometry import pairs_between, pairs_within
from ehgrn.lower.drive import wheel_speeds
from ehgrn.lower.grn import LowerLayerOptions, diffusion, grn_step
from ehgrn.lower.slots import nearest_slots
from ehgrn.upper.genome import Genome
from ehgrn.upper.options import PatternRequirement, UpperLayerOptions
from ehgrn.upper.pattern import Pattern, PatternField, generate_patterns

NO_PATTERN = -1


@dataclass(frozen=True)
class Sensing:
    """What the robots' sensors and radios give at one instant (filled by the simulator).

    Every relation between robots, and between robots and targets or obstacles, is an edge
    list, never an (N, N) table: the cost of a step grows with the robots and their
    neighbours, not with the square of the swarm. Pairs are sorted by their first column,
    then their second.
    """

    time: float  # s
    positions: NDArray  # (N, 2) m, own localisation
    headings: NDArray  # (N,) rad
    active: NDArray[np.bool_]  # (N,) robots still working (stopped ones neither move nor talk)
    target_positions: NDArray  # (T, 2) m, readable only where sensed
    target_pairs: NDArray[np.int64]  # (K, 2) robot, target: the target is within sensing range
    obstacle_positions: NDArray  # (O, 2) m
    obstacle_radii: NDArray  # (O,) m
    obstacle_pairs: NDArray[np.int64]  # (G, 2) robot, obstacle: its surface within sensing range
    obstacle_distances: NDArray  # (G,) m, robot to obstacle centre, per obstacle pair
    radio_pairs: NDArray[np.int64]  # (E, 2) i -> j: j within comm range, both active, i != j
    radio_distances: NDArray  # (E,) m, per radio pair
    neighbour_pairs: NDArray[np.int64]  # (F, 2) i, j: j within r_n of i (working or not), i != j
    neighbour_distances: NDArray  # (F,) m, range-and-bearing distance, per neighbour pair

    @property
    def target_visible(self) -> NDArray[np.bool_]:
        """(N, T) which targets each robot senses (for observers and tests, not the loop)."""
        return _dense(self.target_pairs, len(self.positions), len(self.target_positions))

    @property
    def obstacle_visible(self) -> NDArray[np.bool_]:
        """(N, O) which obstacles each robot senses (for observers and tests, not the loop)."""
        return _dense(self.obstacle_pairs, len(self.positions), len(self.obstacle_positions))


def _dense(pairs: NDArray[np.int64], rows: int, columns: int) -> NDArray[np.bool_]:
    table = np.zeros((rows, columns), dtype=bool)
    table[pairs[:, 0], pairs[:, 1]] = True
    return table


def sense(
    time: float,
    positions: NDArray,
    headings: NDArray,
    active: NDArray[np.bool_],
    target_positions: NDArray,
    obstacle_positions: NDArray,
    obstacle_radii: NDArray,
    sensing_range: float,
    comm_range: float,
    neighbourhood_radius: float,
) -> Sensing:
    """Ideal sensing from true poses (KD-trees, O(N log N + pairs)): targets and obstacle
    surfaces within ``sensing_range``, radio links within ``comm_range`` between working
    robots, and every robot within ``neighbourhood_radius`` (r_n) of another, all in m."""
    target_pairs, _ = pairs_between(positions, target_positions, sensing_range)
    reach = sensing_range + (float(np.max(obstacle_radii)) if len(obstacle_radii) else 0.0)
    obstacle_pairs, obstacle_distances = pairs_between(positions, obstacle_positions, reach)
    seen = obstacle_distances - obstacle_radii[obstacle_pairs[:, 1]] <= sensing_range
    near, distances = pairs_within(positions, max(comm_range, neighbourhood_radius))
    talking = active[near[:, 0]] & active[near[:, 1]] & (distances <= comm_range)
    close = distances <= neighbourhood_radius
    return Sensing(
        time=time,
        positions=positions,
        headings=headings,
        active=active,
        target_positions=target_positions,
        target_pairs=target_pairs,
        obstacle_positions=obstacle_positions,
        obstacle_radii=obstacle_radii,
        obstacle_pairs=obstacle_pairs[seen],
        obstacle_distances=obstacle_distances[seen],
        radio_pairs=near[talking],
        radio_distances=distances[talking],
        neighbour_pairs=near[close],
        neighbour_distances=distances[close],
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
    #: The central assignment (O(n^3)) runs only for groups of at most this many robots;
    #: larger groups take their nearest slots (Eq. 20).
    assignment_limit: int = 100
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
        self.assigned_pattern = np.full(count, NO_PATTERN, dtype=np.int64)
        self.assigned_slot = np.zeros(count, dtype=np.int64)
        self.organising = np.zeros(count, dtype=bool)
        self.steering_to = np.full((count, 2), np.nan)
        self.patterns: dict[int, PatternField] = {}  # by id, only while some robot holds it
        self.pattern_targets: dict[int, list[tuple[int, ...]]] = {}
        self._next_pattern = 0
        self.regenerations = 0
        self._cache: dict[bytes, int] = {}
        self._slot_table = _slot_table({})
        self._assigned_counts: dict[int, int] = {}

    # Upper layer -------------------------------------------------------------------------
    def update_patterns(self, sensing: Sensing) -> None:
        """Each organising robot regenerates the pattern from what its radio component knows.

        Sightings of targets and obstacles and the number of working robots flood through
        the radio graph, so every robot of a connected component ends with the same inputs
        (their converged value is taken here); the organising robots of a component then
        share one computation, whose result would be identical for each. Components come
        from the radio edge list (O(N + E)); each component's sightings from the pair lists.
        """
        self.regenerations += 1
        count = self.robot_count
        active = sensing.active
        sights = sensing.target_pairs
        self.organising = active & (np.bincount(sights[:, 0], minlength=count) > 0)
        obstacle_sights = sensing.obstacle_pairs
        if not self.settings.obstacles_in_upper_layer:
            obstacle_sights = obstacle_sights[:0]
        component = radio_components(sensing.radio_pairs, active)
        labels = np.unique(component[self.organising])
        if len(labels) == 0:
            self._forget_unheld()
            return
        members_of = _groups(component, labels)
        targets_of = _groups_of_pairs(component, sights, labels, active)
        obstacles_of = _groups_of_pairs(component, obstacle_sights, labels, active)
        self._assigned_counts = _counts(self.assigned_pattern)
        for members, targets_known, obstacles_known in zip(
            members_of, targets_of, obstacles_of, strict=True
        ):
            index = self._pattern_index(
                sensing.target_positions[targets_known],
                sensing.obstacle_positions[obstacles_known],
                len(members),
                targets_known,
            )
            organisers = members[self.organising[members]]
            self.pattern_of[organisers] = index
            self._assign(members, index, sensing.positions)
            self.rank[organisers] = (
                self.regenerations * 1000.0 + len(targets_known) + len(obstacles_known)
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
        self._slot_table = _slot_table(self.patterns)

    def _assign(self, members: NDArray[np.int64], index: int, positions: NDArray) -> None:
        """The organisers know every member's position from the component's messages; they
        give each member a slot, minimising the total squared distance (Hungarian method).
        The assignment stands while the pattern and the group stay the same. Groups larger
        than ``assignment_limit`` get none (their robots take their nearest slot, Eq. 20):
        the solve is O(n^3)."""
        slots = self.patterns[index].slots
        counts = self._assigned_counts
        unchanged = np.all(self.assigned_pattern[members] == index) and (
            counts.get(index, 0) == len(members)
        )
        if len(slots) == 0 or unchanged or len(members) > self.settings.assignment_limit:
            return
        rows, columns = assign_slots(positions[members], slots)
        chosen = members[rows]
        previous, numbers = np.unique(self.assigned_pattern[chosen], return_counts=True)
        for held, number in zip(previous.tolist(), numbers.tolist(), strict=True):
            counts[held] = counts.get(held, 0) - number
        counts[index] = counts.get(index, 0) + len(chosen)
        self.assigned_pattern[chosen] = index
        self.assigned_slot[chosen] = columns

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
        """One hop: each robot takes the best-ranked pattern among itself and its neighbours
        (the message carries the slots and the organisers' slot assignment); among equally
        ranked neighbours, the lowest-numbered. A segment maximum over the radio edges."""
        working = self.rank[sensing.active]
        if len(working) == 0 or np.all(working == working[0]):
            return
        receivers, senders = sensing.radio_pairs.T
        offered = self.rank[senders]
        best = np.full(self.robot_count, -np.inf)
        np.maximum.at(best, receivers, offered)
        top = np.flatnonzero(offered == best[receivers])
        robots, first = np.unique(receivers[top], return_index=True)
        source = senders[top[first]]
        better = (best[robots] > self.rank[robots]) & sensing.active[robots]
        robots, source = robots[better], source[better]
        self.pattern_of[robots] = self.pattern_of[source]
        self.rank[robots] = self.rank[source]

    def _assign_slots(self, sensing: Sensing) -> None:
        """Each robot steers to the slot its pattern's message assigns it; a robot the message
        has no slot for (or every robot, under ``slot_rule = "nearest"``) takes its nearest
        slot (Eq. 20). One gather from every held pattern's slots, laid end to end."""
        self.steering_to[:] = np.nan
        holding = (self.pattern_of >= 0) & sensing.active
        assigned = holding & (self.assigned_pattern == self.pattern_of)
        if self.settings.slot_rule != "assignment":
            assigned[:] = False
        ids, starts, counts, slots = self._slot_table
        row = np.searchsorted(ids, self.pattern_of)
        row = np.minimum(row, len(ids) - 1) if len(ids) else row
        given = assigned & (counts[row] > 0) if len(ids) else assigned
        self.steering_to[given] = slots[starts[row[given]] + self.assigned_slot[given]]
        left = holding & ~assigned
        for index in np.unique(self.pattern_of[left]):
            pattern_slots = self.patterns[index].slots
            if len(pattern_slots) == 0:
                continue
            group = left & (self.pattern_of == index)
            self.steering_to[group] = pattern_slots[
                nearest_slots(sensing.positions[group], pattern_slots)
            ]
        self._follow_organisers(sensing)

    def _follow_organisers(self, sensing: Sensing) -> None:
        """Robots without a pattern head for the mean position of the organising robots they
        hear, if any (sums over the radio edges)."""
        if np.all(self.pattern_of[sensing.active] >= 0):
            return
        receivers, senders = sensing.radio_pairs.T
        leading = self.organising[senders]
        receivers, senders = receivers[leading], senders[leading]
        count = self.robot_count
        heard = np.bincount(receivers, minlength=count)
        lost = sensing.active & (self.pattern_of < 0) & (heard > 0)
        if not lost.any():
            return
        sums = np.column_stack(
            [
                np.bincount(receivers, weights=sensing.positions[senders, axis], minlength=count)
                for axis in (0, 1)
            ]
        )
        self.steering_to[lost] = sums[lost] / heard[lost, None]

    def _diffusion(self, sensing: Sensing) -> NDArray:
        """D of Eqs. 15-16 over robots and obstacles within r_n (obstacles by their surface):
        robots heard by radio, stopped robots, and sensed obstacles. O(pairs)."""
        reach = self.settings.neighbourhood_radius
        count = self.robot_count
        near = sensing.neighbour_pairs[sensing.neighbour_distances < reach]
        heard = _contains(sensing.radio_pairs, near, count)
        robot_pairs = near[heard | ~sensing.active[near[:, 1]]]
        gaps = sensing.obstacle_distances - sensing.obstacle_radii[sensing.obstacle_pairs[:, 1]]
        obstacle_pairs = sensing.obstacle_pairs[gaps < reach]
        receivers = np.concatenate([robot_pairs[:, 0], obstacle_pairs[:, 0]])
        sources = np.concatenate(
            [
                sensing.positions[robot_pairs[:, 1]],
                sensing.obstacle_positions[obstacle_pairs[:, 1]],
            ]
        )
        order = np.argsort(receivers, kind="stable")
        return diffusion(sensing.positions, receivers[order], sources[order])


def radio_components(radio_pairs: NDArray[np.int64], active: NDArray[np.bool_]) -> NDArray:
    """Connected component of every robot in the radio graph (O(N + E)); -1 when stopped."""
    count = len(active)
    graph = csr_matrix(
        (np.ones(len(radio_pairs), dtype=bool), (radio_pairs[:, 0], radio_pairs[:, 1])),
        shape=(count, count),
    )
    _, component = connected_components(graph, directed=False)
    return np.where(active, component, -1)


def assign_slots(positions: NDArray, slots: NDArray) -> tuple[NDArray, NDArray]:
    """Slot of each robot minimising the total squared distance (Hungarian method, O(n^3)):
    robot rows and slot columns, as ``scipy.optimize.linear_sum_assignment`` gives them.
    The one central solve of the controller; callers bound its size."""
    costs = np.sum((positions[:, None, :] - slots[None]) ** 2, axis=2)
    return linear_sum_assignment(costs)


def _groups(component: NDArray, labels: NDArray) -> list[NDArray[np.int64]]:
    """The robots of each labelled component, in index order (one stable sort)."""
    order = np.argsort(component, kind="stable")
    bounds = np.searchsorted(component[order], np.concatenate([labels, labels + 1]))
    return [order[a:b] for a, b in zip(bounds[: len(labels)], bounds[len(labels) :], strict=True)]


def _groups_of_pairs(
    component: NDArray, pairs: NDArray[np.int64], labels: NDArray, active: NDArray[np.bool_]
) -> list[NDArray[np.int64]]:
    """The sorted distinct second members of ``pairs`` whose robot is in each component."""
    working = pairs[active[pairs[:, 0]]]
    keyed = np.unique(np.column_stack([component[working[:, 0]], working[:, 1]]), axis=0)
    bounds = np.searchsorted(keyed[:, 0], np.concatenate([labels, labels + 1]))
    return [
        keyed[a:b, 1] for a, b in zip(bounds[: len(labels)], bounds[len(labels) :], strict=True)
    ]


def _counts(assigned: NDArray[np.int64]) -> dict[int, int]:
    held, counts = np.unique(assigned[assigned >= 0], return_counts=True)
    return dict(zip(held.tolist(), counts.tolist(), strict=True))


def _slot_table(patterns: dict[int, PatternField]):
    """Every held pattern's slots laid end to end: ids (sorted), starts, counts, slots."""
    ids = np.array(sorted(patterns), dtype=np.int64)
    counts = np.array([len(patterns[i].slots) for i in ids], dtype=np.int64)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64)
    slots = np.vstack([patterns[i].slots.reshape(-1, 2) for i in ids]) if len(ids) else None
    return ids, starts, counts, slots if slots is not None else np.zeros((0, 2))


def _contains(sorted_pairs: NDArray[np.int64], pairs: NDArray[np.int64], count: int) -> NDArray:
    """Which of ``pairs`` occur in ``sorted_pairs`` (sorted by first, then second column)."""
    keys = sorted_pairs[:, 0] * count + sorted_pairs[:, 1]
    wanted = pairs[:, 0] * count + pairs[:, 1]
    at = np.minimum(np.searchsorted(keys, wanted), max(len(keys) - 1, 0))
    return (keys[at] == wanted) if len(keys) else np.zeros(len(pairs), dtype=bool)
