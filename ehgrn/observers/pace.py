"""Pacing: hold a run at a chosen multiple of real time, beside the loop.

An observer: at each sample it waits until the wall clock has caught up with sim time
divided by the pace, so no sample (and no message sent after it) comes out ahead of the
pace. It never touches the simulation. A run that falls behind (slower than the pace) is
not held, and not made to catch up afterwards either: the pace counts again from the late
sample, so over any stretch of the run sim time advances at most ``pace`` x wall time.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from ehgrn.samples import Sample


class Pacer:
    def __init__(
        self,
        pace: float,
        clock: Callable[[], float] = time.monotonic,
        sleep: Callable[[float], None] = time.sleep,
    ) -> None:
        """``pace``: sim seconds per wall second (1: real time)."""
        if not pace > 0:
            raise ValueError(f"pace must be > 0, got {pace}")
        self.pace = pace
        self._clock, self._sleep = clock, sleep
        self._origin: tuple[float, float] | None = None  # (wall s, sim s) of the first sample

    def start(self, simulation) -> None:
        self._origin = None

    def sample(self, sample: Sample) -> None:
        now = self._clock()
        if self._origin is None:
            self._origin = (now, sample.time)
            return
        wall, sim = self._origin
        due = wall + (sample.time - sim) / self.pace
        if due > now:
            self._sleep(due - now)
        else:
            self._origin = (now, sample.time)

    def finish(self, simulation) -> None:
        """Nothing to release."""
