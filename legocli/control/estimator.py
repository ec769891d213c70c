"""Planar pose estimate: wheel odometry corrected by a noisy absolute pose sensor.

Odometry is smooth but drifts (wheel slip); the pose sensor (the original's noisy ground-truth
topic, sigma = 0.01) does not drift but is noisy. A complementary filter blends them: each control
step integrates the wheels' motion and then moves the estimate a fraction ``gain`` of the way
towards the measurement, which averages the sensor noise over about ``2 / gain`` samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from legocli.control.diffdrive import body_twist
from legocli.geometry.angles import wrap_angle


@dataclass
class PoseEstimate:
    """Estimated planar pose of the base in the world."""

    x_m: float
    y_m: float
    yaw_rad: float


class PoseEstimator:
    """Complementary filter over wheel odometry and a pose sensor.

    Args:
        initial: pose to start from (e.g. the map's start).
        wheel_radius_m, wheel_separation_m: wheel geometry for odometry.
        gain: fraction (0-1] of the innovation applied per measurement.
    """

    def __init__(self, initial: PoseEstimate, wheel_radius_m: float, wheel_separation_m: float, gain: float):
        if not 0.0 < gain <= 1.0:
            raise ValueError("estimator gain must be in (0, 1]")
        self.pose = PoseEstimate(initial.x_m, initial.y_m, initial.yaw_rad)
        self._r = wheel_radius_m
        self._b = wheel_separation_m
        self._gain = gain
        self._last_wheels: tuple[float, float] | None = None

    def predict(self, left_angle_rad: float, right_angle_rad: float) -> None:
        """Integrate the wheels' rotation since the last call (midpoint rule)."""
        last = self._last_wheels
        if last is not None:
            ds, dyaw = body_twist(left_angle_rad - last[0], right_angle_rad - last[1], self._r, self._b)
            pose = self.pose
            yaw = pose.yaw_rad
            mid = yaw + dyaw / 2.0
            pose.x_m += ds * math.cos(mid)
            pose.y_m += ds * math.sin(mid)
            pose.yaw_rad = wrap_angle(yaw + dyaw)
        self._last_wheels = (left_angle_rad, right_angle_rad)

    def reset(self, x_m: float, y_m: float, yaw_rad: float) -> None:
        """Replace the estimate (e.g. by the mean of many readings taken while standing still)."""
        self.pose = PoseEstimate(x_m, y_m, wrap_angle(yaw_rad))

    def correct(self, x_m: float, y_m: float, yaw_rad: float) -> None:
        """Blend in one absolute pose measurement."""
        g, pose = self._gain, self.pose
        pose.x_m += g * (x_m - pose.x_m)
        pose.y_m += g * (y_m - pose.y_m)
        yaw = pose.yaw_rad
        pose.yaw_rad = wrap_angle(yaw + g * wrap_angle(yaw_rad - yaw))
