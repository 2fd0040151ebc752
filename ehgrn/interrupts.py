"""The signals that end a job (SIGINT, SIGTERM) as ``KeyboardInterrupt``, raised only where
Python can take it.

Not while numba holds its compiler lock (a kernel compiling, or loading from its cache on
its first call in the process): an exception raised there can land in one of llvmlite's
ctypes callbacks, which swallows it and leaves LLVM broken, so that the interrupt is lost
and the process may crash later. The signal is then sent again ``RETRY`` s later, until the
lock is free.
"""

from __future__ import annotations

import os
import signal
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager

#: s: how soon a signal that arrived while numba was compiling is sent again
RETRY = 0.005


class Signalled(Exception):
    """An exception a signal handler raises to end a job (a sweep run's deadline)."""


def raised_by_signal(error: BaseException) -> BaseException | None:
    """The ``KeyboardInterrupt`` or ``Signalled`` at the root of ``error``'s chain of
    ``SystemError`` causes, else None. Raised by a signal handler while a compiled kernel
    calls back into Python (numba's dispatcher, ``_numba_unpickle``), such an exception
    comes out of the kernel as a SystemError "returned a result with an exception set"
    caused by it."""
    cause = error
    while isinstance(cause, SystemError):
        cause = cause.__cause__
    return cause if isinstance(cause, (KeyboardInterrupt, Signalled)) else None


def numba_busy() -> bool:
    """Whether this thread holds numba's compiler lock (never before numba is imported, nor
    if a numba release moved its lock: signals then raise at once, as without this)."""
    lock = getattr(sys.modules.get("numba.core.compiler_lock"), "global_compiler_lock", None)
    return lock is not None and bool(lock.is_locked())


def interrupt(signum: int, frame: object) -> None:
    """A signal handler: ``KeyboardInterrupt`` now, or the same signal again soon while
    ``numba_busy``."""
    if numba_busy():
        threading.Timer(RETRY, os.kill, (os.getpid(), signum)).start()
        return
    raise KeyboardInterrupt


@contextmanager
def as_interrupt(*signals: signal.Signals) -> Iterator[None]:
    """Inside the block each of ``signals`` ends the job like Ctrl-C (``interrupt``); the
    previous handlers come back after it."""
    previous = {number: signal.signal(number, interrupt) for number in signals}
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
