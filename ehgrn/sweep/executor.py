"""The one interface the sweep driver sees: submit run specs, receive rows as runs finish."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Iterator
from dataclasses import dataclass

from ehgrn.sweep.spec import RunSpec


@dataclass(frozen=True)
class Finished:
    """A finished run: its results row, and its MCAP log's bytes when logs come back over
    the wire (Ray) rather than being written in place (local workers)."""

    row: dict
    log: bytes | None = None


def error_row(spec: RunSpec, message: str) -> dict:
    """The row of a run that produced none (its worker or node died, or it was killed)."""
    row = {"run": spec.run, "scene": spec.scene, "seed": spec.seed, **spec.grid}
    return {**row, "success": False, "error": message, "scene_text": spec.scene_text}


class Executor(ABC):
    """Runs ``RunSpec``s somewhere; ``close`` stops whatever it started."""

    @abstractmethod
    def submit(self, spec: RunSpec) -> None: ...

    @abstractmethod
    def finished(self) -> Iterator[Finished]:
        """Yield every submitted run once, in the order they finish."""

    @abstractmethod
    def close(self, interrupted: bool = False) -> None:
        """Release the workers; ``interrupted`` also stops runs still going."""
