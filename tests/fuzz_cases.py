"""Fuzz cases for the command line (issue 13): mutants of every scene, the parameter files and
a log, special files, bad outputs and bad arguments, each with the outcome the contract asks.

Used by ``tests/test_fuzz.py`` and ``tools/fuzz_report.py``. A case is built into a fresh
folder (``case.build(folder) -> argv``) and run in-process with ``ehgrn.cli.main``.
"""

from __future__ import annotations

import copy
import json
import math
import os
import random
import tomllib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENES = sorted((ROOT / "scenes").glob("*.toml"))
PARAMS = sorted((ROOT / "ehgrn" / "params").glob("*.json"))
#: Cases refused must leave nothing in this sub-folder of a case's folder.
OUT = "out"

#: Groups of the issue's list, in its order.
GROUPS = (
    "inputs",
    "sizes",
    "silent physics",
    "outputs",
    "extras",
    "damaged logs",
    "interrupted runs",
    "arguments",
    "unsafe loading",
    "smaller things",
)


@dataclass(frozen=True)
class Case:
    group: str
    name: str
    build: Callable[[Path], list[str]]  # folder -> argv
    expect: str = "refused"  # "refused": exit 2, one stderr line, nothing in OUT
    needs_log: bool = False  # build gets a finished log at folder / "source.mcap"


