"""``ClaimMemo``: a round on the last round's inputs is answered from memory once the robots
have stood still for a round, any change of an input (one bit of one number) recomputes it,
and what it returns is the caller's."""

import dataclasses

import numpy as np

from ehgrn.lower import claims
from ehgrn.lower.claim_memo import ClaimMemo, _same_bits
from ehgrn.lower.messages import COMPARE_IN_PLACE_FROM

from .test_claims_kernels import _same, _scenario


def _inputs(case: dict) -> tuple:
    book = claims.SlotBook.of([claims.SlotIndex.of(slots) for slots in case["patterns"]])
    return (
        case["positions"],
        case["robots"],
        case["groups"],
        case["current"],
        book,
        claims.NeighbourClaims(**case["heard"]),
        case["previous"],
        case["steady"],
        case["verify"],
    )


def test_the_same_inputs_are_answered_from_memory_with_the_rounds_result():
    rng = np.random.default_rng(7)
    memo = ClaimMemo()
    for _ in range(5):
        inputs = _inputs(_scenario(rng, 30, [12, 8], 8))
        first = memo.claim_round(*inputs)
        at_rest = memo.claim_round(*inputs)
        again = memo.claim_round(*inputs)
        _same(first, claims.claim_round(*inputs))
        _same(at_rest, first)
        _same(again, first)
    assert memo.recalled == 5


def test_a_moving_swarm_keeps_no_inputs():
    rng = np.random.default_rng(13)
    memo = ClaimMemo()
    for _ in range(3):
        inputs = _inputs(_scenario(rng, 30, [12, 8], 8))
        memo.claim_round(*inputs)
        assert memo.inputs == () and memo.result is None
    memo.claim_round(*inputs)
    assert len(memo.inputs) > 0 and memo.result is not None
    assert memo.recalled == 0


def _nudged(inputs: tuple, index: int) -> tuple:
    """``inputs`` with one bit of its ``index``-th input changed (a copy)."""
    changed = list(inputs)
    value = inputs[index]
    if isinstance(value, claims.NeighbourClaims):
        points = value.points.copy()
        points[0, 0] = np.nextafter(points[0, 0], np.inf)
        changed[index] = dataclasses.replace(value, points=points)
    elif isinstance(value, np.ndarray) and value.dtype == bool:
        changed[index] = value.copy()
        changed[index][0] = not value[0]
    elif isinstance(value, np.ndarray) and value.dtype.kind == "f":
        changed[index] = value.copy()
        changed[index][0, 0] = np.nextafter(value[0, 0], np.inf)
    elif isinstance(value, np.ndarray):
        changed[index] = value.copy()
        changed[index][0] += 1
    elif isinstance(value, float):
        changed[index] = np.nextafter(value, 0.0)
    else:  # the slot book: another book of the same slots
        patterns = zip(value.starts, value.sizes, strict=True)
        changed[index] = claims.SlotBook.of(
            [claims.SlotIndex.of(value.slots[start : start + size]) for start, size in patterns]
        )
    return tuple(changed)


def test_any_changed_input_recomputes_the_round():
    rng = np.random.default_rng(11)
    inputs = _inputs(_scenario(rng, 30, [12, 8], 8))
    inputs = (*inputs[:-1], 1.0)  # a finite verify range
    for index in range(len(inputs)):
        memo = ClaimMemo()
        memo.claim_round(*inputs)
        memo.claim_round(*inputs)
        changed = _nudged(inputs, index)
        _same(memo.claim_round(*changed), claims.claim_round(*changed))
        assert memo.recalled == 0, index


