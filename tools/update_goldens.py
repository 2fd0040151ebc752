"""Rewrite tests/golden/metrics.json from fresh runs of every shipped scene.

    python tools/update_goldens.py

A golden value changes only in a commit whose message says why.
"""

from __future__ import annotations

import json
from pathlib import Path

from ehgrn.jobs import run_job
from ehgrn.regression import golden_view

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    goldens = {}
    for scene in sorted((ROOT / "scenes").glob("*.toml")):
        goldens[scene.stem] = golden_view(run_job(scene))
        print(scene.stem, goldens[scene.stem], flush=True)
    path = ROOT / "tests" / "golden" / "metrics.json"
    path.write_text(json.dumps(goldens, indent=2, sort_keys=True) + "\n")


if __name__ == "__main__":
    main()