# TOML text ---------------------------------------------------------------------------------
def _value(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(_value(item) for item in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(k)} = {_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(type(value))


def to_toml(data: dict) -> str:
    """A TOML document of ``data`` with every table inline (enough for scenes)."""
    return "".join(f"{json.dumps(key)} = {_value(value)}\n" for key, value in data.items())


# Scene mutants -----------------------------------------------------------------------------
def _set(data: dict, path: str, value: object) -> dict:
    data = copy.deepcopy(data)
    node = data
    keys = path.split(".")
    for key in keys[:-1]:
        node = node[int(key)] if isinstance(node, list) else node.setdefault(key, {})
    last = keys[-1]
    if isinstance(node, list):
        node[int(last)] = value
    elif value is _DELETE:
        node.pop(last, None)
    else:
        node[last] = value
    return data


_DELETE = object()


def scene_mutants(data: dict) -> list[tuple[str, str, dict]]:
    """(group, name, mutated scene) for one scene; every one is contract-invalid."""
    mutants: list[tuple[str, str, dict]] = []
    for key in ("name", "duration", "swarm", "swarm.count", "targets"):
        mutants.append(("inputs", f"missing {key}", _set(data, key, _DELETE)))
    numbers = ["duration", "swarm.count", "targets.0.position"]
    numbers += [k for k in ("swarm.sensing_range", "swarm.comm_range", "swarm.max_speed")]
    for key in numbers:
        for bad in (-1.0, 0, float("nan"), float("inf"), "text", True, [], {"a": 1}):
            mutants.append(("inputs", f"{key} = {bad!r}", _set(data, key, bad)))
    mutants.append(("inputs", "unknown key", _set(data, "colour", "blue")))
    mutants.append(("inputs", "unknown swarm key", _set(data, "swarm.colour", 1)))
    mutants.append(("inputs", "seed -1", _set(data, "seed", -1)))
    mutants.append(("inputs", "seed 1.5", _set(data, "seed", 1.5)))
    mutants.append(("inputs", "target position of 3", _set(data, "targets.0.position", [1, 2, 3])))
    mutants.append(("inputs", "no targets", _set(data, "targets", [])))
    mutants.append(
        ("inputs", "path times decrease", _set(data, "targets.0", {"path": [[1, 0, 0], [0, 1, 1]]}))
    )
    mutants.append(
        (
            "inputs",
            "position and path",
            _set(data, "targets.0", {"position": [0, 0], "path": [[0, 0, 0], [1, 1, 1]]}),
        )
    )
    mutants.append(("inputs", "d_max below d_min", _set(data, "pattern", {"d_min": 3, "d_max": 2})))
    mutants.append(("inputs", "params missing file", _set(data, "pattern.params", "nope.json")))
    mutants.append(("inputs", "positions count mismatch", _positions(data, 3, 2.0, rows=2)))
    mutants.append(("sizes", "count 2^62", _set(data, "swarm.count", 2**62)))
    mutants.append(("sizes", "count 25000", _set(data, "swarm.count", 25000)))
    mutants.append(("sizes", "targets 1e5 m apart", _far_targets(data, 1e5)))
    mutants.append(("sizes", "500 robots in a small disc", _spawn(data, count=500, radius=0.5)))
    mutants.append(("sizes", "spawn radius 1e300", _spawn(data, radius=1e300)))
    mutants.append(("sizes", "duration 1e300", _set(data, "duration", 1e300)))
    mutants.append(("sizes", "coordinate 1e9", _set(data, "targets.0.position", [1e9, 0.0])))
    mutants.append(("silent physics", "robots at one point", _positions(data, 20, 0.0)))
    mutants.append(("silent physics", "robots 1 cm apart", _positions(data, 20, 0.01)))
    mutants.append(("silent physics", "all rates 1 Hz", _rates(data, 1.0)))
    mutants.append(
        (
            "silent physics",
            "control 5 Hz at 0.8 m/s",
            _set(  # at the paper's cap whatever the scene's profile (an e-puck is slow enough)
                _set(data, "swarm.max_speed", 0.8),
                "rates",
                {"control_hz": 5.0, "upper_hz": 1.0, "physics_hz": 200.0, "log_hz": 5.0},
            ),
        )
    )
    mutants.append(
        ("smaller things", "duration under a control step", _set(data, "duration", 0.01))
    )
    return mutants


def _positions(data: dict, count: int, gap: float, rows: int | None = None) -> dict:
    swarm = copy.deepcopy(data["swarm"])
    swarm.pop("spawn", None)
    swarm["count"] = count
    swarm["positions"] = [[5.0 + gap * i, 5.0, 0.0] for i in range(rows or count)]
    return {**copy.deepcopy(data), "swarm": swarm}


def _spawn(data: dict, count: int | None = None, radius: float = 3.0) -> dict:
    swarm = copy.deepcopy(data["swarm"])
    swarm.pop("positions", None)
    swarm["spawn"] = {"center": [0.0, -8.0], "radius": radius}
    if count is not None:
        swarm["count"] = count
    return {**copy.deepcopy(data), "swarm": swarm}


def _far_targets(data: dict, apart: float) -> dict:
    return {**copy.deepcopy(data), "targets": [{"position": [0.0, 0.0]}, {"position": [apart, 0]}]}


def _rates(data: dict, hz: float) -> dict:
    rates = {"physics_hz": hz, "control_hz": hz, "upper_hz": hz, "log_hz": hz}
    return {**copy.deepcopy(data), "rates": rates}


def _scene_case(group: str, name: str, text: str | bytes, command: str = "run") -> Case:
    def build(folder: Path) -> list[str]:
        path = folder / "scene.toml"
        if isinstance(text, bytes):
            path.write_bytes(text)
        else:
            path.write_text(text)
        out = folder / OUT
        if command == "run":
            return [
                "run",
                str(path),
                "--log",
                str(out / "run.mcap"),
                "--metrics",
                str(out / "m.json"),
            ]
        if command == "pattern":
            return ["pattern", str(path), "--json", str(out / "p.json")]
        return ["export", str(path), "-o", str(out / "model.xml")]

    return Case(group, name, build)


def _special_scene(group: str, name: str, make: Callable[[Path], Path], command="run") -> Case:
    def build(folder: Path) -> list[str]:
        path = make(folder)
        out = folder / OUT
        if command == "pattern":
            return ["pattern", str(path), "--json", str(out / "p.json")]
        return ["run", str(path), "--log", str(out / "run.mcap"), "--metrics", str(out / "m.json")]

    return Case(group, name, build)


def _fifo(folder: Path) -> Path:
    path = folder / "fifo.toml"
    os.mkfifo(path)
    return path


def _write(name: str, data: bytes | str) -> Callable[[Path], Path]:
    def make(folder: Path) -> Path:
        path = folder / name
        if isinstance(data, bytes):
            path.write_bytes(data)
        else:
            path.write_text(data)
        return path

    return make


def _sparse(name: str, size: int) -> Callable[[Path], Path]:
    def make(folder: Path) -> Path:
        path = folder / name
        with open(path, "wb") as stream:
            stream.truncate(size)
        return path

    return make


def special_scene_cases() -> list[Case]:
    base = SCENES[0].read_text()
    deep = "name = 'x'\nduration = 1.0\nswarm = " + "[" * 100_000 + "]" * 100_000 + "\n"
    return [
        _special_scene("inputs", "scene is a FIFO", _fifo),
        _special_scene("inputs", "scene is /dev/zero", lambda folder: Path("/dev/zero")),
        _special_scene("inputs", "scene is a folder", lambda folder: folder),
        _special_scene("inputs", "scene missing", lambda folder: folder / "none.toml"),
        _special_scene("inputs", "scene not UTF-8", _write("latin.toml", b'name = "caf\xe9"\n')),
        _special_scene("inputs", "scene UTF-16", _write("u16.toml", base.encode("utf-16"))),
        _special_scene("inputs", "scene deep nesting", _write("deep.toml", deep)),
        _special_scene(
            "inputs", "scene deep nesting (pattern)", _write("deep.toml", deep), "pattern"
        ),
        _special_scene("inputs", "scene 17 MiB", _sparse("huge.toml", 17 * 1024 * 1024)),
        _special_scene("inputs", "scene empty", _write("empty.toml", "")),
        _special_scene("inputs", "scene binary", _write("bin.toml", bytes(range(256)) * 4)),
        _special_scene("inputs", "scene unterminated", _write("bad.toml", base + 'x = "open\n')),
    ]


def all_scene_cases(sample: int | None = None, seed: int = 0) -> list[Case]:
    cases = []
    for path in SCENES:
        data = tomllib.loads(path.read_text())
        for group, name, mutant in scene_mutants(data):
            command = "pattern" if group == "inputs" and "position" in name else "run"
            cases.append(_scene_case(group, f"{path.stem}: {name}", to_toml(mutant), command))
        text = path.read_text()
        cases.append(
            _scene_case(
                "inputs",
                f"{path.stem}: non-UTF-8 byte",
                text.encode()[:40] + b"\xff\xfe" + text.encode()[40:],
            )
        )
    if sample is not None:
        cases = random.Random(seed).sample(cases, min(sample, len(cases)))
    return cases


# Parameter files ---------------------------------------------------------------------------
def params_mutants(data: dict) -> list[tuple[str, str, str]]:
    genome = data.get("genome", data)
    out: list[tuple[str, str, str]] = []

    def with_genome(name: str, change: Callable[[dict], None], group: str = "inputs") -> None:
        copied = copy.deepcopy(genome)
        change(copied)
        out.append((group, name, json.dumps({"genome": copied})))

    with_genome(
        "format_version true", lambda g: g.__setitem__("format_version", True), "smaller things"
    )
    with_genome("format_version 2", lambda g: g.__setitem__("format_version", 2))
    with_genome("format_version '1'", lambda g: g.__setitem__("format_version", "1"))
    with_genome("theta short", lambda g: g.__setitem__("theta", g["theta"][:5]))
    with_genome("theta out of range", lambda g: g["theta"].__setitem__(0, 5.0))
    with_genome("theta negative", lambda g: g["theta"].__setitem__(1, -0.1))
    with_genome("theta text", lambda g: g["theta"].__setitem__(2, "x"))
    with_genome("theta bool", lambda g: g["theta"].__setitem__(2, True))
    with_genome("regulation unknown", lambda g: g["regulation"].__setitem__(0, "sideways"))
    with_genome("regulation short", lambda g: g.__setitem__("regulation", g["regulation"][:2]))
    with_genome("logic unknown", lambda g: g["logic"].__setitem__(0, "nand"))
    with_genome("logic missing", lambda g: g.pop("logic"))
    with_genome("theta missing", lambda g: g.pop("theta"))
    text = json.dumps({"genome": genome})
    out.append(("inputs", "theta NaN", text.replace(str(genome["theta"][0]), "NaN", 1)))
    out.append(("inputs", "theta Infinity", text.replace(str(genome["theta"][0]), "Infinity", 1)))
    out.append(("inputs", "not JSON", text[: len(text) // 2]))
    out.append(("inputs", "a list", "[1, 2, 3]"))
    out.append(("inputs", "deep nesting", "[" * 100_000 + "]" * 100_000))
    out.append(("inputs", "genome a string", json.dumps({"genome": "theta"})))
    return out


def _params_case(group: str, name: str, content: str | bytes | Callable[[Path], Path]) -> Case:
    def build(folder: Path) -> list[str]:
        if callable(content):
            path = content(folder)
        else:
            path = folder / "params.json"
            if isinstance(content, bytes):
                path.write_bytes(content)
            else:
                path.write_text(content)
        return [
            "pattern",
            str(SCENES[0]),
            "--params",
            str(path),
            "--json",
            str(folder / OUT / "p.json"),
        ]

    return Case(group, name, build)


def params_cases() -> list[Case]:
    cases = []
    for path in PARAMS:
        data = json.loads(path.read_text())
        for group, name, text in params_mutants(data):
            cases.append(_params_case(group, f"{path.stem}: {name}", text))
    cases.append(_params_case("inputs", "params not UTF-8", b'{"genome": "\xff"}'))
    cases.append(_params_case("inputs", "params FIFO", lambda folder: _fifo(folder)))
    cases.append(_params_case("inputs", "params /dev/zero", lambda folder: Path("/dev/zero")))
    cases.append(_params_case("inputs", "params folder", lambda folder: folder))
    cases.append(_params_case("inputs", "params 17 MiB", _sparse("huge.json", 17 * 2**20)))
    cases.append(
        _params_case(
            "smaller things", "pattern --params BAD names it", lambda folder: folder / "BAD"
        )
    )
    return cases


# Logs --------------------------------------------------------------------------------------
def _log_case(
    group: str,
    name: str,
    damage: Callable[[bytes, Path], Path],
    command="metrics",
    expect: str = "refused",
) -> Case:
    def build(folder: Path) -> list[str]:
        source = folder / "source.mcap"
        path = damage(source.read_bytes(), folder)
        out = folder / OUT
        if command == "replay":
            return ["replay", str(path), "--snapshots", "0", "--snapshot-dir", str(out)]
        if command == "recover":
            return ["recover", str(path), str(out / "fixed.mcap")]
        return ["metrics", str(path), "--json", str(out / "m.json")]

    return Case(group, name, build, expect=expect, needs_log=True)


def _bytes(name: str, change: Callable[[bytes], bytes]) -> Callable[[bytes, Path], Path]:
    def damage(data: bytes, folder: Path) -> Path:
        path = folder / name
        path.write_bytes(change(data))
        return path

    return damage


def _rewrite(change_metadata=None, change_state=None) -> Callable[[bytes, Path], Path]:
    """The log rewritten with mcap's writer, its metadata or states changed."""

    def damage(data: bytes, folder: Path) -> Path:
        from mcap.reader import make_reader
        from mcap.writer import Writer

        path = folder / "rewritten.mcap"
        with open(folder / "source.mcap", "rb") as stream, open(path, "wb") as output:
            reader = make_reader(stream)
            writer = Writer(output)
            writer.start()
            schemas, channels = {}, {}
            summary = reader.get_summary()
            for schema in summary.schemas.values():
                schemas[schema.id] = writer.register_schema(
                    schema.name, schema.encoding, schema.data
                )
            for channel in summary.channels.values():
                channels[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding, schemas[channel.schema_id]
                )
            for record in reader.iter_metadata():
                metadata = dict(record.metadata)
                if change_metadata:
                    metadata = change_metadata(metadata)
                writer.add_metadata(record.name, metadata)
            for _schema, channel, message in reader.iter_messages():
                payload = message.data
                if change_state and channel.topic == "/swarm/state":
                    payload = json.dumps(change_state(json.loads(payload))).encode()
                writer.add_message(
                    channels[channel.id], message.log_time, payload, message.publish_time
                )
            writer.finish()
        return path

    return damage


def _without(key: str):
    return lambda metadata: {k: v for k, v in metadata.items() if k != key}


def _state(key: str, value: object):
    def change(state: dict) -> dict:
        state[key] = value
        return state

    return change


def log_cases() -> list[Case]:
    def corrupt_middle(data: bytes) -> bytes:
        middle = bytearray(data)
        for index in range(len(data) // 2, len(data) // 2 + 64):
            middle[index] ^= 0x5A
        return bytes(middle)

    cases = [
        _log_case("damaged logs", "bad magic", _bytes("magic.mcap", lambda d: b"X" * 8 + d[8:])),
        _log_case("damaged logs", "empty", _bytes("empty.mcap", lambda d: b"")),
        _log_case("damaged logs", "header only", _bytes("head.mcap", lambda d: d[:30])),
        _log_case(
            "damaged logs",
            "random bytes",
            _bytes("random.mcap", lambda d: random.Random(1).randbytes(4096)),
        ),
        _log_case("damaged logs", "a scene, not a log", lambda d, f: SCENES[0]),
        _log_case("damaged logs", "log is a FIFO", lambda d, f: _fifo(f)),
        _log_case("damaged logs", "log is /dev/zero", lambda d, f: Path("/dev/zero")),
        _log_case("damaged logs", "log is a folder", lambda d, f: f),
        _log_case("damaged logs", "missing scene_text", _rewrite(_without("scene_text"))),
        _log_case("damaged logs", "missing start_poses", _rewrite(_without("start_poses"))),
        _log_case(
            "damaged logs",
            "scene_text invalid",
            _rewrite(lambda m: {**m, "scene_text": "name = 1"}),
        ),
        _log_case(
            "damaged logs",
            "start_poses garbage",
            _rewrite(lambda m: {**m, "start_poses": "[[1, 2]"}),
        ),
        _log_case(
            "damaged logs",
            "positions wrong shape",
            _rewrite(change_state=_state("positions", [[1.0, 2.0, 3.0]])),
        ),
        _log_case(
            "damaged logs", "positions text", _rewrite(change_state=_state("positions", "x"))
        ),
        _log_case("damaged logs", "active missing", _rewrite(change_state=_state("active", None))),
        _log_case("damaged logs", "time text", _rewrite(change_state=_state("time", "soon"))),
        _log_case(
            "damaged logs", "steering_to short", _rewrite(change_state=_state("steering_to", []))
        ),
        _log_case(
            "damaged logs",
            "positions wrong shape (replay)",
            _rewrite(change_state=_state("positions", [[1.0]])),
            "replay",
        ),
        _log_case(
            "damaged logs",
            "bad magic (recover)",
            _bytes("magic.mcap", lambda d: b"X" * 8 + d[8:]),
            "recover",
        ),
        _log_case(
            "damaged logs",
            "corrupt chunk is skipped",
            _bytes("corrupt.mcap", corrupt_middle),
            expect="readable",
        ),
        _log_case(
            "interrupted runs",
            "truncated at 99 %",
            _bytes("cut99.mcap", lambda d: d[: len(d) * 99 // 100]),
            expect="readable",
        ),
        _log_case(
            "interrupted runs",
            "truncated at 60 %",
            _bytes("cut60.mcap", lambda d: d[: len(d) * 60 // 100]),
            expect="incomplete",
        ),
        _log_case(
            "interrupted runs",
            "truncated, recovered",
            _bytes("cut.mcap", lambda d: d[: len(d) * 70 // 100]),
            "recover",
            expect="recovered",
        ),
    ]
    return cases


# Outputs and arguments ---------------------------------------------------------------------
def output_cases() -> list[Case]:
    scene = str(SCENES[0])

    def case(name: str, argv: Callable[[Path], list[str]], group: str = "outputs") -> Case:
        return Case(group, name, argv)

    def under_file(folder: Path) -> Path:
        (folder / OUT).mkdir()
        (folder / OUT / "file").write_text("x")
        return folder / OUT / "file"

    def existing_folder(folder: Path) -> Path:
        (folder / OUT / "dir").mkdir(parents=True)
        return folder / OUT / "dir"

    return [
        case(
            "--metrics is a folder", lambda f: ["run", scene, "--metrics", str(existing_folder(f))]
        ),
        case("--log is a folder", lambda f: ["run", scene, "--log", str(existing_folder(f))]),
        case(
            "--log under a file", lambda f: ["run", scene, "--log", str(under_file(f) / "run.mcap")]
        ),
        case(
            "--metrics under a file",
            lambda f: ["run", scene, "--metrics", str(under_file(f) / "m.json")],
        ),
        case(
            "--snapshot-dir is a file",
            lambda f: ["run", scene, "--snapshots", "0", "--snapshot-dir", str(under_file(f))],
        ),
        case("--metrics /dev/full", lambda f: ["run", scene, "--metrics", "/dev/full"]),
        case(
            "--log X --metrics X",
            lambda f: ["run", scene, "--log", str(f / OUT / "x"), "--metrics", str(f / OUT / "x")],
            "smaller things",
        ),
        case("run my.toml --log my.toml", lambda f: _own_scene_as_log(f), "smaller things"),
        case("metrics L --json L", lambda f: ["metrics", _copy(f), "--json", _copy(f)]),
        case(
            "pattern --json is a folder",
            lambda f: ["pattern", scene, "--json", str(existing_folder(f))],
        ),
        case(
            "pattern --png under a file",
            lambda f: ["pattern", scene, "--png", str(under_file(f) / "p.png")],
        ),
        case("export -o is a folder", lambda f: ["export", scene, "-o", str(existing_folder(f))]),
        case("export -o is the scene", lambda f: ["export", _copy(f), "-o", _copy(f)]),
        case(
            "evolve --out is a folder",
            lambda f: ["evolve", "--generations", "1", "--out", str(existing_folder(f))],
        ),
        case(
            "evolve --out = --checkpoint",
            lambda f: ["evolve", "--out", str(f / OUT / "e"), "--checkpoint", str(f / OUT / "e")],
        ),
        case(
            "replay --video is a folder",
            lambda f: ["replay", scene, "--video", str(existing_folder(f))],
        ),
    ]


def _copy(folder: Path) -> str:
    """A copy of a shipped scene in the case's folder: no case may write to the repository."""
    path = folder / "copy.toml"
    if not path.exists():
        path.write_text(SCENES[0].read_text())
    return str(path)


def _own_scene_as_log(folder: Path) -> list[str]:
    (folder / OUT).mkdir(exist_ok=True)
    scene = folder / "my.toml"
    scene.write_text(SCENES[0].read_text())
    return ["run", str(scene), "--log", str(scene)]


def argument_cases() -> list[Case]:
    scene = str(SCENES[0])

    def case(name: str, argv: list[str], group: str = "arguments") -> Case:
        return Case(
            group, name, lambda folder: [item.replace("{out}", str(folder / OUT)) for item in argv]
        )

    return [
        case(
            "replay --snapshots 5,100,inf",
            ["replay", "x.mcap", "--snapshots", "5,100,inf", "--snapshot-dir", "{out}"],
        ),
        case(
            "run --snapshots nan", ["run", scene, "--snapshots", "nan", "--snapshot-dir", "{out}"]
        ),
        case("run --snapshots -1", ["run", scene, "--snapshots", "-1"]),
        case(
            "run --snapshots past the end",
            ["run", scene, "--snapshots", "1000", "--snapshot-dir", "{out}"],
        ),
        case("pattern --time nan", ["pattern", scene, "--time", "nan", "--json", "{out}/p.json"]),
        case("pattern --time inf", ["pattern", scene, "--time", "inf", "--json", "{out}/p.json"]),
        case("evolve --seed -1", ["evolve", "--seed", "-1", "--out", "{out}/e.json"]),
        case("evolve --seed 2^64", ["evolve", "--seed", str(2**64), "--out", "{out}/e.json"]),
        case("evolve --popsize 0", ["evolve", "--popsize", "0", "--out", "{out}/e.json"]),
        case(
            "evolve --parents > popsize",
            ["evolve", "--popsize", "4", "--parents", "8", "--out", "{out}/e.json"],
        ),
        case("evolve --generations x", ["evolve", "--generations", "x"]),
        case(
            "--snapshot-size 8192x8192",
            [
                "run",
                scene,
                "--snapshots",
                "0",
                "--snapshot-size",
                "8192x8192",
                "--snapshot-dir",
                "{out}",
            ],
        ),
        case("--snapshot-size 0x0", ["run", scene, "--snapshot-size", "0x0"]),
        case("--snapshot-size abc", ["replay", "x.mcap", "--snapshot-size", "abc"]),
        case("run --set deep nesting", ["run", scene, "--set", "swarm.count=" + "[" * 5000]),
        case("run --set unknown field", ["run", scene, "--set", "swarm.colour=1"]),
        case("unknown command", ["fly"]),
        case("unknown flag", ["run", scene, "--fast"]),
        case("run without scene", ["run"]),
        case("recover without output", ["recover", "x.mcap"]),
        case("evolve --resume without checkpoint", ["evolve", "--resume", "--out", "{out}/e.json"]),
    ]


def unsafe_cases() -> list[Case]:
    import pickle

    class Boom:
        def __reduce__(self):
            return (os.system, ("touch /tmp/ehgrn-fuzz-pwned",))

    def checkpoint(content: bytes | str) -> Callable[[Path], list[str]]:
        def build(folder: Path) -> list[str]:
            path = folder / "run.checkpoint"
            path.write_bytes(content if isinstance(content, bytes) else content.encode())
            return [
                "evolve",
                "--resume",
                "--generations",
                "2",
                "--popsize",
                "4",
                "--parents",
                "2",
                "--workers",
                "1",
                "--checkpoint",
                str(path),
                "--out",
                str(folder / OUT / "e.json"),
            ]

        return build

    good = {"format": "ehgrn.evolution.checkpoint", "format_version": 1}
    return [
        Case("unsafe loading", "crafted pickle checkpoint", checkpoint(pickle.dumps(Boom()))),
        Case("unsafe loading", "truncated pickle", checkpoint(pickle.dumps({"a": 1})[:5])),
        Case("unsafe loading", "empty checkpoint", checkpoint(b"")),
        Case("unsafe loading", "JSON not a checkpoint", checkpoint("[1, 2]")),
        Case(
            "unsafe loading",
            "checkpoint version true",
            checkpoint(json.dumps({**good, "format_version": True})),
        ),
        Case("unsafe loading", "checkpoint missing options", checkpoint(json.dumps(good))),
        Case("unsafe loading", "checkpoint deep nesting", checkpoint("[" * 100_000)),
        Case("unsafe loading", "checkpoint not UTF-8", checkpoint(b"\xff\xfe{}")),
    ]


def all_cases(sample: int | None = None, seed: int = 0) -> list[Case]:
    """Every case; ``sample``: a fixed seeded sample of the scene mutants only."""
    return [
        *all_scene_cases(sample, seed),
        *special_scene_cases(),
        *params_cases(),
        *log_cases(),
        *output_cases(),
        *argument_cases(),
        *unsafe_cases(),
    ]


# Running a case ----------------------------------------------------------------------------
class Hang(BaseException):
    """A case ran past its time limit (raised by SIGALRM; not caught by the CLI)."""


def _alarm(signum, frame) -> None:
    raise Hang


def make_source_log(path: Path) -> Path:
    """A finished log of a short run in many small chunks (so prefixes hold whole chunks)."""
    import ehgrn.observers.mcap_log as mcap_log
    from ehgrn.cli import main

    scene = path.parent / "fuzz_scene.toml"
    scene.write_text(
        'name = "fuzz"\nduration = 3.0\n[swarm]\ncount = 4\n'
        "spawn = { center = [0.0, -5.0], radius = 1.0 }\n[[targets]]\nposition = [0.0, 0.0]\n"
    )
    chunk = mcap_log.CHUNK_SIZE
    mcap_log.CHUNK_SIZE = 4096
    try:
        code = main(["run", str(scene), "--log", str(path)])
    finally:
        mcap_log.CHUNK_SIZE = chunk
    if code != 0:
        raise RuntimeError("the fuzz source log could not be made")
    return path


def _listing(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*")) if folder.exists() else []


def run_case(case: Case, folder: Path, source_log: Path | None, limit: int = 30) -> str | None:
    """Run one case in-process; ``None`` if it met its expectation, else what went wrong."""
    import contextlib
    import io
    import shutil
    import signal

    from ehgrn.cli import main

    folder.mkdir(parents=True, exist_ok=True)
    if case.needs_log:
        shutil.copy(source_log, folder / "source.mcap")
    argv = case.build(folder)
    before = _listing(folder / OUT)
    stdout, stderr = io.StringIO(), io.StringIO()
    previous = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(limit)
    try:
        with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
            code = main(argv)
    except Hang:
        return f"no answer within {limit} s"
    except SystemExit as exit_:
        code = exit_.code
    except BaseException as error:  # noqa: BLE001 - a traceback is what the fuzzer looks for
        return f"raised {type(error).__name__}: {str(error)[:120]}"
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, previous)
    lines = [line for line in stderr.getvalue().splitlines() if line.strip()]
    if case.expect == "refused":
        if code != 2:
            return f"exit {code}, not 2 ({lines[-1][:120] if lines else 'no message'})"
        if len(lines) != 1:
            return f"{len(lines)} stderr lines, not 1"
        after = _listing(folder / OUT)
        if after != before:
            return f"left {sorted(set(after) - set(before))}"
        return None
    if code != 0:
        return f"exit {code}, not 0 ({lines[-1][:120] if lines else 'no message'})"
    if len(lines) > 1:
        return f"{len(lines)} stderr lines"
    if case.expect == "incomplete":
        metrics = json.loads(stdout.getvalue())
        if metrics.get("complete") is not False or not metrics["duration"] < 3.0:
            return f"complete={metrics.get('complete')} duration={metrics['duration']}"
    if case.expect == "recovered":
        from mcap.reader import make_reader

        fixed = folder / OUT / "fixed.mcap"
        with open(fixed, "rb") as stream:
            if make_reader(stream).get_summary() is None:
                return "the recovered log has no summary"
        with contextlib.redirect_stdout(io.StringIO()) as text:
            if main(["metrics", str(fixed)]) != 0:
                return "the recovered log is not readable"
        if json.loads(text.getvalue())["complete"] is not False:
            return "the recovered log claims to be complete"
    return None
