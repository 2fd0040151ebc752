"""The 26 evolvable parameters of the upper layer (paper Section III.A) and their JSON form.

Layout (Fig. 1): gene g_j (j = 1..3) has two internal genes, one regulated by the target
protein p1 (theta_{2j-1}, t_{2j-1}) and one by the obstacle protein p2 (theta_{2j}, t_{2j}),
combined by c_j with theta_{6+j}. The morphogen M regulates each g_j by t_{6+j} with
theta_{9+j}, and combines the three by c_4 with theta_13.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ehgrn.errors import InputError, read_input
from ehgrn.upper.motifs import Logic, Regulation

N_THETA = 13
N_REGULATION = 9
N_LOGIC = 4
N_PARAMETERS = N_THETA + N_REGULATION + N_LOGIC
FORMAT_VERSION = 1

#: Upper bounds of theta_1..13: theta_7, 8, 9 and 13 lie in [0, 2], the rest in [0, 1].
THETA_UPPER = np.array([1, 1, 1, 1, 1, 1, 2, 2, 2, 1, 1, 1, 2], dtype=float)
LOWER_BOUNDS = np.zeros(N_PARAMETERS)
UPPER_BOUNDS = np.concatenate([THETA_UPPER, np.ones(N_REGULATION + N_LOGIC)])


@dataclass(frozen=True)
class Genome:
    """One decoded parameter set: thresholds, regulation types and gate logics."""

    theta: NDArray[np.float64]
    regulation: NDArray[np.int64]
    logic: NDArray[np.int64]

    def __post_init__(self) -> None:
        object.__setattr__(self, "theta", np.asarray(self.theta, dtype=float).reshape(N_THETA))
        object.__setattr__(
            self, "regulation", np.asarray(self.regulation, dtype=np.int64).reshape(N_REGULATION)
        )
        object.__setattr__(self, "logic", np.asarray(self.logic, dtype=np.int64).reshape(N_LOGIC))

    def to_dict(self) -> dict:
        return {
            "format_version": FORMAT_VERSION,
            "theta": [float(v) for v in self.theta],
            "regulation": [Regulation(int(v)).name.lower() for v in self.regulation],
            "logic": [Logic(int(v)).name.lower() for v in self.logic],
        }

    def to_vector(self) -> NDArray[np.float64]:
        """The continuous 26-vector that ``decode`` maps back to this genome (AND/OR only)."""
        if np.any(self.logic == Logic.XOR):
            raise ValueError("XOR gates have no place in the paper's continuous encoding")
        return np.concatenate([self.theta, 0.25 + 0.5 * self.regulation, 0.25 + 0.5 * self.logic])


def decode(vectors: NDArray[np.floating]) -> tuple[NDArray, NDArray, NDArray]:
    """Split continuous vectors (..., 26) into theta, t and c as the paper does (< 0.5 -> 0).

    Values are clipped to the bounds first, so every decoded genome is within them.
    """
    clipped = np.clip(np.asarray(vectors, dtype=float), LOWER_BOUNDS, UPPER_BOUNDS)
    theta = clipped[..., :N_THETA]
    regulation = (clipped[..., N_THETA : N_THETA + N_REGULATION] >= 0.5).astype(np.int64)
    logic = (clipped[..., N_THETA + N_REGULATION :] >= 0.5).astype(np.int64)
    return theta, regulation, logic


def genome_from_vector(vector: NDArray[np.floating]) -> Genome:
    return Genome(*decode(vector))


def _parse_enum(values: object, enum: type, count: int, source: str, field: str) -> list[int]:
    if not isinstance(values, list) or len(values) != count:
        raise InputError(source, field, f"must be a list of {count} entries")
    parsed = []
    for index, value in enumerate(values):
        if isinstance(value, str) and value.upper() in enum.__members__:
            parsed.append(int(enum[value.upper()]))
        elif isinstance(value, int) and not isinstance(value, bool) and value in iter(enum):
            parsed.append(int(value))
        else:
            names = ", ".join(m.name.lower() for m in enum)
            raise InputError(source, f"{field}[{index}]", f"must be one of {names}, got {value!r}")
    return parsed


def genome_from_dict(data: object, source: str = "<parameters>") -> Genome:
    """Validate a parameter mapping (a file's ``genome`` entry or the file itself)."""
    if not isinstance(data, dict):
        raise InputError(source, "genome", "must be a JSON object")
    if "genome" in data:
        return genome_from_dict(data["genome"], source)
    version = data.get("format_version")
    if isinstance(version, bool) or version != FORMAT_VERSION:
        raise InputError(source, "format_version", f"must be {FORMAT_VERSION}, got {version!r}")
    theta = data.get("theta")
    if not isinstance(theta, list) or len(theta) != N_THETA:
        raise InputError(source, "theta", f"must be a list of {N_THETA} numbers")
    for index, value in enumerate(theta):
        if isinstance(value, bool) or not isinstance(value, int | float) or not np.isfinite(value):
            raise InputError(source, f"theta[{index}]", f"must be a finite number, got {value!r}")
        if not 0.0 <= value <= THETA_UPPER[index]:
            raise InputError(
                source, f"theta[{index}]", f"{value} is outside [0, {THETA_UPPER[index]:g}]"
            )
    regulation = _parse_enum(data.get("regulation"), Regulation, N_REGULATION, source, "regulation")
    logic = _parse_enum(data.get("logic"), Logic, N_LOGIC, source, "logic")
    return Genome(np.array(theta, dtype=float), np.array(regulation), np.array(logic))


def load_genome(path: str | Path) -> Genome:
    """Read a parameter JSON file; any problem is an ``InputError`` naming file and field."""
    source = str(path)
    text = read_input(path, "params")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as error:
        raise InputError(
            source, "params", f"is not valid JSON ({error.msg}, line {error.lineno})"
        ) from None
    except RecursionError:
        raise InputError(source, "params", "nests too deeply to parse") from None
    return genome_from_dict(data, source)


def save_genome(genome: Genome, path: str | Path, **extra: object) -> None:
    """Write a parameter file; ``extra`` entries (fitness, history, ...) sit beside ``genome``."""
    Path(path).write_text(json.dumps({"genome": genome.to_dict(), **extra}, indent=2) + "\n")


PRESETS = ("default", "paper")


def preset(name: str) -> Genome:
    """A shipped parameter set: ``paper`` (published theta) or ``default`` (evolved here)."""
    if name not in PRESETS:
        raise KeyError(name)
    text = resources.files("ehgrn.params").joinpath(f"{name}.json").read_text()
    return genome_from_dict(json.loads(text), f"ehgrn/params/{name}.json")


def resolve_genome(spec: str, source: str = "<scene>", field: str = "params") -> Genome:
    """A preset name or a path to a parameter file.

    A relative path given by a scene file (``source``) is taken from the scene's folder; from
    the current directory when no such file is there (or ``source`` is not a file).
    """
    if spec in PRESETS:
        return preset(spec)
    path = Path(spec)
    if not path.is_absolute() and Path(source).is_file():
        beside = Path(source).parent / path
        if beside.exists():
            path = beside
    if not path.exists():
        raise InputError(
            source, field, f"{spec} is neither a preset ({', '.join(PRESETS)}) nor a file"
        )
    return load_genome(path)
