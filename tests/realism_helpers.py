"""Drive a SwarmController without MuJoCo: ideal or noisy sensors and a real radio."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ehgrn.lower.controller import ControllerSettings, Sensing, SwarmController
from ehgrn.scene import Noise
from ehgrn.sim.radio import Radio
from ehgrn.sim.sensors import Sensors

#: The paper's robots (0.8 m/s cap, r_n = 0.4 m, 20 Hz) on e-puck wheels, for controller benches.
SETTINGS = ControllerSettings(
    max_speed=0.8,
    neighbourhood_radius=0.4,
    control_period=0.05,
    axle_length=0.053,
    wheel_radius=0.0205,
)


class Bench:
    """Static robots at ``positions`` (N, 2) around ``targets`` (T, 2)."""

    def __init__(
        self,
        controller: SwarmController,
        positions: np.ndarray,
        targets: np.ndarray,
        comm_range: float = 5.0,
        sensing_range: float = 4.0,
        radio: Radio | None = None,
        noise: Noise | None = None,
    ) -> None:
        self.controller, self.positions, self.targets = controller, positions, targets
        self.headings = np.zeros(len(positions))
        self.active = np.ones(len(positions), dtype=bool)
        self.radio = radio or Radio(comm_range, 0.0, 0, np.random.default_rng(0))
        self.sensors = Sensors(noise or Noise(), sensing_range, 0.4, np.random.default_rng(1))
        self.round = 0
        self.sensings: list[Sensing] = []

    def sense(self) -> Sensing:
        estimate = self.sensors.own_pose(self.positions, self.headings)
        tree = cKDTree(self.positions)
        reach = np.full(len(self.targets), self.sensors.sensing_range)
        sensing = Sensing(
            time=self.round * self.controller.settings.control_period,
            positions=estimate.positions,
            headings=estimate.headings,
            active=self.active.copy(),
            targets=self.sensors.detect(
                tree, self.positions, self.headings, estimate, self.targets, reach, self.active
            ),
            obstacles=self.sensors.detect(
                tree,
                self.positions,
                self.headings,
                estimate,
                np.zeros((0, 2)),
                reach[:0],
                self.active,
            ),
            obstacle_radii=np.zeros(0),
            neighbours=self.sensors.neighbours(
                tree, self.positions, self.headings, estimate, self.active
            ),
            inbox=self.radio.receive(self.round),
        )
        self.sensings.append(sensing)
        return sensing

    def step(self, upper_every: int = 10) -> None:
        sensing = self.sense()
        if self.round % upper_every == 0:
            self.controller.update_patterns(sensing)
        self.controller.control_step(sensing)
        self.radio.broadcast(self.round, self.positions, self.active, self.controller.outbox())
        self.round += 1

    def step_until(self, reached, rounds: int = 100) -> None:
        """Step until ``reached()`` holds, failing after ``rounds`` rounds (a bound in rounds,
        not in time: a regression that never reaches the state fails instead of hanging; the
        benches here hold a pattern after 14 to 17 rounds)."""
        for _ in range(rounds):
            if reached():
                return
            self.step()
        assert reached(), f"not reached within {rounds} rounds"
