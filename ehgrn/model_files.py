"""Where the robot model (MJCF) lives: one copy, the repository's top-level ``models/``.

A source checkout and an editable install read it there; a built wheel carries it as
``ehgrn/models`` (``setup.py`` copies it in at build time, so git holds one copy only).
"""

from __future__ import annotations

from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent
_ROBOT = "epuck.xml"


def models_dir() -> Path:
    """The folder of ``epuck.xml`` and ``scene.xml``."""
    for folder in (_PACKAGE.parent / "models", _PACKAGE / "models"):
        if (folder / _ROBOT).is_file():
            return folder
    raise FileNotFoundError(f"no {_ROBOT} in {_PACKAGE.parent / 'models'} or {_PACKAGE / 'models'}")
