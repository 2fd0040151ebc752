"""Local executor: a pool of worker processes on this machine.

Workers are spawned (not forked), pin their BLAS/OpenMP threads to one before numpy loads,
and ignore SIGINT: Ctrl-C reaches the driver, which terminates the pool.
"""

from __future__ import annotations

import multiprocessing
import queue
import signal
from collections.abc import Iterator
from pathlib import Path

from ehgrn.sweep.executor import Executor, Finished
from ehgrn.sweep.spec import RunSpec


def _start_worker() -> None:
    from ehgrn.sweep.threads import pin_threads

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    pin_threads()


def _run(spec: RunSpec, log_path: str | None, timeout: float | None) -> dict:
    from ehgrn.sweep.worker import run_one

    return run_one(spec, log_path, timeout)


class LocalExecutor(Executor):
    def __init__(
        self, workers: int, log_dir: str | Path | None = None, timeout: float | None = None
    ) -> None:
        self.pool = multiprocessing.get_context("spawn").Pool(workers, initializer=_start_worker)
        self.log_dir = Path(log_dir) if log_dir else None
        self.timeout = timeout
        self.outbox: queue.Queue[Finished] = queue.Queue()
        self.pending = 0

    def submit(self, spec: RunSpec) -> None:
        log_path = None
        if self.log_dir is not None:
            self.log_dir.mkdir(parents=True, exist_ok=True)
            log_path = str(self.log_dir / f"{spec.run}.mcap")

        def failed(error: BaseException) -> None:  # the worker itself died or could not start
            row = {"run": spec.run, "scene": spec.scene, "seed": spec.seed, **spec.grid}
            row.update(success=False, error=f"{type(error).__name__}: {error}")
            self.outbox.put(Finished({**row, "scene_text": spec.scene_text}))

        self.pool.apply_async(
            _run,
            (spec, log_path, self.timeout),
            callback=lambda row: self.outbox.put(Finished(row)),
            error_callback=failed,
        )
        self.pending += 1

    def finished(self) -> Iterator[Finished]:
        while self.pending:
            item = self.outbox.get()
            self.pending -= 1
            yield item

    def close(self, interrupted: bool = False) -> None:
        if interrupted:
            self.pool.terminate()
        else:
            self.pool.close()
        self.pool.join()
