"""Mutmut's results as the table of docs/testing.md, and its survivors by function and kind.

Run from the repository root after ``mutmut run`` (it reads ``mutants/``):

    PYTHONPATH=$PWD .venv/bin/python tools/mutmut_table.py            # the score table
    PYTHONPATH=$PWD .venv/bin/python tools/mutmut_table.py --survivors ehgrn/lower/claims.py

"score" is mutmut's (killed + timeout over the mutants run); the last column also leaves
out of "run" the survivors of the four mechanical kinds that cannot change a result:
a dtype argument, ``zip``'s ``strict``, ``reshape(-2, ...)``, and a comparison swapped for
its strict or non-strict twin (docs/testing.md names those at an integer bound).
"""

from __future__ import annotations

import argparse
import re
from collections import Counter

from mutmut.mutation.data import SourceFileMutationData
from mutmut.mutation.diff_apply import get_diff_for_mutant
from mutmut.stats import status_by_exit_code
from mutmut.utils.file_utils import walk_mutatable_files

TWINS = {"<": "<=", "<=": "<", ">": ">=", ">=": ">"}


def changed_lines(name: str, path) -> tuple[list[str], list[str]]:
    """The removed and added lines of a mutant's diff, stripped."""
    diff = get_diff_for_mutant(name, path=path).split("\n")[2:]
    removed = [line[1:].strip() for line in diff if line.startswith("-")]
    added = [line[1:].strip() for line in diff if line.startswith("+")]
    return removed, added


def kind(removed: list[str], added: list[str]) -> str | None:
    """The mechanical kind of a mutant, or None."""
    before, after = " ".join(removed), " ".join(added)
    if re.search(r"dtype=None|astype\(None", after) or (
        "dtype=" in before and "dtype=" not in after
    ):
        return "dtype"
    if "strict=True" in before and "strict=True" not in after:
        return "strict"
    if "reshape(-2" in after:
        return "reshape"
    for match in re.finditer(r"(?<= )(<=|>=|<|>)(?= )", before):
        twin = before[: match.start()] + TWINS[match.group()] + before[match.end() :]
        if twin == after:
            return "twin"
    return None


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--survivors", nargs="*", help="print these files' survivors")
    args = parser.parse_args()
    rows, totals = [], Counter()
    for path in sorted(walk_mutatable_files()):
        data = SourceFileMutationData(path=path)
        data.load()
        if not data.exit_code_by_key:
            continue
        counts = Counter(status_by_exit_code[code] for code in data.exit_code_by_key.values())
        mechanical = 0
        for name, code in data.exit_code_by_key.items():
            if status_by_exit_code[code] != "survived":
                continue
            removed, added = changed_lines(name, path)
            found = kind(removed, added)
            mechanical += found is not None
            if args.survivors is not None and str(path) in args.survivors:
                print(f"{name}  [{found or '-'}]")
                for line in removed:
                    print(f"    - {line[:150]}")
                for line in added:
                    print(f"    + {line[:150]}")
        total = sum(counts.values())
        counts.update(mutants=total, mechanical=mechanical)
        rows.append((str(path), counts))
        totals.update(counts)
    if args.survivors is not None:
        return
    print(
        "| module | mutants | run | killed | survived | no test | timeout | left | score "
        "| score without mechanical equivalents |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for path, c in [*rows, ("**all of the above**", totals)]:
        left = c["not checked"]
        run = c["mutants"] - left
        detected = c["killed"] + c["timeout"]
        score = 100 * detected / run if run else float("nan")
        strict = 100 * detected / (run - c["mechanical"]) if run > c["mechanical"] else score
        name = path if path.startswith("**") else f"`{path}`"
        print(
            f"| {name} | {c['mutants']} | {run} | {c['killed']} | {c['survived']} "
            f"| {c['no tests']} | {c['timeout']} | {left} | {score:.1f} % | {strict:.1f} % |"
        )


if __name__ == "__main__":
    main()
