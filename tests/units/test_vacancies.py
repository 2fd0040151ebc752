"""The vacancy a robot vouches for after its claim round (``claims.vouch_vacancies``), on
slots along a line, worked by hand: its nearest slot within ``verify`` that neither it nor
a neighbour it heard claims from within ``verify`` (0 hops); else the nearest vacancy a
neighbour vouched for that nobody it hears claims, one hop more, below ``VACANCY_HOPS``."""

import numpy as np

from ehgrn.lower.claims import VACANCY_HOPS, NeighbourClaims, vouch_vacancies

SLOTS = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [6.0, 0.0]])


def _heard(positions, edges, vacancies=None, hops=None):
    """``edges``: (receiver, sender, claimed slot index or -1)."""
    receivers = np.array([e[0] for e in edges], dtype=np.int64)
    senders = np.array([e[1] for e in edges], dtype=np.int64)
    points = np.array([SLOTS[e[2]] if e[2] >= 0 else [np.nan, np.nan] for e in edges])
    return NeighbourClaims(
        receivers,
        senders,
        points.reshape(-1, 2),
        np.linalg.norm(positions[senders] - points.reshape(-1, 2), axis=1),
        positions[senders],
        np.full(len(edges), -1, dtype=np.int64),
        None if vacancies is None else np.array(vacancies, dtype=float).reshape(-1, 2),
        None if hops is None else np.array(hops, dtype=np.int64),
    )


def test_a_robot_hearing_nobody_vouches_for_its_nearest_slot_it_does_not_claim():
    positions = np.array([[0.0, 0.0]])
    points, hops = vouch_vacancies(
        positions, np.array([0]), np.array([0]), SLOTS, _heard(positions, []), verify=2.5
    )
    assert points.tolist() == [[1.0, 0.0]] and hops.tolist() == [0]


def test_slots_claimed_by_neighbours_within_verify_are_not_vacant():
    positions = np.array([[0.0, 0.0], [1.0, 0.0], [9.0, 0.0]])
    # robot 0 claims slot 0; robot 1 (1 m from slot 1) claims slot 1; robot 2 claims slot 2
    # from 7 m away, farther than verify: a robot on its way, so slot 2 still counts
    heard = _heard(positions, [(0, 1, 1), (0, 2, 2)])
    points, hops = vouch_vacancies(positions, np.array([0]), np.array([0]), SLOTS, heard, 2.5)
    assert points.tolist() == [[2.0, 0.0]] and hops.tolist() == [0]
    # with slot 2 claimed from near, nothing is vacant within 2.5 m
    near = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    heard = _heard(near, [(0, 1, 1), (0, 2, 2)])
    points, hops = vouch_vacancies(near, np.array([0]), np.array([0]), SLOTS, heard, 2.5)
    assert np.isnan(points).all() and hops.tolist() == [0]


def test_a_vacancy_a_neighbour_vouched_for_is_relayed_one_hop_more():
    near = np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    vacancy = [[np.nan, np.nan], [6.0, 0.0]]  # robot 2 vouches for slot 3, 3 hops out
    heard = _heard(near, [(0, 1, 1), (0, 2, 2)], vacancy, [0, 3])
    points, hops = vouch_vacancies(near, np.array([0]), np.array([0]), SLOTS, heard, 2.5)
    assert points.tolist() == [[6.0, 0.0]] and hops.tolist() == [4]
    # a vacancy that has already travelled VACANCY_HOPS - 1 hops goes no further
    heard = _heard(near, [(0, 1, 1), (0, 2, 2)], vacancy, [0, VACANCY_HOPS - 1])
    points, hops = vouch_vacancies(near, np.array([0]), np.array([0]), SLOTS, heard, 2.5)
    assert np.isnan(points).all()
