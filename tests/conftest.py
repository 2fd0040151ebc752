import signal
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
