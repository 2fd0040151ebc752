"""Cost of one slot-assignment round: decentralised claims against the central solve.

Usage: python tools/bench_claims.py [--robots 100 1000] [--rounds 30]

N robots stand near a ring of N slots (0.5 m normal scatter) (radius grows with N so that slot
spacing stays 0.5 m); each robot hears the claims of the robots within 2 m (a bounded
neighbourhood, as a radio range at fixed density gives) and checks slots within that less r_n
(``verify``). Reports the median time (ms) of one claims round with its vacancy messages
(``claim_slots`` then ``vouch_vacancies``, every robot at once: the assignment's cost per
control step) over the second half of the rounds, the number of rounds until no claim
changes, the distinct slots claimed, the robots left unclaimed, and the median time of one
central minimum-squared-distance solve (``scipy.optimize.linear_sum_assignment``, O(N^3)).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.spatial import cKDTree

from ehgrn.lower.claims import UNCLAIMED, NeighbourClaims, SlotIndex, claim_slots, vouch_vacancies
from ehgrn.lower.controller import _central_assignment

HEARING = 2.0  # m
NEIGHBOURHOOD = 0.4  # m, r_n


def scene(count: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    radius = 0.5 * count / (2 * np.pi)
    angles = np.linspace(0, 2 * np.pi, count, endpoint=False)
    slots = radius * np.column_stack([np.cos(angles), np.sin(angles)])
    robots = slots + rng.normal(0.0, 0.5, slots.shape)
    return robots, slots


def heard(robots, slots, claims, proposals, vacancies, hops) -> NeighbourClaims:
    pairs = cKDTree(robots).query_pairs(HEARING, output_type="ndarray")
    receivers = np.concatenate([pairs[:, 0], pairs[:, 1]])
    senders = np.concatenate([pairs[:, 1], pairs[:, 0]])
    points = np.where(claims[senders, None] >= 0, slots[np.maximum(claims[senders], 0)], np.nan)
    distances = np.linalg.norm(robots[senders] - points, axis=1)
    return NeighbourClaims(
        receivers,
        senders,
        points,
        distances,
        robots[senders],
        proposals[senders],
        vacancies[senders],
        hops[senders],
    )


def bench(count: int, rounds: int) -> dict:
    rng = np.random.default_rng(0)
    robots, slots = scene(count, rng)
    everyone = np.arange(count)
    claims = np.full(count, UNCLAIMED, dtype=np.int64)
    proposals = np.full(count, -1, dtype=np.int64)
    vacancies, hops = np.full((count, 2), np.nan), np.zeros(count, dtype=np.int64)
    index_of_slots = SlotIndex.of(slots)  # built once per pattern copy in a run
    verify = HEARING - NEIGHBOURHOOD  # as the controller: radio range less r_n
    times, settled = [], None
    for index in range(rounds):
        inbox = heard(robots, slots, claims, proposals, vacancies, hops)
        started = time.perf_counter()
        new, proposals = claim_slots(
            robots, everyone, claims, slots, inbox, proposals, index=index_of_slots, verify=verify
        )
        vacancies, hops = vouch_vacancies(
            robots, everyone, new, slots, inbox, verify, index=index_of_slots
        )
        times.append(time.perf_counter() - started)
        if settled is None and np.array_equal(new, claims):
            settled = index
        claims = new
    central = []
    for _ in range(3 if count <= 1000 else 1):
        started = time.perf_counter()
        _central_assignment(robots, slots)
        central.append(time.perf_counter() - started)
    return {
        "robots": count,
        "claims_ms": 1e3 * float(np.median(times[len(times) // 2 :])),
        "rounds_to_settle": settled,
        "distinct": int(len(np.unique(claims[claims >= 0]))),
        "unclaimed": int(np.sum(claims < 0)),
        "central_ms": 1e3 * float(np.median(central)),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, nargs="+", default=[100, 1000])
    parser.add_argument("--rounds", type=int, default=30)
    arguments = parser.parse_args()
    print(
        "| robots | claims round (ms) | rounds to settle | distinct slots | unclaimed |"
        " central solve (ms) |"
    )
    print("|---|---|---|---|---|---|")
    for count in arguments.robots:
        row = bench(count, arguments.rounds)
        print(
            f"| {row['robots']} | {row['claims_ms']:.2f} | {row['rounds_to_settle']} | "
            f"{row['distinct']} | {row['unclaimed']} | {row['central_ms']:.1f} |",
            flush=True,
        )


if __name__ == "__main__":
    main()
