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
