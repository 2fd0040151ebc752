"""Evidence for the `paper` preset's open choices: which gate logics c, sigmoid slopes k and
protein widths sigma turn the published theta into an entrapping band around one target.

    python tools/preset_band.py

For every combination it prints the candidate band's inner and outer distance (m) from a
lone target; only combinations whose band lies within 1.5-5.5 m are listed, with the
chosen one marked.
"""

from __future__ import annotations

import itertools

import numpy as np

from ehgrn.upper.genome import Genome, preset
from ehgrn.upper.options import UpperLayerOptions
from ehgrn.upper.pattern import morphogen_field

CHOSEN = ((1, 1, 1, 0), 6.0, 1.4, 0.9)
NAMES = {0: "AND", 1: "OR"}


def band(logic, slope: float, sigma: float, fraction: float) -> tuple[float, float, int] | None:
    paper = preset("paper")
    genome = Genome(paper.theta, paper.regulation, np.array(logic))
    options = UpperLayerOptions(slope=slope, protein_sigma=sigma, candidate_fraction=fraction)
    grid, morphogen = morphogen_field(np.zeros((1, 2)), np.zeros((0, 2)), genome, options)
    if np.ptp(morphogen) < 1e-9:
        return None
    cells = grid.cell_centres()[morphogen >= fraction * morphogen.max()]
    distances = np.hypot(cells[:, 0], cells[:, 1])
    return float(distances.min()), float(distances.max()), len(cells)


def main() -> None:
    print("| c1..c4 | k | sigma (m) | fraction | band from (m) | band to (m) | cells | |")
    print("|---|---|---|---|---|---|---|---|")
    for logic in itertools.product((0, 1), repeat=4):
        for slope, sigma, fraction in itertools.product(
            (4.0, 6.0, 10.0), (1.0, 1.4, 2.0), (0.85, 0.9, 0.95)
        ):
            found = band(logic, slope, sigma, fraction)
            chosen = (logic, slope, sigma, fraction) == CHOSEN
            if found is None or not (chosen or (found[0] > 1.5 and found[1] < 5.5)):
                continue
            names = ",".join(NAMES[v] for v in logic)
            print(
                f"| {names} | {slope:g} | {sigma:g} | {fraction:g} | {found[0]:.2f} | "
                f"{found[1]:.2f} | {found[2]} | {'chosen' if chosen else ''} |"
            )


if __name__ == "__main__":
    main()
