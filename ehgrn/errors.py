"""The one error users see for bad input: it names the file, the field and the problem."""

from __future__ import annotations

from pathlib import Path


class InputError(Exception):
    """Bad user input. The CLI prints ``str(error)`` as one line and exits with status 2."""

    def __init__(self, source: str, field: str, problem: str) -> None:
        super().__init__(f"{source}: {field}: {problem}")
        self.source, self.field, self.problem = source, field, problem


class SimulationError(RuntimeError):
    """The physics diverged or the run cannot go on; the CLI exits with status 1."""


def read_input(path: str | Path, field: str) -> str:
    """The text of a user's file, or an ``InputError`` naming it and ``field``."""
    try:
        return Path(path).read_text()
    except OSError as error:
        raise InputError(str(path), field, f"cannot be read ({error.strerror})") from None
