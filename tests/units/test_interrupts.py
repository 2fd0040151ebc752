"""Signals that end a job wait while numba compiles (``ehgrn.interrupts``)."""

import os
import signal
import time

import pytest
from numba.core.compiler_lock import global_compiler_lock

from ehgrn.interrupts import interrupt, numba_busy


def test_numba_is_busy_only_inside_its_compiler_lock():
    assert not numba_busy()
    with global_compiler_lock:
        assert numba_busy()
    assert not numba_busy()


@pytest.mark.parametrize("number", (signal.SIGTERM, signal.SIGINT))
def test_a_signal_inside_the_compiler_lock_interrupts_only_after_it(number):
    """The signal arrives while the lock is held (as while a kernel loads from its cache):
    nothing is raised there, and the interrupt comes soon after the lock is free."""
    previous = signal.signal(number, interrupt)
    held_through = False
    try:
        with pytest.raises(KeyboardInterrupt):
            with global_compiler_lock:
                os.kill(os.getpid(), number)
                started = time.monotonic()
                while time.monotonic() - started < 0.2:  # handlers run between bytecodes
                    pass
                held_through = True
            released = time.monotonic()
            time.sleep(2.0)
        assert held_through
        assert time.monotonic() - released < 1.0
    finally:
        signal.signal(number, previous)
