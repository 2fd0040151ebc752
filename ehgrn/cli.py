"""``ehgrn`` command line: parses arguments and calls the library (contract section 2)."""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys
from collections.abc import Sequence

from ehgrn import __version__
from ehgrn.errors import InputError, SimulationError
from ehgrn.interrupts import as_interrupt

SNAPSHOT_SIZE = (960, 720)  # = ehgrn.observers.overlay.SNAPSHOT_SIZE (kept light to import)
#: Largest snapshot side (pixels): OSMesa renders 4096 x 4096 in about 10 s a frame.
MAX_SNAPSHOT_SIDE = 4096


def _times(text: str) -> list[float]:
    try:
        times = [float(item) for item in text.split(",") if item.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be comma-separated seconds, got {text!r}") from None
    if not times or any(t < 0 or not math.isfinite(t) for t in times):
        raise argparse.ArgumentTypeError(f"must be finite non-negative seconds, got {text!r}")
    return times


def _finite(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return value


def _size(text: str) -> tuple[int, int]:
    try:
        width, height = (int(part) for part in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be WIDTHxHEIGHT, got {text!r}") from None
    side = MAX_SNAPSHOT_SIDE
    if not (16 <= width <= side and 16 <= height <= side):
        raise argparse.ArgumentTypeError(f"must be 16-{side} pixels each way, got {text!r}")
    return width, height


class _Parser(argparse.ArgumentParser):
    """Argument errors as one line (contract: one line, exit 2), not usage plus error."""

    def error(self, message: str) -> None:
        print(f"ehgrn: command line: {self.prog}: {' '.join(message.split())}", file=sys.stderr)
        raise SystemExit(2)


def _pattern(arguments: argparse.Namespace) -> int:
    from ehgrn.jobs import pattern_job

    result = pattern_job(
        arguments.scene, arguments.time, arguments.params, arguments.json, arguments.png
    )
    summary = {
        "patterns": len(result.patterns),
        "closed": [pattern.closed for pattern in result.patterns],
        "candidate_points": len(result.candidate_points),
        "fitness": round(result.fitness, 4),
        "elapsed_ms": round(result.elapsed_ms, 2),
    }
    print(json.dumps(summary))
    return 0


def _run(arguments: argparse.Namespace) -> int:
    from ehgrn.jobs import run_job
    from ehgrn.overrides import parse_assignment

    metrics = run_job(
        arguments.scene,
        arguments.metrics,
        arguments.log,
        arguments.snapshots,
        arguments.snapshot_dir,
        snapshot_size=arguments.snapshot_size,
        progress=sys.stderr.isatty(),
        overrides=dict(parse_assignment(item) for item in arguments.set),
        live=arguments.live,
        pace=arguments.pace,
    )
    keys = (
        "entrapment_ratio",
        "max_gap_deg",
        "pattern_count",
        "robot_collisions",
        "max_speed",
        "real_time_factor",
    )
    print(json.dumps({key: metrics.get(key) for key in keys}))
    return 0


def _replay(arguments: argparse.Namespace) -> int:
    from ehgrn.jobs import replay_job

    written = replay_job(
        arguments.log,
        arguments.snapshots or [],
        arguments.snapshot_dir,
        arguments.video,
        arguments.snapshot_size,
    )
    for path in written:
        print(path)
    return 0


def _metrics(arguments: argparse.Namespace) -> int:
    from ehgrn.jobs import metrics_job

    print(json.dumps(metrics_job(arguments.log, arguments.json), indent=2))
    return 0


def _recover(arguments: argparse.Namespace) -> int:
    from ehgrn.jobs import recover_job

    print(json.dumps(recover_job(arguments.log, arguments.output)))
    return 0


def _export(arguments: argparse.Namespace) -> int:
    from ehgrn.jobs import export_job

    export_job(arguments.scene, arguments.output)
    return 0


def _evolve(arguments: argparse.Namespace) -> int:
    from ehgrn.jobs import evolve_job

    record = evolve_job(
        arguments.generations,
        arguments.popsize,
        arguments.parents,
        arguments.seed,
        arguments.out,
        arguments.checkpoint,
        arguments.resume,
        arguments.workers,
        progress=sys.stderr.isatty(),
        command="ehgrn " + " ".join(sys.argv[1:]),
    )
    print(
        json.dumps(
            {
                "fitness": record["fitness"],
                "generations": record["generations_run"],
                "elapsed_s": round(record["elapsed_s"], 2),
                "out": arguments.out,
            }
        )
    )
    return 0


def _family(arguments: argparse.Namespace) -> int:
    from ehgrn.family import FamilySettings
    from ehgrn.jobs import family_job

    settings = FamilySettings(
        **{name: getattr(arguments, name) for name in FamilySettings.__dataclass_fields__}
    )
    written = family_job(arguments.out_dir, arguments.count, arguments.seed, settings)
    print(json.dumps({"scenes": len(written), "out_dir": str(arguments.out_dir)}))
    return 0


def _add_family(commands) -> None:
    from dataclasses import fields

    from ehgrn.family import FamilySettings

    family = commands.add_parser("family", help="write random scenes of the paper's kind")
    family.add_argument("out_dir", help="folder to write the scenes into")
    family.add_argument("--count", type=int, default=100, help="scenes (default 100)")
    family.add_argument("--seed", type=int, default=0, help="generator seed (default 0)")
    for f in fields(FamilySettings):
        family.add_argument(
            "--" + f.name.replace("_", "-"),
            dest=f.name,
            type=type(f.default),
            default=f.default,
            help=f"{f.metadata['description']} (default {f.default})",
        )
    family.set_defaults(handler=_family)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="ehgrn", description="EH-GRN swarm entrapment on MuJoCo physics.")
    parser.add_argument("--version", action="version", version=f"ehgrn {__version__}")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    pattern = commands.add_parser(
        "pattern", help="run the upper layer alone on a scene's targets and obstacles"
    )
    pattern.add_argument("scene", help="scene file (TOML)")
    pattern.add_argument("--time", type=_finite, default=0.0, help="scene time in s (default 0)")
    pattern.add_argument(
        "--params", help="'default', 'paper' or a parameter JSON file (default: the scene's)"
    )
    pattern.add_argument("--json", help="write the patterns as JSON here")
    pattern.add_argument("--png", help="draw the three panels of the paper's Fig. 2 here")
    pattern.set_defaults(handler=_pattern)

    run = commands.add_parser("run", help="simulate a scene headless")
    run.add_argument("scene", help="scene file (TOML)")
    run.add_argument("--metrics", help="write the metrics JSON here")
    run.add_argument("--log", help="write the MCAP log here (opens in Foxglove)")
    run.add_argument("--snapshots", type=_times, help="sim times (s) of PNG snapshots, e.g. 0,6,12")
    run.add_argument("--snapshot-dir", default=".", help="folder of the snapshots (default .)")
    run.add_argument(
        "--snapshot-size",
        type=_size,
        default=SNAPSHOT_SIZE,
        metavar="WxH",
        help="snapshot resolution in pixels (default {}x{})".format(*SNAPSHOT_SIZE),
    )
    run.add_argument(
        "--live",
        nargs="?",
        const="127.0.0.1:8765",
        metavar="HOST:PORT",
        help="serve the run to Foxglove while it simulates (default 127.0.0.1:8765)",
    )
    run.add_argument(
        "--pace",
        type=float,
        help="hold the run at this multiple of real time (default 1 with --live, else unpaced)",
    )
    run.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="override a dotted scene field, e.g. swarm.count=40 (TOML value; repeatable)",
    )
    run.set_defaults(handler=_run)

    replay = commands.add_parser("replay", help="render snapshots from a log without simulating")
    replay.add_argument("log", help="MCAP log of a run")
    replay.add_argument("--snapshots", type=_times, help="sim times (s) of PNG snapshots")
    replay.add_argument("--snapshot-dir", default=".", help="folder of the snapshots (default .)")
    replay.add_argument(
        "--snapshot-size",
        type=_size,
        default=SNAPSHOT_SIZE,
        metavar="WxH",
        help="snapshot and video resolution in pixels (default {}x{})".format(*SNAPSHOT_SIZE),
    )
    replay.add_argument(
        "--video", help="also write every logged state as an MP4 here (needs the 'video' extra)"
    )
    replay.set_defaults(handler=_replay)

    metrics = commands.add_parser("metrics", help="recompute a run's metrics from its log")
    metrics.add_argument("log", help="MCAP log of a run")
    metrics.add_argument("--json", help="write the metrics JSON here")
    metrics.set_defaults(handler=_metrics)

    evolve = commands.add_parser("evolve", help="evolve the upper-layer parameters with CMA-ES")
    evolve.add_argument("--generations", type=int, default=50, help="default 50 (the paper's)")
    evolve.add_argument("--popsize", type=int, default=200, help="offspring, default 200")
    evolve.add_argument("--parents", type=int, default=100, help="parents, default 100")
    evolve.add_argument("--seed", type=int, default=0, help="default 0")
    evolve.add_argument("--out", default="evolved.json", help="result file (default evolved.json)")
    evolve.add_argument("--checkpoint", help="checkpoint file (default OUT.checkpoint)")
    evolve.add_argument("--resume", action="store_true", help="continue from the checkpoint")
    evolve.add_argument("--workers", type=int, default=2, help="processes (default 2)")
    evolve.set_defaults(handler=_evolve)

    recover = commands.add_parser(
        "recover", help="rewrite an unfinished or damaged log as a finished, indexed one"
    )
    recover.add_argument("log", help="MCAP log to read (as far as it is readable)")
    recover.add_argument("output", help="finished MCAP log to write")
    recover.set_defaults(handler=_recover)

    export = commands.add_parser("export", help="write a scene's assembled MuJoCo model as MJCF")
    export.add_argument("scene", help="scene file (TOML)")
    export.add_argument("-o", "--output", required=True, help="MJCF file to write")
    export.set_defaults(handler=_export)

    _add_family(commands)
    _add_sweep_commands(commands)
    return parser


# Sweeps (contract sections 6 and 9) ------------------------------------------------------
def _sweep(arguments: argparse.Namespace) -> int:
    from ehgrn.jobs import sweep_job

    summary = sweep_job(
        arguments.sweep,
        arguments.out,
        arguments.workers,
        arguments.ray,
        arguments.resume,
        arguments.run_timeout,
        arguments.logs,
        progress=sys.stderr.isatty(),
    )
    keys = ("runs", "succeeded", "failed", "success_rate")
    print(json.dumps({key: summary[key] for key in keys}))
    return 0


def _sweep_report(arguments: argparse.Namespace) -> int:
    from ehgrn.jobs import sweep_report_job

    plot = arguments.plot
    if plot == "":
        plot = f"{arguments.directory}/report.png"
    print(sweep_report_job(arguments.directory, arguments.by, plot))
    return 0


def _add_sweep_commands(commands) -> None:
    sweep = commands.add_parser("sweep", help="run every scene x grid x seed combination")
    sweep.add_argument("sweep", help="sweep file (TOML)")
    sweep.add_argument("--out", required=True, help="results folder")
    sweep.add_argument("--workers", type=int, help="local processes (default: the CPU count)")
    sweep.add_argument(
        "--ray",
        nargs="?",
        const="",
        metavar="ADDRESS",
        help="run on Ray: no address starts a local instance, ADDRESS joins a cluster",
    )
    sweep.add_argument("--resume", action="store_true", help="run only the rows still missing")
    sweep.add_argument(
        "--run-timeout", type=float, metavar="S", help="a run longer than S s becomes an error row"
    )
    sweep.add_argument(
        "--logs", action="store_true", help="keep each run's log as DIR/logs/RUN.mcap"
    )
    sweep.set_defaults(handler=_sweep)

    report = commands.add_parser("sweep-report", help="a sweep's results table, grouped")
    report.add_argument("directory", help="the sweep's --out folder")
    report.add_argument(
        "--by", help="group by this column (a grid field, scene or seed; several: a,b)"
    )
    report.add_argument(
        "--plot",
        nargs="?",
        const="",
        metavar="FILE",
        help="also draw success rate and metrics against --by (default FILE: DIR/report.png)",
    )
    report.set_defaults(handler=_sweep_report)


#: the signals that end a command
_ENDING = (signal.SIGINT, signal.SIGTERM)


def main(argv: Sequence[str] | None = None) -> int:
    """Run one command. SIGTERM is Ctrl-C from the first instant (exit 130); both wait
    while numba compiles (``interrupts``)."""
    with as_interrupt(*_ENDING):
        return _exit_status(argv)


def _exit_status(argv: Sequence[str] | None) -> int:
    """The command's exit status, its errors as one line each."""
    try:
        arguments = build_parser().parse_args(argv)
        return arguments.handler(arguments)
    except InputError as error:
        print(f"ehgrn: {error}", file=sys.stderr)
        return 2
    except SimulationError as error:
        print(f"ehgrn: {' '.join(str(error).split())}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("ehgrn: interrupted", file=sys.stderr)
        return 130
    except OSError as error:
        from ehgrn.outputs import disk_full

        where = error.filename or "output"
        problem = "disk full" if disk_full(error) else error.strerror or str(error)
        print(f"ehgrn: {where}: {problem}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
