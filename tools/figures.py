"""Snapshot sheets of the Fig. 4 and Fig. 6 scenes for the README (needs the `plot` extra).

    python tools/figures.py [--out docs/figures]

Each scene runs headless with six snapshots; the six PNGs are laid out 2 x 3 like the
paper's figures and saved as one image.
"""

from __future__ import annotations

import argparse
import tempfile
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.image  # noqa: E402
import matplotlib.pyplot as pyplot  # noqa: E402

from ehgrn.jobs import run_job  # noqa: E402
from ehgrn.observers.render import snapshot_name  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SHEETS = {
    "fig4": ("fig4_two_targets_moving_obstacle.toml", [0.0, 10.0, 20.0, 30.0, 40.0, 60.0]),
    "fig6": ("fig6_pattern_split.toml", [0.0, 6.0, 12.0, 18.0, 27.0, 36.0]),
}


def sheet(scene: Path, times: list[float], out: Path) -> None:
    with tempfile.TemporaryDirectory() as folder:
        run_job(scene, snapshot_times=times, snapshot_dir=folder)
        figure, axes = pyplot.subplots(2, 3, figsize=(15, 8.2), constrained_layout=True)
        for axis, (letter, time) in zip(
            axes.ravel(), zip("abcdef", times, strict=True), strict=True
        ):
            axis.imshow(matplotlib.image.imread(Path(folder) / snapshot_name(time)))
            axis.set_title(f"({letter}) T = {time:g} s")
            axis.axis("off")
        figure.savefig(out, dpi=80)
        pyplot.close(figure)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(ROOT / "docs" / "figures"))
    arguments = parser.parse_args()
    out = Path(arguments.out)
    out.mkdir(parents=True, exist_ok=True)
    for name, (scene, times) in SHEETS.items():
        sheet(ROOT / "scenes" / scene, times, out / f"{name}.png")
        print(out / f"{name}.png")


if __name__ == "__main__":
    main()
