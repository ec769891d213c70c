"""Turn-drive-turn base motion (report ch. 4.1).

The base turns on the spot towards the goal at constant angular speed, drives straight at constant
speed, then turns to the final heading. Durations come from uniform-motion laws
(``t = angle / omega``, ``t = distance / v``). Each primitive is planned from the robot's estimated
pose when it starts, not from where an earlier plan said the robot would be.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from legocli.geometry.angles import angle_diff


@dataclass(frozen=True)
class Turn:
    """Turn on the spot at ``omega_radps`` for ``duration_s`` (sign of omega = direction)."""

    omega_radps: float
    duration_s: float


@dataclass(frozen=True)
class Drive:
    """Drive straight from ``start_xy_m`` along ``heading_rad`` over ``distance_m``.

    The report drives at constant speed for ``t = distance / v``. A real base cannot jump to that
    speed, so the reference accelerates and brakes at ``accel_mps2`` (a trapezoidal profile; a
    triangle when the segment is too short to reach ``speed_mps``). That adds ``v / a`` to the
    report's duration and lets the reference end at rest exactly on the goal.
    """

    start_xy_m: tuple[float, float]
    heading_rad: float
    distance_m: float
    speed_mps: float
    accel_mps2: float

    @property
    def peak_speed_mps(self) -> float:
        """Highest reference speed: the cruise speed, or less on a short segment."""
        return min(self.speed_mps, math.sqrt(self.distance_m * self.accel_mps2))

    @property
    def duration_s(self) -> float:
        """Time to cover the segment: ``d / v + v / a`` (trapezoid) or ``2 v_peak / a`` (triangle)."""
        v = self.peak_speed_mps
        if v <= 0.0:
            return 0.0
        return self.distance_m / v + v / self.accel_mps2

    def progress(self, t_s: float) -> tuple[float, float]:
        """Distance covered and reference speed ``t_s`` seconds into the segment."""
        v, a, T = self.peak_speed_mps, self.accel_mps2, self.duration_s
        t = min(max(t_s, 0.0), T)
        t_ramp = v / a if a > 0 else 0.0
        if t < t_ramp:
            return 0.5 * a * t * t, a * t
        if t > T - t_ramp:
            r = T - t
            return self.distance_m - 0.5 * a * r * r, a * r
        return 0.5 * a * t_ramp * t_ramp + v * (t - t_ramp), v

    def reference(self, t_s: float) -> tuple[float, float, float, float]:
        """Reference pose (x, y, yaw) and speed of the ideal robot ``t_s`` seconds into the segment."""
        s, v = self.progress(t_s)
        return (
            self.start_xy_m[0] + s * math.cos(self.heading_rad),
            self.start_xy_m[1] + s * math.sin(self.heading_rad),
            self.heading_rad,
            v,
        )


def plan_turn(
    current_yaw_rad: float, target_yaw_rad: float, turn_rate_radps: float, max_angular_accel_radps2: float = math.inf
) -> Turn:
    """The shortest on-the-spot rotation to ``target_yaw_rad`` at constant rate, for ``t = angle / omega``.

    The base ramps its turn rate at ``max_angular_accel_radps2``; the angle lost ramping up is
    regained ramping down only if the command lasts at least one ramp (``t >= omega / alpha``), so
    small turns use the slower rate ``sqrt(alpha * angle)`` that makes ``t = angle / omega`` exact.
    """
    if turn_rate_radps <= 0 or max_angular_accel_radps2 <= 0:
        raise ValueError("turn rate and angular acceleration must be positive")
    delta = angle_diff(target_yaw_rad, current_yaw_rad)
    rate = min(turn_rate_radps, math.sqrt(max_angular_accel_radps2 * abs(delta)))
    if rate <= 0.0:
        return Turn(0.0, 0.0)
    return Turn(math.copysign(rate, delta), abs(delta) / rate)


def heading_to(x_m: float, y_m: float, goal_x_m: float, goal_y_m: float) -> float:
    """Direction of the straight segment to the goal (the report's alpha, all quadrants)."""
    return math.atan2(goal_y_m - y_m, goal_x_m - x_m)


def plan_drive(x_m: float, y_m: float, goal_x_m: float, goal_y_m: float, speed_mps: float, accel_mps2: float) -> Drive:
    """Straight drive from (x, y) to the goal at cruise speed ``speed_mps`` and ``accel_mps2`` (> 0)."""
    if speed_mps <= 0 or accel_mps2 <= 0:
        raise ValueError("drive speed and acceleration must be positive")
    dist = math.hypot(goal_x_m - x_m, goal_y_m - y_m)
    return Drive((x_m, y_m), heading_to(x_m, y_m, goal_x_m, goal_y_m), dist, speed_mps, accel_mps2)


def stop_pose_facing(
    target_x_m: float, target_y_m: float, from_x_m: float, from_y_m: float, distance_m: float
) -> tuple[float, float, float]:
    """Pose on the circle of ``distance_m`` around a target, nearest to a point, facing the target.

    Used to stop so that a point ``distance_m`` ahead of the base (the upper camera's ground point)
    lies on the target. When the robot stands at the target itself the direction is undefined, and
    the pose on the circle's +x side facing -x is returned (never NaN).
    """
    dx, dy = target_x_m - from_x_m, target_y_m - from_y_m
    dist = math.hypot(dx, dy)
    heading = math.atan2(dy, dx) if dist > 1e-9 else math.pi
    return (
        target_x_m - distance_m * math.cos(heading),
        target_y_m - distance_m * math.sin(heading),
        heading,
    )
