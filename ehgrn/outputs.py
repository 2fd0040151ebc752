"""Writing output files whole or not at all: a failed run leaves nothing half-written."""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; it replaces ``path`` only if the block succeeds."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    handle, temporary = tempfile.mkstemp(
        prefix=f".{target.stem}.", suffix=target.suffix, dir=target.parent
    )
    os.close(handle)
    try:
        yield Path(temporary)
        os.chmod(temporary, 0o644)
        os.replace(temporary, target)
    except OSError as error:
        if error.filename is None or error.filename == temporary:  # name the user's path
            raise OSError(error.errno, error.strerror, str(target)) from None
        raise
    finally:
        if os.path.exists(temporary):
            os.unlink(temporary)


def _finite(value: object) -> object:
    """``value`` with every NaN or infinite float replaced by ``None`` (JSON has neither)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {key: _finite(item) for key, item in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(item) for item in value]
    return value


def write_json(path: str | Path, data: object) -> None:
    """Valid JSON (non-finite numbers become null), written atomically."""
    text = json.dumps(_finite(data), indent=2, allow_nan=False) + "\n"
    with atomic_path(path) as temporary:
        temporary.write_text(text)


# Checks before any work (issue 13) ---------------------------------------------------------
def _existing_ancestor(path: Path) -> Path:
    for parent in path.parents:
        if parent.exists():
            return parent
    return Path("/")


def _check_writable_folder(folder: Path, label: str, shown: str) -> None:
    """``folder`` exists or can be created, and files can be created in it."""
    from ehgrn.errors import InputError

    if folder.exists() and not folder.is_dir():
        raise InputError("command line", label, f"{shown}: {folder} is a file, not a folder")
    base = folder if folder.exists() else _existing_ancestor(folder)
    if not base.is_dir():
        raise InputError("command line", label, f"{shown}: {base} is a file, not a folder")
    try:
        handle, probe = tempfile.mkstemp(prefix=".ehgrn-probe.", dir=base)
    except OSError as error:
        raise InputError(
            "command line", label, f"{shown}: cannot write in {base} ({error.strerror})"
        ) from None
    os.close(handle)
    os.unlink(probe)


def check_outputs(
    inputs: dict[str, str | Path | None],
    outputs: dict[str, str | Path | None],
    folders: dict[str, str | Path | None] | None = None,
) -> None:
    """Refuse, before any work, every output that cannot be written whole.

    ``inputs``, ``outputs`` and ``folders`` map an argument's name (``"--log"``) to its path
    (``None``: not given). An output must not be a folder or a device, its folder must
    exist or be creatable and writable, and it must not be the same file as an input or as
    another output (paths resolved, links followed). Raises ``InputError`` (exit 2).
    """
    from ehgrn.errors import InputError

    seen: dict[Path, str] = {}
    for label, path in inputs.items():
        if path is not None:
            seen[Path(path).resolve()] = label
    for label, path in outputs.items():
        if path is None:
            continue
        shown = str(path)
        if not shown:
            raise InputError("command line", label, "is an empty path")
        target = Path(path).resolve()
        if target in seen:
            other = seen[target]
            what = "the input" if other in inputs else "the output of"
            raise InputError(
                "command line", label, f"{shown} is also {what} {other}; give another path"
            )
        seen[target] = label
        if target.is_dir():
            raise InputError("command line", label, f"{shown} is a folder, not a file")
        if target.exists() and not target.is_file():
            raise InputError("command line", label, f"{shown} is not a regular file")
        _check_writable_folder(target.parent, label, shown)
    for label, path in (folders or {}).items():
        if path is not None:
            folder = Path(path).resolve()
            if folder in seen:
                raise InputError(
                    "command line", label, f"{path} is also the file of {seen[folder]}"
                )
            _check_writable_folder(folder, label, str(path))


def check_extra(module: str, label: str, extra: str) -> None:
    """An optional extra (``matplotlib``, ``imageio``) is importable, checked before any work."""
    import importlib.util

    from ehgrn.errors import InputError

    if importlib.util.find_spec(module) is None:
        raise InputError("command line", label, f"needs {module}: pip install 'ehgrn[{extra}]'")


def disk_full(error: OSError) -> bool:
    import errno

    return error.errno in (errno.ENOSPC, errno.EDQUOT)
