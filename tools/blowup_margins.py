"""Largest robot-robot penetration and speed/cap ratio over whole runs: the margins of the
blow-up check (docs/model.md, "Hardening limits"). Usage: python tools/blowup_margins.py SCENE..."""

import sys

from ehgrn.scene import load_scene
from ehgrn.sim.simulation import Simulation


def margins(path: str) -> tuple[float, float]:
    """(deepest robot-robot penetration in m, largest speed / cap) at every control step."""
    simulation = Simulation(load_scene(path))
    worst = {"depth": 0.0, "ratio": 0.0}
    check = simulation._check_physics

    def measure() -> None:
        contacts = simulation.data.contact[: simulation.data.ncon]
        robots = (simulation._shell_to_robot[contacts.geom1] >= 0) & (
            simulation._shell_to_robot[contacts.geom2] >= 0
        )
        worst["depth"] = max(worst["depth"], float(-contacts.dist[robots].min(initial=0.0)))
        speed = float(simulation.planar_speeds().max())
        worst["ratio"] = max(worst["ratio"], speed / simulation.scene.max_speed)
        check()

    simulation._check_physics = measure
    simulation.run()
    return worst["depth"], worst["ratio"]


if __name__ == "__main__":
    for scene in sys.argv[1:]:
        depth, ratio = margins(scene)
        print(
            f"{scene}: deepest robot-robot penetration {1000 * depth:.3f} mm, "
            f"largest speed / cap {ratio:.3f}"
        )
