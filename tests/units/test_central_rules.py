"""The controller's comparison slot rules (``SwarmController._assign_centrally``):
"assignment" (one central solve over a pattern's holders) and "nearest" (Eq. 20), checked
against a brute-force solve of the same small case."""

import dataclasses

import numpy as np
from scipy.optimize import linear_sum_assignment

from ehgrn.lower.controller import SwarmController
from ehgrn.upper.genome import preset

from ..realism_helpers import SETTINGS, Bench


def _held(rule):
    angles = np.linspace(0.0, 2 * np.pi, 6, endpoint=False) + 0.3
    positions = 1.5 * np.column_stack([np.cos(angles), np.sin(angles)])
    controller = SwarmController(6, preset("paper"), dataclasses.replace(SETTINGS, slot_rule=rule))
    bench = Bench(controller, positions, np.array([[0.0, 0.0]]))
    for _ in range(40):
        bench.step()
    held = controller.pattern_of
    assert np.all(held == held[0]) and held[0] >= 0
    return controller, positions, controller.patterns[int(held[0])].slots


def test_the_assignment_rule_gives_each_holder_a_slot_of_least_total_squared_distance():
    controller, positions, slots = _held("assignment")
    claims = controller.claim.copy()
    cost = np.sum((positions[:, None] - slots[None]) ** 2, axis=2)
    rows, best = linear_sum_assignment(cost)
    assert sorted(claims.tolist()) == sorted(best.tolist())  # distinct slots
    assert cost[np.arange(6), claims].sum() == np.float64(cost[rows, best].sum())
    assert np.allclose(controller.steering_to, slots[claims])
    assert np.allclose(controller.claim_distance, np.linalg.norm(positions - slots[claims], axis=1))


def test_the_nearest_rule_gives_each_holder_its_nearest_slot():
    controller, positions, slots = _held("nearest")
    distances = np.linalg.norm(positions[:, None] - slots[None], axis=2)
    assert controller.claim.tolist() == np.argmin(distances, axis=1).tolist()
    assert np.allclose(controller.steering_to, slots[controller.claim])
    assert np.allclose(controller.claim_distance, distances.min(axis=1))
