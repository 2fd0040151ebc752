"""The one error users see for bad input: it names the file, the field and the problem.

Every user file (scene, parameter file, checkpoint, sweep file) is read through
``read_input``: regular files only, at most ``MAX_INPUT_BYTES``, UTF-8, and nesting of at
most ``MAX_NESTING`` brackets, so that no input can block, exhaust memory or overflow the
parsers' recursion.
"""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path

#: Largest user input file (bytes): far above any real scene or parameter set.
MAX_INPUT_BYTES = 16 * 1024 * 1024
#: Deepest nesting of ``[`` / ``{`` in a TOML or JSON input (scenes need 3).
MAX_NESTING = 64


class InputError(Exception):
    """Bad user input. The CLI prints ``str(error)`` as one line and exits with status 2."""

    def __init__(self, source: str, field: str, problem: str) -> None:
        problem = " ".join(str(problem).split())  # always one line
        super().__init__(f"{source}: {field}: {problem}")
        self.source, self.field, self.problem = source, field, problem


class SimulationError(RuntimeError):
    """The physics diverged or the run cannot go on; the CLI exits with status 1."""


_QUOTED_OR_COMMENT = re.compile(r'"(?:\\.|[^"\\\n])*"|\'[^\'\n]*\'|#[^\n]*')


def nesting_depth(text: str) -> int:
    """Deepest bracket nesting of ``text``, ignoring brackets in quoted strings and comments.

    A pre-scan (linear, vectorised), so that a deeply nested input is refused before a
    recursive parser sees it. An unbalanced input only makes the estimate larger.
    """
    import numpy as np

    stripped = _QUOTED_OR_COMMENT.sub("", text).encode("utf-8", "replace")
    codes = np.frombuffer(stripped, dtype=np.uint8)
    steps = np.isin(codes, (ord("["), ord("{"))).astype(np.int64)
    steps -= np.isin(codes, (ord("]"), ord("}")))
    return int(np.cumsum(steps).max(initial=0))


def check_regular_file(path: str | Path, field: str) -> os.stat_result:
    """``os.stat`` of a regular file, or an ``InputError`` (FIFOs and devices are not opened)."""
    source = str(path)
    try:
        status = os.stat(path)
    except OSError as error:
        problem = "does not exist" if isinstance(error, FileNotFoundError) else error.strerror
        raise InputError(source, field, f"cannot be read ({problem})") from None
    if stat.S_ISDIR(status.st_mode):
        raise InputError(source, field, "is a directory, not a file")
    if not stat.S_ISREG(status.st_mode):
        raise InputError(source, field, "is not a regular file (a FIFO, socket or device)")
    return status


def read_bytes(path: str | Path, field: str, limit: int = MAX_INPUT_BYTES) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes, or an ``InputError``.

    FIFOs, devices and directories are refused from ``os.stat`` without opening them; the
    file is opened non-blocking and read at most ``limit + 1`` bytes, so that it cannot
    block or grow past the limit while being read.
    """
    source = str(path)
    status = check_regular_file(path, field)
    if status.st_size > limit:
        raise InputError(
            source, field, f"is {status.st_size} bytes; the limit is {limit} bytes ({_mib(limit)})"
        )
    try:
        descriptor = os.open(path, os.O_RDONLY | os.O_NONBLOCK)
        with os.fdopen(descriptor, "rb") as stream:
            if not stat.S_ISREG(os.fstat(stream.fileno()).st_mode):
                raise InputError(source, field, "is not a regular file")
            data = stream.read(limit + 1)
    except OSError as error:
        raise InputError(source, field, f"cannot be read ({error.strerror})") from None
    if len(data) > limit:
        raise InputError(source, field, f"is larger than the limit of {limit} bytes")
    return data


def read_input(path: str | Path, field: str, limit: int = MAX_INPUT_BYTES) -> str:
    """The UTF-8 text of a user's file, or an ``InputError`` naming it and ``field``."""
    data = read_bytes(path, field, limit)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise InputError(
            str(path), field, f"is not UTF-8 text (byte {error.start} is 0x{data[error.start]:02x})"
        ) from None
    check_nesting(text, str(path), field)
    return text


def check_nesting(text: str, source: str, field: str) -> None:
    depth = nesting_depth(text)
    if depth > MAX_NESTING:
        raise InputError(source, field, f"nests brackets {depth} deep; the limit is {MAX_NESTING}")


def _mib(size: int) -> str:
    return f"{size / 1024 / 1024:g} MiB"