def test_minus_zero_is_another_input():
    rng = np.random.default_rng(3)
    inputs = list(_inputs(_scenario(rng, 20, [10], 6)))
    inputs[0] = inputs[0].copy()
    inputs[0][0, 0] = 0.0
    memo = ClaimMemo()
    memo.claim_round(*inputs)
    memo.claim_round(*inputs)
    inputs[0] = inputs[0].copy()
    inputs[0][0, 0] = -0.0
    memo.claim_round(*inputs)
    assert memo.recalled == 0
    heard = inputs[5]  # at rest, a -0.0 among the claims heard
    distances = heard.distances.copy()
    distances[0] = 0.0
    inputs[5] = dataclasses.replace(heard, distances=distances)
    memo.claim_round(*inputs)
    memo.claim_round(*inputs)
    recalled = memo.recalled
    distances = distances.copy()
    distances[0] = -0.0
    inputs[5] = dataclasses.replace(heard, distances=distances)
    memo.claim_round(*inputs)
    assert memo.recalled == recalled


def test_what_it_returns_is_the_callers_to_change():
    rng = np.random.default_rng(5)
    inputs = _inputs(_scenario(rng, 30, [12, 8], 8))
    memo = ClaimMemo()
    memo.claim_round(*inputs)
    first = memo.claim_round(*inputs)
    first.claims[:] = 99
    first.vacancies[:] = 0.0
    _same(memo.claim_round(*inputs), claims.claim_round(*inputs))
    assert memo.recalled == 1


def test_an_input_changed_in_place_after_the_round_is_seen():
    rng = np.random.default_rng(9)
    inputs = _inputs(_scenario(rng, 30, [12, 8], 8))
    memo = ClaimMemo()
    memo.claim_round(*inputs)
    memo.claim_round(*inputs)
    inputs[3][0] += 1  # the caller's current claims, changed in place
    _same(memo.claim_round(*inputs), claims.claim_round(*inputs))
    assert memo.recalled == 0


def test_same_bits_compares_every_byte_of_any_layout():
    """Arrays are the same when every byte is: one NaN equals itself, -0.0 is not 0.0, a
    difference in the last byte counts, and a strided view compares as its values."""
    values = np.array([1.0, np.nan, 0.0, 2.5])
    assert _same_bits(values, values.copy())
    signed = values.copy()
    signed[2] = -0.0
    assert not _same_bits(values, signed)
    flags = np.zeros(9, dtype=bool)
    flipped = flags.copy()
    flipped[-1] = True
    assert _same_bits(flags, flags.copy()) and not _same_bits(flags, flipped)
    table = np.arange(12, dtype=np.int64).reshape(3, 4)
    assert _same_bits(table[:, ::2], table[:, ::2].copy())
    assert not _same_bits(table[:, ::2], table[:, 1::2])
    assert not _same_bits(table, table.astype(np.int32))  # the same values, another dtype
    assert not _same_bits(table, table.reshape(4, 3))
    assert _same_bits(np.zeros((0, 2)), np.zeros((0, 2)))
    assert COMPARE_IN_PLACE_FROM <= 80_000  # the arrays below are compared in place
    long = np.arange(10_000, dtype=float)  # blocks of 4096 words: a difference in the last
    changed = long.copy()
    changed[-1] = np.nextafter(changed[-1], np.inf)
    assert _same_bits(long, long.copy()) and not _same_bits(long, changed)
    signed = np.zeros(10_000)
    assert not _same_bits(signed, -signed)  # -0.0 in place too
    many = np.zeros(80_000, dtype=bool)  # single bytes
    late = many.copy()
    late[79_999] = True
    assert _same_bits(many, many.copy()) and not _same_bits(many, late)
    rng = np.random.default_rng(3)
    singles = rng.random(40_000).astype(np.float32)  # large, neither contiguous nor 8-byte
    for view in (singles[::2], singles[::-1], np.broadcast_to(singles[:1], (40_000,))):
        assert _same_bits(view, view.copy())
        changed = view.copy()
        changed[-1] += 1.0
        assert not _same_bits(view, changed)
    doubles = rng.random((300, 100))
    assert _same_bits(np.asfortranarray(doubles), doubles.copy())
    waves = doubles[:, :50] + 1j * doubles[:, 50:]
    assert _same_bits(waves, waves.copy()) and not _same_bits(waves, waves.conj())
