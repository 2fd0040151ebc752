"""Running a whole sweep: validate, pick the runs still missing, hand them to an executor and
record each row as it comes back."""

from __future__ import annotations

import os
from pathlib import Path

from ehgrn.errors import InputError
from ehgrn.sweep.executor import Executor
from ehgrn.sweep.results import RESULTS, Results, read_rows
from ehgrn.sweep.spec import Sweep, load_sweep

#: ``ray`` argument meaning "start a local Ray instance".
LOCAL_RAY = ""


def _executor(
    workers: int, ray: str | None, directory: Path, logs: bool, timeout: float | None, given: bool
) -> Executor:
    if ray is None:
        from ehgrn.sweep.local import LocalExecutor

        return LocalExecutor(workers, directory / "logs" if logs else None, timeout)
    from ehgrn.sweep.ray import RayExecutor

    address = ray or None
    return RayExecutor(address, workers if given or address is None else None, logs, timeout)


def _progress(total: int, name: str, enabled: bool):
    from tqdm import tqdm

    return tqdm(total=total, desc=name, unit="run", disable=not enabled, dynamic_ncols=True)


def run_sweep(
    sweep_path: str | Path,
    out: str | Path,
    workers: int | None = None,
    ray: str | None = None,
    resume: bool = False,
    run_timeout: float | None = None,
    logs: bool = False,
    progress: bool = False,
) -> Results:
    """Run every missing run of the sweep into ``out``; ``ray`` is None (local workers),
    ``LOCAL_RAY`` (start a local Ray instance) or a cluster address.

    Everything is validated before anything is written. Ctrl-C stops the workers (and a Ray
    instance started here) and re-raises; the finished rows stay in ``out``.
    """
    if workers is not None and workers < 1:
        raise InputError("command line", "--workers", f"must be >= 1, got {workers}")
    if run_timeout is not None and not run_timeout > 0:
        raise InputError("command line", "--run-timeout", f"must be > 0 s, got {run_timeout}")
    sweep: Sweep = load_sweep(sweep_path)
    directory = Path(out)
    if directory.exists() and not directory.is_dir():
        raise InputError(str(directory), "--out", "is not a folder")
    if (directory / RESULTS).exists() and not resume:
        raise InputError(str(directory), "--out", "already holds results (add --resume)")
    results = Results(directory, sweep.name, sweep.grid_fields, read_rows(directory))
    done = results.done
    todo = [spec for spec in sweep.runs if spec.run not in done]
    if not todo:
        results.write()
        return results
    count = min(workers or os.cpu_count() or 1, len(todo))
    executor = _executor(count, ray, directory, logs, run_timeout, workers is not None)
    bar = _progress(len(todo), sweep.name, progress)
    failed = 0
    try:
        for spec in todo:
            executor.submit(spec)
        for finished in executor.finished():
            results.add(finished.row, finished.log)
            failed += finished.row["error"] is not None
            bar.set_postfix(done=bar.n + 1 - failed, failed=failed, to_go=len(todo) - bar.n - 1)
            bar.update(1)
    except KeyboardInterrupt:
        executor.close(interrupted=True)
        raise
    finally:
        bar.close()
    executor.close()
    return results
