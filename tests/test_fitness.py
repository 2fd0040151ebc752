"""Eq. 7 with Eq. 8 (the upper layer's fitness), against numbers worked out by hand."""

import numpy as np
import pytest

from ehgrn.upper.fitness import NO_CANDIDATE_FITNESS, fitness, fitness_of_masks, point_costs
from ehgrn.upper.options import PatternRequirement

#: k1, k2 and k3 all differ, so that a slope used in the wrong term changes the result.
REQUIREMENT = PatternRequirement(d_min=2, d_max=4, d_obs_min=4, k1=1, k2=3, k3=0.5)
POINTS = np.array([[3.0, 0.0], [0.0, 5.0]])
TARGETS = np.array([[0.0, 0.0], [6.0, 0.0]])
OBSTACLES = np.array([[3.0, 4.0]])


def test_equation_seven_on_two_points_two_targets_and_an_obstacle():
    """Point (3, 0) is 3 m from both targets (in band, A = 1); point (0, 5) is 5 m and
    sqrt(61) = 7.81 m away (A = 0). With sig(x, theta, k) = 1 / (1 + e^(-k (x - theta))):
    target terms sig(d, 4, 1) + sig(2, d, 3) - A = -0.68363, -0.68363, 0.73118, 0.97834,
    sum / (Np Nt) = 0.34226 / 4 = 0.08556; obstacle distances 4 and sqrt(10):
    (sig(4, 4, 0.5) + sig(4, 3.162, 0.5)) / (Np No) = (0.5 + 0.60321) / 2 = 0.55161.
    f = 0.63717 (with k2 and k3 swapped it would be 1.02170)."""
    assert fitness(POINTS, TARGETS, OBSTACLES, REQUIREMENT) == pytest.approx(0.6371688, abs=1e-6)


def test_the_per_point_terms_and_the_masks_agree_with_the_hand_case():
    target_term, obstacle_term = point_costs(POINTS, TARGETS, OBSTACLES, REQUIREMENT)
    assert target_term == pytest.approx([-0.6836327, (0.7311820 + 0.9783371) / 2], abs=1e-6)
    assert obstacle_term == pytest.approx([0.5, 0.6032107], abs=1e-6)
    masks = np.array([[True, True], [False, True], [False, False]])
    population = fitness_of_masks(masks, target_term, obstacle_term)
    assert population[0] == pytest.approx(0.6371688, abs=1e-6)
    assert population[1] == pytest.approx(0.8547595 + 0.6032107, abs=1e-6)
    assert population[2] == 3.0


def test_the_band_of_eq8_is_inclusive_at_both_ends():
    """At exactly d_min and d_max the point is in the band: A = 1 lowers the cost by one."""
    requirement = PatternRequirement(d_min=2, d_max=4, d_obs_min=4, k1=1, k2=2, k3=2)
    on_edges = np.array([[2.0, 0.0], [4.0, 0.0]])
    inside, _ = point_costs(on_edges, np.zeros((1, 2)), np.zeros((0, 2)), requirement)
    just_outside, _ = point_costs(
        on_edges * [[0.999], [1.001]], np.zeros((1, 2)), np.zeros((0, 2)), requirement
    )
    assert just_outside - inside == pytest.approx([1.0, 1.0], abs=0.01)


def test_without_obstacles_only_the_target_term_counts():
    alone = fitness(POINTS, TARGETS, np.zeros((0, 2)), REQUIREMENT)
    assert alone == pytest.approx(0.0855634, abs=1e-6)


def test_no_candidate_point_scores_three_worse_than_any_field_with_candidates():
    """Pinned at 3.0, the bound of Eq. 7 (each target term < 2, each obstacle term < 1):
    a field with no candidate must never beat one with candidates, or evolution would
    reward flat fields. The worst placed candidates (on an obstacle, on a target) score
    1.90 here; 3.0 stays above every possible field."""
    assert fitness(np.zeros((0, 2)), TARGETS, OBSTACLES, REQUIREMENT) == 3.0
    assert NO_CANDIDATE_FITNESS == 3.0
    worst = fitness([[0.0, 0.0]], [[0.0, 0.0]], [[0.0, 0.0]], REQUIREMENT)
    assert 1.8 < worst < 3.0


def test_masks_of_any_leading_shape_score_each_member_on_its_own():
    """One mask (C,) gives one fitness; a (2, 2, C) stack gives a (2, 2) grid of them."""
    target_term, obstacle_term = point_costs(POINTS, TARGETS, OBSTACLES, REQUIREMENT)
    assert fitness_of_masks(np.array([True, True]), target_term, obstacle_term) == pytest.approx(
        0.6371688, abs=1e-6
    )
    stack = np.array([[[True, False], [False, True]], [[False, False], [True, True]]])
    scores = fitness_of_masks(stack, target_term, obstacle_term)
    assert scores.shape == (2, 2) and scores[1, 0] == 3.0
    assert scores[0, 0] == pytest.approx(target_term[0] + obstacle_term[0])
