"""Choosing where to stop near a target so the base can turn on the spot without hitting anything.

The stop is on the circle of ``distance_m`` around the target, facing it (so the target is that far
straight ahead: under the upper camera, or within the arm's reach). Of the candidate directions,
those where the base's turning circle would touch an obstacle (another basket, an area) are
dropped, and the one nearest the robot is kept: the original stopped wherever the straight line
from the robot met the circle, which next to a row of baskets meant turning into the neighbour.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from legocli.planning.turn_drive_turn import stop_pose_facing


def clear_stop_pose(
    target_xy_m: tuple[float, float],
    robot_xy_m: tuple[float, float],
    distance_m: float,
    obstacles: Sequence[tuple[float, float, float]],
    robot_radius_m: float,
    candidates: int = 72,
) -> tuple[float, float, float]:
    """Stop pose (x, y, yaw) facing the target, clear of the obstacles, nearest the robot.

    Args:
        target_xy_m: what to face.
        robot_xy_m: where the robot is now.
        distance_m: distance from the stop to the target.
        obstacles: circles (x, y, radius) the base's turning circle must not touch.
        robot_radius_m: radius of the circle the base sweeps turning on the spot.
        candidates: number of directions tried around the target.

    Returns:
        The clear pose nearest the robot; when none is clear, the one with the most clearance.
    """
    direct = stop_pose_facing(*target_xy_m, *robot_xy_m, distance_m)
    poses = [direct]
    for k in range(candidates):
        a = 2.0 * math.pi * k / candidates
        poses.append(
            (
                target_xy_m[0] - distance_m * math.cos(a),
                target_xy_m[1] - distance_m * math.sin(a),
                math.atan2(math.sin(a), math.cos(a)),
            )
        )

    def clearance(p) -> float:
        return min((math.dist(p[:2], o[:2]) - o[2] - robot_radius_m for o in obstacles), default=math.inf)

    clear = [p for p in poses if clearance(p) >= 0.0]
    if clear:
        return min(clear, key=lambda p: math.dist(p[:2], robot_xy_m))
    return max(poses, key=clearance)
