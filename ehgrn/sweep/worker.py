"""One run of a sweep, as every executor runs it: scene text in, one results row out.

Everything a run needs is imported with this module, before any run's deadline starts (an
alarm inside an import would leave a half-imported module behind).

A run that fails (physics blow-up, time-out, any exception) becomes a row with its one-line
``error``; the sweep goes on.
"""

from __future__ import annotations

import signal
import threading
import tomllib
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import tomli_w

from ehgrn.interrupts import RETRY, Signalled, numba_busy, raised_by_signal
from ehgrn.metrics import failed_criteria
from ehgrn.observers.mcap_log import McapLogger
from ehgrn.observers.metrics_observer import MetricsObserver
from ehgrn.scene import Scene, parse_scene
from ehgrn.sim.arena import Arena, build_arena, spawn_poses
from ehgrn.sim.simulation import Simulation
from ehgrn.sweep.spec import RunSpec
from ehgrn.upper.genome import genome_from_dict


class RunTimeout(Signalled):
    """The run took longer than ``--run-timeout``."""


def succeeded(metrics: dict, max_speed: float) -> bool:
    """Contract section 6's rule (``ehgrn.metrics.failed_criteria``); a missing ``complete``
    counts as true and a missing ``obstacle_contacts`` as 0."""
    return not failed_criteria(metrics, max_speed)


@contextmanager
def _deadline(seconds: float | None) -> Iterator[None]:
    """Raise ``RunTimeout`` after ``seconds`` of wall time (main thread only).

    Not while numba holds its compiler lock (compiling a kernel, or loading one from its
    cache on its first call in this process): there the alarm can land in one of
    llvmlite's ctypes callbacks, which swallows the exception and leaves LLVM broken, and
    the worker's next run crashes (exit -11). The deadline then tries again every
    ``interrupts.RETRY`` s until the lock is free."""
    if not seconds or threading.current_thread() is not threading.main_thread():
        yield
        return

    def expire(signum, frame):
        if numba_busy():
            signal.setitimer(signal.ITIMER_REAL, RETRY)
            return
        raise RunTimeout(f"run timed out after {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def _one_line(error: BaseException) -> str:
    """The error of a row: a deadline that landed inside a compiled kernel as itself."""
    error = raised_by_signal(error) or error
    text = " ".join(str(error).split()) or type(error).__name__
    return text if isinstance(error, RunTimeout) else f"{type(error).__name__}: {text}"


#: Worlds compiled by this worker, by their scene text without its seed (a few variants).
_ARENAS: dict[str, Arena] = {}
ARENAS_KEPT = 4


def _arena_for(scene: Scene) -> Arena | None:
    """The world this worker compiled for the same variant under another seed, if any."""
    table = tomllib.loads(scene.text)
    table.pop("seed", None)
    key = tomli_w.dumps(table)
    if key not in _ARENAS:
        if len(_ARENAS) >= ARENAS_KEPT:
            _ARENAS.pop(next(iter(_ARENAS)))
        _ARENAS[key] = build_arena(scene, spawn_poses(scene, np.random.default_rng(scene.seed)))
    return _ARENAS[key]


def simulate(spec: RunSpec, log_path: str | Path | None = None, reuse: bool = True) -> dict:
    """The metrics of one run; with ``log_path`` its MCAP log is written there. ``reuse``:
    build the MuJoCo model once per scene variant and reuse it across seeds."""
    scene = parse_scene(spec.scene_text, spec.source)
    genome = genome_from_dict(spec.genome, spec.source)
    metrics = MetricsObserver()
    arena = _arena_for(scene) if reuse else None
    simulation = Simulation(scene, genome, observers=[metrics], arena=arena)
    if log_path:
        simulation.observers.append(McapLogger.of(log_path, simulation))
    simulation.run()
    return metrics.metrics


def run_one(spec: RunSpec, log_path: str | None = None, timeout: float | None = None) -> dict:
    """The results row of one run (never raises for a failed run)."""
    row: dict = {"run": spec.run, "scene": spec.scene, "seed": spec.seed, **spec.grid}
    row.update(success=False, error=None)
    try:
        with _deadline(timeout):
            metrics = simulate(spec, log_path)
        metrics = dict(metrics)
        metrics["scene_name"] = metrics.pop("scene", None)
        row.update(metrics)
        row["failed_criteria"] = failed_criteria(metrics, spec.max_speed)
        row["success"] = not row["failed_criteria"]
    except Exception as error:  # every failure is recorded in its row; a log stays, cut short
        row["error"] = _one_line(error)
    row["scene_text"] = spec.scene_text
    return row
