import signal
import subprocess
import sys
import time
from collections.abc import Callable
from pathlib import Path

import pytest

import ehgrn  # noqa: F401  (chooses the GL backend before any test module imports mujoco)

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "scenes"


@pytest.fixture
def write_scene(tmp_path):
    """Write a scene file from TOML text and return its path."""

    def write(text: str, name: str = "scene.toml") -> Path:
        path = tmp_path / name
        path.write_text(text)
        return path

    return write


MINIMAL_SCENE = """
name = "minimal"
duration = 2.0
[swarm]
count = 4
spawn = { center = [0.0, -6.0], radius = 1.0 }
[[targets]]
position = [0.0, 0.0]
"""


SHORT_SCENE = """
name = "short"
duration = 4.0
seed = 3
[swarm]
count = 6
spawn = { center = [0.0, -5.0], radius = 1.0 }
[[targets]]
position = [0.0, 0.0]
[[obstacles]]
radius = 0.4
path = [[0.0, 6.0, 4.0], [4.0, 3.0, 4.0]]
"""


@pytest.fixture(scope="session")
def logged_run(tmp_path_factory):
    """``ehgrn run`` of SHORT_SCENE with its log, metrics and snapshots at 1 s and 3.5 s:
    (folder, metrics). Made once for every module that reads it; tests only read it."""
    from ehgrn.jobs import run_job

    folder = tmp_path_factory.mktemp("run")
    scene = folder / "short.toml"
    scene.write_text(SHORT_SCENE)
    metrics = run_job(
        scene, folder / "metrics.json", folder / "run.mcap", [1.0, 3.5], folder / "snapshots"
    )
    return folder, metrics


def default_sigint() -> None:
    """``preexec_fn`` for a CLI the test will Ctrl-C: a shell that starts the suite in the
    background makes its children ignore SIGINT, so give the run a terminal's default."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def start_cli(
    *arguments: object, text: bool = False, new_session: bool = False
) -> subprocess.Popen:
    """``python -m ehgrn.cli ARGUMENTS`` in a subprocess with piped output, ready for a test
    to signal it (SIGINT at its default; ``new_session``: its own process group, so that a
    Ctrl-C to the group reaches its workers too)."""
    return subprocess.Popen(
        [sys.executable, "-m", "ehgrn.cli", *map(str, arguments)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=text,
        start_new_session=new_session,
        preexec_fn=default_sigint,
    )


def wait_for(
    reached: Callable[[], object],
    process: subprocess.Popen,
    what: str,
    deadline_s: float = 600.0,
    poll_s: float = 0.05,
) -> object:
    """Wait for a state of a running CLI (a file written, a row recorded), never for a
    time: return ``reached()``'s first truthy value. Fails if the process ends first, or
    if ``deadline_s`` (a guard against a hang, not a timing) passes."""
    deadline = time.monotonic() + deadline_s
    while True:
        value = reached()
        if value:
            return value
        assert process.poll() is None, f"the process ended before {what}"
        assert time.monotonic() < deadline, f"{what}: not within {deadline_s:g} s"
        time.sleep(poll_s)


def interrupted_after_compiler_lock(
    seconds: float, inside: Callable[[], None]
) -> tuple[float, BaseException]:
    """Hold numba's compiler lock for ``seconds`` of busy wall time, calling ``inside``
    first (signal handlers run meanwhile), then wait up to 2 s. Returns the exception the
    handlers raised and how long after the lock's release it came (s); fails if it came
    inside the lock or never."""
    from numba.core.compiler_lock import global_compiler_lock

    released = None
    try:
        with global_compiler_lock:
            inside()
            started = time.monotonic()
            while time.monotonic() - started < seconds:
                pass
        released = time.monotonic()
        time.sleep(2.0)
    except BaseException as raised:  # KeyboardInterrupt included
        if released is None:
            raise AssertionError("raised while numba held its compiler lock") from raised
        return time.monotonic() - released, raised
    raise AssertionError("nothing was raised after the lock was free")


def inside_a_kernel(error: BaseException) -> SystemError:
    """``error`` as numba's dispatcher gives it back when a signal handler raised it while
    a compiled kernel called back into Python: SystemErrors caused by it."""
    inner = SystemError("_numba_unpickle returned a result with an exception set")
    inner.__cause__ = error
    outer = SystemError(
        "CPUDispatcher(<function hit_sightings>) returned a result with an exception set"
    )
    outer.__cause__ = inner
    return outer
