"""Count the fuzz cases (tests/fuzz_cases.py) that meet the contract, per group of issue 13.

Each case runs in a forked child with a time and memory limit, so that a case that hangs or
eats memory on an old checkout is counted, not fatal. The ``ehgrn`` under test is the one
on ``PYTHONPATH``; to count an older checkout:

    git -C /work/main worktree add --detach /tmp/before main
    PYTHONPATH=/tmp/before python tools/fuzz_report.py --json before.json
    PYTHONPATH=$PWD python tools/fuzz_report.py --json after.json
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import signal
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path


def _load_cases():
    """tests/fuzz_cases.py of this checkout, while ``ehgrn`` comes from PYTHONPATH."""
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "tests" / "fuzz_cases.py"
    spec = importlib.util.spec_from_file_location("fuzz_cases", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules["fuzz_cases"] = module
    spec.loader.exec_module(module)
    return module


_CASES = _load_cases()
GROUPS, all_cases, make_source_log, run_case = (
    _CASES.GROUPS,
    _CASES.all_cases,
    _CASES.make_source_log,
    _CASES.run_case,
)

MEMORY_LIMIT = 4 << 30  # bytes per case


def _in_child(case, folder: Path, source: Path, limit: int) -> str | None:
    reader, writer = os.pipe()
    child = os.fork()
    if child == 0:
        os.close(reader)
        resource.setrlimit(resource.RLIMIT_AS, (MEMORY_LIMIT, MEMORY_LIMIT))
        try:
            outcome = run_case(case, folder, source, limit)
        except BaseException as error:  # noqa: BLE001 - reported, never raised
            outcome = f"runner failed: {type(error).__name__}"
        os.write(writer, json.dumps({"outcome": outcome}).encode())
        os._exit(0)
    os.close(writer)
    deadline = time.monotonic() + limit + 15
    while time.monotonic() < deadline:
        done, status = os.waitpid(child, os.WNOHANG)
        if done:
            break
        time.sleep(0.02)
    else:
        os.kill(child, signal.SIGKILL)
        os.waitpid(child, 0)
        os.close(reader)
        return f"hung past {limit} s (killed)"
    data = os.read(reader, 1 << 20)
    os.close(reader)
    if not data:
        return f"the child died (status {status})"
    return json.loads(data)["outcome"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--limit", type=int, default=10, help="seconds per case (default 10)")
    parser.add_argument("--sample", type=int, help="only this many scene mutants (seeded)")
    parser.add_argument("--json", help="write every case's outcome here")
    parser.add_argument("--groups", help="only these groups (comma-separated)")
    arguments = parser.parse_args()
    import ehgrn

    print(f"testing {Path(ehgrn.__file__).parent}", flush=True)
    cases = all_cases(sample=arguments.sample, seed=13)
    if arguments.groups:
        cases = [case for case in cases if case.group in arguments.groups.split(",")]
    with tempfile.TemporaryDirectory(prefix="ehgrn-fuzz-") as scratch:
        source = make_source_log(Path(scratch) / "source.mcap")
        results = []
        for index, case in enumerate(cases):
            outcome = _in_child(case, Path(scratch) / f"case{index}", source, arguments.limit)
            results.append({"group": case.group, "name": case.name, "failure": outcome})
    total, failed = Counter(), Counter()
    for result in results:
        total[result["group"]] += 1
        failed[result["group"]] += result["failure"] is not None
    print(f"{'group':<18} {'cases':>6} {'failing':>8}")
    for group in GROUPS:
        print(f"{group:<18} {total[group]:>6} {failed[group]:>8}")
    print(f"{'all':<18} {sum(total.values()):>6} {sum(failed.values()):>8}")
    if arguments.json:
        Path(arguments.json).write_text(json.dumps(results, indent=1) + "\n")


if __name__ == "__main__":
    main()
