"""Simulated sensors with seeded noise."""

from __future__ import annotations

import numpy as np

from legocli.sim.robot import SimRobot


class PoseSensor:
    """The base's planar pose with Gaussian noise (the original's noisy ground-truth topic).

    Noise is drawn from the run's generator in blocks, so the sequence depends only on the seed.
    """

    _BLOCK = 4096

    def __init__(self, robot: SimRobot, rng: np.random.Generator, sigma_xy_m: float, sigma_yaw_rad: float):
        self._robot = robot
        self._rng = rng
        self._sigma = np.array([sigma_xy_m, sigma_xy_m, sigma_yaw_rad])
        self._noise: list[list[float]] = []  # rows (x, y, yaw)
        self._next = 0

    def read(self) -> tuple[float, float, float]:
        """One noisy reading (x_m, y_m, yaw_rad)."""
        k = self._next
        if k >= len(self._noise):
            # As Python floats, once per block: a reading then indexes no numpy array.
            self._noise = (self._rng.normal(size=(self._BLOCK, 3)) * self._sigma).tolist()
            k = 0
        nx, ny, nyaw = self._noise[k]
        self._next = k + 1
        x, y, yaw = self._robot.true_base_pose()
        return x + nx, y + ny, yaw + nyaw
