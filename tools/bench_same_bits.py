"""Comparing arrays bit for bit, in place (``message_kernels.same_words``) against comparing
copies of their bytes; the claim memory and the neighbour memory compare their inputs so at
rest.

    cd tools && python bench_same_bits.py

Prints microseconds a comparison: on 20 pairs of 304 kB arrays taken in turn (out of cache,
as in the loop), and in cache at sizes around ``messages.COMPARE_IN_PLACE_FROM``.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from ehgrn.lower.message_kernels import same_words
from ehgrn.lower.messages import COMPARE_IN_PLACE_FROM, _words


def microseconds(compare: Callable[[np.ndarray, np.ndarray], object], pairs, repeats: int) -> float:
    compare(*pairs[0])  # compiled and cached before timing
    started = time.perf_counter()
    for _ in range(repeats):
        for first, second in pairs:
            compare(first, second)
    return (time.perf_counter() - started) / (repeats * len(pairs)) * 1e6


def in_place(first: np.ndarray, second: np.ndarray) -> bool:
    return bool(same_words(_words(first), _words(second)))


def copies(first: np.ndarray, second: np.ndarray) -> bool:
    return first.tobytes() == second.tobytes()


def main() -> None:
    generator = np.random.default_rng(0)
    cold = [(array, array.copy()) for array in generator.random((20, 19000, 2))]
    print("out of cache, 304 kB:")
    for label, compare in (("in place", in_place), ("copies", copies)):
        print(f"  {label}: {microseconds(compare, cold, 15):.1f} us")
    print(f"in cache (in place from {COMPARE_IN_PLACE_FROM} bytes):")
    for count in (1000, 4000, 8192, 19000):
        array = generator.random(count)
        pair = [(array, array.copy())]
        print(
            f"  {count * 8} bytes: in place {microseconds(in_place, pair, 2000):.2f} us,"
            f" copies {microseconds(copies, pair, 2000):.2f} us"
        )


if __name__ == "__main__":
    main()
