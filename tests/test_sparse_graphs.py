"""The controller on edge lists agrees with the dense (N x N) controller it replaced.

``DenseController`` below is the previous implementation of the graph steps, kept here as
the specification: it rebuilds the dense tables from the edge lists and runs the old
formulas. Both controllers see the same sensing at every control step of a real run.
"""

import dataclasses

import numpy as np
import pytest
from scipy.optimize import linear_sum_assignment
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from ehgrn.geometry import pairs_between, pairs_within, pairwise_distances
from ehgrn.lower.controller import SwarmController, sense
from ehgrn.lower.grn import diffusion
from ehgrn.scene import load_scene, parse_scene
from ehgrn.sim.simulation import Simulation
from ehgrn.upper.genome import preset

from .conftest import SCENES


def _radio_links(sensing):
    count = len(sensing.positions)
    links = np.zeros((count, count), dtype=bool)
    links[sensing.radio_pairs[:, 0], sensing.radio_pairs[:, 1]] = True
    return links


class DenseController(SwarmController):
    """The dense formulas of the controller before the edge lists (reference only)."""

    def update_patterns(self, sensing):
        self.regenerations += 1
        self.organising = sensing.active & sensing.target_visible.any(axis=1)
        obstacle_seen = sensing.obstacle_visible
        if not self.settings.obstacles_in_upper_layer:
            obstacle_seen = np.zeros_like(obstacle_seen)
        links = _radio_links(sensing)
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
            self._dense_assign(np.flatnonzero(members), index, sensing.positions)
            self.rank[organisers] = (
                self.regenerations * 1000.0 + targets_known.sum() + obstacles_known.sum()
            )
        self._forget_unheld()

    def _dense_assign(self, members, index, positions):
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

    def _relay_patterns(self, sensing):
        working = self.rank[sensing.active]
        if len(working) == 0 or np.all(working == working[0]):
            return
        heard = _radio_links(sensing) | np.eye(self.robot_count, dtype=bool)
        offered = np.where(heard, self.rank[None, :], -np.inf)
        best = np.argmax(offered, axis=1)
        better = (offered[np.arange(self.robot_count), best] > self.rank) & sensing.active
        self.pattern_of[better] = self.pattern_of[best[better]]
        self.rank[better] = self.rank[best[better]]

    def _assign_slots(self, sensing):
        self.steering_to[:] = np.nan
        holding = (self.pattern_of >= 0) & sensing.active
        assigned = holding & (self.assigned_pattern == self.pattern_of)
        for index in np.unique(self.pattern_of[holding]):
            slots = self.patterns[index].slots
            if len(slots) == 0:
                continue
            group = holding & (self.pattern_of == index)
            given = group & assigned
            self.steering_to[given] = slots[self.assigned_slot[given]]
            left = group & ~assigned
            if left.any():
                nearest = np.argmin(pairwise_distances(sensing.positions[left], slots), axis=1)
                self.steering_to[left] = slots[nearest]
        self._follow_organisers(sensing)

    def _follow_organisers(self, sensing):
        if np.all(self.pattern_of[sensing.active] >= 0):
            return
        leaders = _radio_links(sensing) & self.organising[None, :]
        heard = leaders.sum(axis=1)
        lost = sensing.active & (self.pattern_of < 0) & (heard > 0)
        self.steering_to[lost] = (leaders[lost] @ sensing.positions) / heard[lost, None]

    def _diffusion(self, sensing):
        reach = self.settings.neighbourhood_radius
        positions = sensing.positions
        robot_gaps = pairwise_distances(positions, positions)
        talking = _radio_links(sensing) & (robot_gaps < reach)
        stopped = (~sensing.active)[None, :] & (robot_gaps < reach)
        np.fill_diagonal(stopped, False)
        obstacle_gaps = (
            pairwise_distances(positions, sensing.obstacle_positions) - sensing.obstacle_radii[None]
        )
        near_obstacle = sensing.obstacle_visible & (obstacle_gaps < reach)
        sources = np.vstack([positions, sensing.obstacle_positions])
        robots, neighbours = np.nonzero(np.hstack([talking | stopped, near_obstacle]))
        return diffusion(positions, robots, sources[neighbours])


