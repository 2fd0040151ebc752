"""Local executor: worker processes on this machine, one run at a time each.

Workers are spawned (not forked), pin their BLAS/OpenMP threads to one before numpy loads,
and ignore SIGINT: Ctrl-C reaches the driver, which stops them. The driver watches every
worker: one that dies (a crash, the OOM killer) turns its run into an error row and is
replaced, and one that overruns ``--run-timeout`` by more than ``KILL_GRACE`` (stuck in C
code, out of reach of its own alarm) is killed the same way. A worker whose driver dies
sees its pipe close and exits.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import signal
import time
from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, wait
from pathlib import Path

from ehgrn.sweep.executor import Executor, Finished, error_row
from ehgrn.sweep.spec import RunSpec

#: Seconds past ``--run-timeout`` after which the driver kills a worker that did not stop.
KILL_GRACE = 10.0
#: Seconds between checks of the workers' clocks while none reports.
POLL = 0.5


def _serve(connection: Connection) -> None:
    """A worker's loop: receive (spec, log path, timeout), send back its row."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    from ehgrn.sweep.threads import pin_threads

    pin_threads()
    from ehgrn.sweep.worker import run_one

    while True:
        try:
            message = connection.recv()
        except EOFError:
            return
        if message is None:
            return
        connection.send(run_one(*message))


@dataclass
class _Worker:
    process: multiprocessing.Process
    connection: Connection
    spec: RunSpec | None = None
    started: float = field(default=0.0)


class LocalExecutor(Executor):
    def __init__(
        self, workers: int, log_dir: str | Path | None = None, timeout: float | None = None
    ) -> None:
        self.context = multiprocessing.get_context("spawn")
        self.log_dir = Path(log_dir) if log_dir else None
        self.timeout = timeout
        self.queue: deque[RunSpec] = deque()
        self.workers = [self._start() for _ in range(workers)]

    def _start(self) -> _Worker:
        ours, theirs = self.context.Pipe()
        process = self.context.Process(target=_serve, args=(theirs,), daemon=True)
        process.start()
        theirs.close()
        return _Worker(process, ours)

    def _replace(self, worker: _Worker) -> None:
        worker.process.kill()
        worker.process.join()
        worker.connection.close()
        self.workers[self.workers.index(worker)] = self._start()

    def submit(self, spec: RunSpec) -> None:
        self.queue.append(spec)

    def _dispatch(self) -> None:
        """Hand queued runs to idle workers (replacing any that died while idle)."""
        for index in range(len(self.workers)):
            if self.workers[index].spec is not None or not self.queue:
                continue
            if not self.workers[index].process.is_alive():
                self._replace(self.workers[index])
            worker = self.workers[index]
            log_path = None
            if self.log_dir is not None:
                self.log_dir.mkdir(parents=True, exist_ok=True)
                log_path = str(self.log_dir / f"{self.queue[0].run}.mcap")
            worker.spec, worker.started = self.queue.popleft(), time.monotonic()
            with contextlib.suppress(OSError):  # it died just now: the watch loop reports it
                worker.connection.send((worker.spec, log_path, self.timeout))

    def finished(self) -> Iterator[Finished]:
        while True:
            self._dispatch()
            busy = [worker for worker in self.workers if worker.spec is not None]
            if not busy:
                return
            handles = [w.connection for w in busy] + [w.process.sentinel for w in busy]
            ready = set(wait(handles, timeout=POLL))
            for worker in busy:
                spec = worker.spec
                if worker.connection in ready:
                    try:
                        row = worker.connection.recv()
                    except (EOFError, OSError):
                        yield self._died(worker, spec)
                        continue
                    worker.spec = None
                    self._dispatch()  # the worker is busy again before the row is recorded
                    yield Finished(row)
                elif worker.process.sentinel in ready:
                    yield self._died(worker, spec)
                elif self.timeout and time.monotonic() - worker.started > self.timeout + KILL_GRACE:
                    self._replace(worker)
                    message = f"run timed out after {self.timeout:g} s (worker killed)"
                    yield Finished(error_row(spec, message))

    def _died(self, worker: _Worker, spec: RunSpec) -> Finished:
        worker.process.join(5.0)  # its pipe closes a moment before it can be reaped
        code = worker.process.exitcode
        self._replace(worker)
        return Finished(error_row(spec, f"worker process died (exit code {code})"))

    def close(self, interrupted: bool = False) -> None:
        for worker in self.workers:
            if interrupted:
                worker.process.kill()
            else:
                try:
                    worker.connection.send(None)
                except OSError:
                    worker.process.kill()
        for worker in self.workers:
            worker.process.join()
            worker.connection.close()
