"""The one error users see for bad input: it names the file, the field and the problem."""

from __future__ import annotations


class InputError(Exception):
    """Bad user input. The CLI prints ``str(error)`` as one line and exits with status 2."""

    def __init__(self, source: str, field: str, problem: str) -> None:
        super().__init__(f"{source}: {field}: {problem}")
        self.source, self.field, self.problem = source, field, problem


class SimulationError(RuntimeError):
    """The physics diverged or the run cannot go on; the CLI exits with status 1."""
