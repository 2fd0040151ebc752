"""Signals that end a job wait while numba compiles (``ehgrn.interrupts``)."""

import os
import signal

import pytest
from numba.core.compiler_lock import global_compiler_lock

from ehgrn.interrupts import interrupt, numba_busy
from tests.conftest import interrupted_after_compiler_lock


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
    try:
        delay, raised = interrupted_after_compiler_lock(0.2, lambda: os.kill(os.getpid(), number))
    finally:
        signal.signal(number, previous)
    assert isinstance(raised, KeyboardInterrupt)
    assert delay < 1.0
