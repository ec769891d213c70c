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
    """Drive straight from ``start_xy_m`` along ``heading_rad`` at ``speed_mps`` for ``duration_s``."""

    start_xy_m: tuple[float, float]
    heading_rad: float
    speed_mps: float
    duration_s: float

    def reference(self, t_s: float) -> tuple[float, float, float]:
        """Reference pose (x, y, yaw) of the ideal robot ``t_s`` seconds into the segment."""
        s = self.speed_mps * min(max(t_s, 0.0), self.duration_s)
        return (
            self.start_xy_m[0] + s * math.cos(self.heading_rad),
            self.start_xy_m[1] + s * math.sin(self.heading_rad),
            self.heading_rad,
        )


def plan_turn(current_yaw_rad: float, target_yaw_rad: float, turn_rate_radps: float) -> Turn:
    """The shortest on-the-spot rotation to ``target_yaw_rad`` at ``turn_rate_radps`` (> 0)."""
    if turn_rate_radps <= 0:
        raise ValueError("turn rate must be positive")
    delta = angle_diff(target_yaw_rad, current_yaw_rad)
    return Turn(math.copysign(turn_rate_radps, delta), abs(delta) / turn_rate_radps)


def heading_to(x_m: float, y_m: float, goal_x_m: float, goal_y_m: float) -> float:
    """Direction of the straight segment to the goal (the report's alpha, all quadrants)."""
    return math.atan2(goal_y_m - y_m, goal_x_m - x_m)


def plan_drive(x_m: float, y_m: float, goal_x_m: float, goal_y_m: float, speed_mps: float) -> Drive:
    """Straight drive from (x, y) to the goal at ``speed_mps`` (> 0)."""
    if speed_mps <= 0:
        raise ValueError("drive speed must be positive")
    dist = math.hypot(goal_x_m - x_m, goal_y_m - y_m)
    return Drive((x_m, y_m), heading_to(x_m, y_m, goal_x_m, goal_y_m), speed_mps, dist / speed_mps)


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
