"""Signals that end a job wait while numba compiles (``ehgrn.interrupts``)."""

import os
import signal

import pytest
from numba.core.compiler_lock import global_compiler_lock

from ehgrn.interrupts import Signalled, interrupt, numba_busy, raised_by_signal
from ehgrn.sweep import worker
from ehgrn.sweep.spec import RunSpec
from tests.conftest import inside_a_kernel, interrupted_after_compiler_lock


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


@pytest.mark.parametrize(
    "error", [KeyboardInterrupt(), Signalled(), worker.RunTimeout("run timed out after 1 s")]
)
def test_the_signal_behind_numbas_system_errors_is_found(error):
    assert raised_by_signal(inside_a_kernel(error)) is error
    assert raised_by_signal(error) is error


@pytest.mark.parametrize(
    "error", [SystemError("something else"), inside_a_kernel(ValueError("a real fault"))]
)
def test_other_system_errors_are_not_signals(error):
    assert raised_by_signal(error) is None


def test_a_deadline_inside_a_compiled_kernel_is_a_timed_out_row(monkeypatch):
    """The clean-clone CI's failure of test_a_run_over_its_timeout_becomes_an_error_row:
    the alarm landed in a kernel's call back into Python, and the row read "SystemError:
    CPUDispatcher(...) returned a result with an exception set"."""

    def timed_out_in_a_kernel(spec: RunSpec, log_path: object = None) -> dict:
        raise inside_a_kernel(worker.RunTimeout("run timed out after 0.2 s"))

    monkeypatch.setattr(worker, "simulate", timed_out_in_a_kernel)
    spec = RunSpec("run0", "tiny.toml", 0, {}, "", {}, 0.129)
    row = worker.run_one(spec, timeout=None)
    assert row["error"] == "run timed out after 0.2 s" and not row["success"]
