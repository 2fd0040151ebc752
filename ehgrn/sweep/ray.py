"""Ray executor: every run a Ray task that carries the variant's scene text and parameter set
(no file paths), so any node of a cluster can run it. Logs come back as bytes to the driver.

``address=None`` starts a local Ray instance (stopped by ``close``); an address joins that
cluster. Needs the ``ray`` extra (``pip install -e '.[ray]'``) on every node.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

from ehgrn.errors import InputError
from ehgrn.sweep.executor import Executor, Finished, error_row
from ehgrn.sweep.spec import RunSpec
from ehgrn.sweep.threads import THREAD_ENV

#: Object store of a Ray instance the sweep starts itself (bytes): rows and logs are small.
LOCAL_OBJECT_STORE = 100 * 1024 * 1024


def _remote_run(spec: RunSpec, keep_log: bool, timeout: float | None) -> tuple[dict, bytes | None]:
    from ehgrn.sweep.threads import pin_threads

    pin_threads()
    from ehgrn.sweep.worker import run_one

    if not keep_log:
        return run_one(spec, None, timeout), None
    with tempfile.TemporaryDirectory(prefix="ehgrn-sweep-") as folder:
        path = Path(folder) / f"{spec.run}.mcap"
        row = run_one(spec, str(path), timeout)
        return row, path.read_bytes() if path.exists() else None


class RayExecutor(Executor):
    def __init__(
        self,
        address: str | None,
        workers: int | None = None,
        keep_logs: bool = False,
        timeout: float | None = None,
    ) -> None:
        try:
            import ray
        except ImportError:
            raise InputError(
                "command line", "--ray", "needs the ray extra: pip install -e '.[ray]'"
            ) from None
        self.ray = ray
        self.started = address is None
        env = {"env_vars": dict(THREAD_ENV)}
        if self.started:
            ray.init(
                num_cpus=workers or os.cpu_count(),
                object_store_memory=LOCAL_OBJECT_STORE,
                include_dashboard=False,
                runtime_env=env,
                log_to_driver=False,
            )
        else:
            try:
                ray.init(address=address, runtime_env=env, log_to_driver=False)
            except (ConnectionError, RuntimeError, ValueError) as error:
                message = " ".join(str(error).split())
                problem = f"cannot join {address}: {message}"
                raise InputError("command line", "--ray", problem) from None
        self.task = ray.remote(num_cpus=1, max_retries=0)(_remote_run)
        self.keep_logs, self.timeout = keep_logs, timeout
        self.pending: dict = {}

    def submit(self, spec: RunSpec) -> None:
        reference = self.task.remote(spec, self.keep_logs, self.timeout)
        self.pending[reference] = spec

    def finished(self) -> Iterator[Finished]:
        while self.pending:
            ready, _ = self.ray.wait(list(self.pending), num_returns=1)
            spec = self.pending.pop(ready[0])
            try:
                row, log = self.ray.get(ready[0])
            except self.ray.exceptions.RayError as error:  # the task or its node died
                message = " ".join(str(error).split())[:300]
                row, log = error_row(spec, f"{type(error).__name__}: {message}"), None
            yield Finished(row, log)

    def close(self, interrupted: bool = False) -> None:
        """Disconnect, stopping a Ray instance started here. Runs still going need no
        ``ray.cancel``: the driver's disconnect ends its job, and every raylet kills the
        job's workers. ``ray.cancel`` would race a task finishing at that moment (Ray 2.60
        aborts the driver: "Tried to complete task that was not pending", exit 1)."""
        self.ray.shutdown()