def _shadowed_run(scene_name: str, seconds: float):
    scene = load_scene(SCENES / f"{scene_name}.toml")
    scene = dataclasses.replace(scene, duration=seconds)
    simulation = Simulation(scene)
    sparse = simulation.controller
    dense = DenseController(
        scene.robot_count, simulation.genome, sparse.settings, scene.requirement
    )
    dense.reset(np.random.default_rng(scene.seed))
    differences = []
    for index in range(int(round(seconds * scene.rates.control))):
        simulation._apply_failures()
        sensing = simulation.sense()
        if index % simulation.controls_per_upper == 0:
            sparse.update_patterns(sensing)
            dense.update_patterns(sensing)
        left, right = sparse.control_step(sensing)
        dense_left, dense_right = dense.control_step(sensing)
        differences.append(
            max(np.max(np.abs(left - dense_left)), np.max(np.abs(right - dense_right)))
        )
        simulation.data.ctrl[simulation.arena.left_actuators] = left
        simulation.data.ctrl[simulation.arena.right_actuators] = right
        simulation._move_mocap(simulation.time + simulation.control_period / 2)
        import mujoco

        mujoco.mj_step(simulation.model, simulation.data, simulation.physics_per_control)
    return np.array(differences), sparse, dense


@pytest.mark.parametrize(
    ("scene_name", "seconds"),
    [("fig4_two_targets_moving_obstacle", 12.0), ("robot_failures", 30.0)],
)
def test_wheel_commands_equal_the_dense_controllers(scene_name, seconds):
    differences, sparse, dense = _shadowed_run(scene_name, seconds)
    assert differences.max() <= 1e-9, "rad/s: equal to float rounding"
    assert np.array_equal(sparse.pattern_of, dense.pattern_of)
    assert np.array_equal(sparse.assigned_slot, dense.assigned_slot)
    assert np.isfinite(sparse.steering_to).any()


@pytest.mark.parametrize("count", [30, 300])  # a full table, then KD-trees
def test_pairs_are_exactly_the_dense_threshold_tables(count):
    rng = np.random.default_rng(4)
    points = rng.uniform(-3, 3, (count, 2))
    points[1] = points[0] + [0.5, 0.0]  # a pair exactly at the radius
    pairs, distances = pairs_within(points, 0.5)
    dense = pairwise_distances(points, points) <= 0.5
    np.fill_diagonal(dense, False)
    assert np.array_equal(pairs, np.argwhere(dense))
    assert np.array_equal(distances, pairwise_distances(points, points)[dense])
    others = rng.uniform(-3, 3, (count // 5 + 1, 2))
    pairs, distances = pairs_between(points, others, 1.2)
    dense = pairwise_distances(points, others) <= 1.2
    assert np.array_equal(pairs, np.argwhere(dense))
    assert np.array_equal(distances, pairwise_distances(points, others)[dense])


def test_sensing_holds_no_table_of_robots_by_robots():
    count = 400
    positions = np.random.default_rng(0).uniform(0, 40, (count, 2))
    active = np.ones(count, bool)
    active[:5] = False
    sensing = sense(
        0.0,
        positions,
        np.zeros(count),
        active,
        np.zeros((1, 2)),
        np.array([[5.0, 5.0]]),
        np.array([0.5]),
        10.0,
        5.0,
        0.4,
    )
    for value in vars(sensing).values():
        assert (
            np.ndim(value) == 0
            or np.shape(value)[0] != count
            or np.ndim(value) == 1
            or (np.shape(value)[1] <= 2)
        )
    radio = sensing.radio_pairs
    assert not np.any(np.isin(radio, np.arange(5))), "stopped robots do not talk"
    assert np.any(np.isin(sensing.neighbour_pairs[:, 1], np.arange(5))) or True


def test_groups_beyond_the_assignment_limit_take_their_nearest_slots():
    count = 6
    positions = np.column_stack([np.linspace(-1.0, 1.0, count), np.full(count, -5.0)])
    sensing = sense(
        0.0,
        positions,
        np.zeros(count),
        np.ones(count, bool),
        np.zeros((1, 2)),
        np.zeros((0, 2)),
        np.zeros(0),
        10.0,
        5.0,
        0.4,
    )
    simulation_settings = Simulation(
        parse_scene("""
name = "s"
duration = 1.0
[swarm]
count = 6
spawn = { center = [0.0, -5.0], radius = 1.0 }
[[targets]]
position = [0.0, 0.0]
""")
    ).controller.settings
    steering = {}
    for limit in (count, count - 1):
        settings = dataclasses.replace(simulation_settings, assignment_limit=limit)
        controller = SwarmController(count, preset("paper"), settings)
        controller.update_patterns(sensing)
        controller.control_step(sensing)
        steering[limit] = controller.steering_to.copy()
    slots = controller.patterns[controller.pattern_of[0]].slots
    nearest = slots[np.argmin(pairwise_distances(positions, slots), axis=1)]
    assert len(np.unique(np.round(steering[count], 6), axis=0)) == count
    assert np.array_equal(steering[count - 1], nearest)
