"""Cost of one slot-assignment round: decentralised claims against the central solve.

Usage: python tools/bench_claims.py [--robots 100 1000] [--rounds 30] [--patterns 1 50]

N robots stand near a ring of N slots (0.5 m normal scatter) (radius grows with N so that slot
spacing stays 0.5 m); each robot hears the claims of the robots within 2 m (a bounded
neighbourhood, as a radio range at fixed density gives) and checks slots within that less r_n
(``verify``). Reports the median time (ms) of one claims round with its vacancy messages
(``claim_slots`` then ``vouch_vacancies``, every robot at once: the assignment's cost per
control step) over the second half of the rounds, the number of rounds until no claim
changes, the distinct slots claimed, the robots left unclaimed, and the median time of one
central minimum-squared-distance solve (``scipy.optimize.linear_sum_assignment``, O(N^3)).

``--patterns G`` (G > 1) adds rows for G such rings of 20 robots each, 30 m apart: the median
time of one round over all of them in one ``claim_round`` (what the controller runs) against
one ``claim_slots`` and ``vouch_vacancies`` per ring in a Python loop (what it ran before),
checked to give the same claims.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from scipy.spatial import cKDTree

from ehgrn.lower.claims import (
    UNCLAIMED,
    NeighbourClaims,
    SlotBook,
    SlotIndex,
    claim_round,
    claim_slots,
    vouch_vacancies,
)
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


def bench_patterns(groups: int, rounds: int, size: int = 20) -> dict:
    """One round over ``groups`` rings of ``size`` robots at once, against a loop over rings."""
    rng = np.random.default_rng(0)
    rings = [scene(size, rng) for _ in range(groups)]
    offsets = 30.0 * np.column_stack([np.arange(groups), np.zeros(groups)])
    robots = np.vstack([ring[0] + offset for ring, offset in zip(rings, offsets, strict=True)])
    slots = [ring[1] + offset for ring, offset in zip(rings, offsets, strict=True)]
    group = np.repeat(np.arange(groups), size)
    indices = [SlotIndex.of(ring) for ring in slots]
    book = SlotBook.of(indices)
    table = np.vstack(slots)
    everyone = np.arange(len(robots))
    claims = np.full(len(robots), UNCLAIMED, dtype=np.int64)
    proposals = np.full(len(robots), -1, dtype=np.int64)
    vacancies, hops = np.full((len(robots), 2), np.nan), np.zeros(len(robots), dtype=np.int64)
    verify = HEARING - NEIGHBOURHOOD
    steady = np.ones(len(robots), dtype=bool)
    batched, looped = [], []
    for _ in range(rounds):
        flat = np.where(claims >= 0, claims + size * group, -1)  # a slot of the stacked table
        inbox = heard(robots, table, flat, proposals, vacancies, hops)
        started = time.perf_counter()
        result = claim_round(
            robots, everyone, group, claims, book, inbox, proposals, steady, verify
        )
        batched.append(time.perf_counter() - started)
        started = time.perf_counter()
        for g in range(groups):
            mine = np.flatnonzero(group == g)
            edges = np.flatnonzero(group[inbox.receivers] == g)
            own = NeighbourClaims(*(None if f is None else f[edges] for f in vars(inbox).values()))
            new, _ = claim_slots(
                robots,
                mine,
                claims[mine],
                slots[g],
                own,
                proposals[mine],
                steady[mine],
                index=indices[g],
                verify=verify,
            )
            vouch_vacancies(robots, mine, new, slots[g], own, verify, index=indices[g])
            assert np.array_equal(new, result.claims[mine])
        looped.append(time.perf_counter() - started)
        claims, proposals = result.claims, result.proposals
        vacancies, hops = result.vacancies, result.vacancy_hops
    half = len(batched) // 2
    return {
        "patterns": groups,
        "robots": len(robots),
        "batched_ms": 1e3 * float(np.median(batched[half:])),
        "looped_ms": 1e3 * float(np.median(looped[half:])),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robots", type=int, nargs="+", default=[100, 1000])
    parser.add_argument("--rounds", type=int, default=30)
    parser.add_argument("--patterns", type=int, nargs="*", default=[])
    arguments = parser.parse_args()
    _print_row(
        "robots",
        "claims round (ms)",
        "rounds to settle",
        "distinct slots",
        "unclaimed",
        "central solve (ms)",
    )
    for count in arguments.robots:
        row = bench(count, arguments.rounds)
        _print_row(
            row["robots"],
            f"{row['claims_ms']:.2f}",
            row["rounds_to_settle"],
            row["distinct"],
            row["unclaimed"],
            f"{row['central_ms']:.1f}",
            header=False,
        )
    if arguments.patterns:
        print()
        _print_row("patterns", "robots", "one round over all (ms)", "a round per pattern (ms)")
    for groups in arguments.patterns:
        row = bench_patterns(groups, arguments.rounds)
        _print_row(
            row["patterns"],
            row["robots"],
            f"{row['batched_ms']:.2f}",
            f"{row['looped_ms']:.2f}",
            header=False,
        )


def _print_row(*cells: object, header: bool = True) -> None:
    """One markdown table row; a header row is followed by its rule."""
    print("| " + " | ".join(map(str, cells)) + " |", flush=True)
    if header:
        print("|" + "---|" * len(cells))


if __name__ == "__main__":
    main()
