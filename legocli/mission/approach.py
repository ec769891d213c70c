"""Standing where the arm can work: reach, and a stop pose that turns into no basket or area."""

from __future__ import annotations

import math

from legocli.mission.rig import Rig
from legocli.planning.stops import clear_stop_pose


def within_reach(rig: Rig, xy_world_m: tuple[float, float]) -> bool:
    """Whether a world point is inside the arm's reach from the estimated pose."""
    x, y, yaw = rig.estimated_pose()
    dx, dy = xy_world_m[0] - x, xy_world_m[1] - y
    ahead = dx * math.cos(yaw) + dy * math.sin(yaw)
    side = -dx * math.sin(yaw) + dy * math.cos(yaw)
    arm = rig.cfg.arm
    return arm.reach_min_m <= ahead <= arm.reach_max_m and abs(side) <= arm.reach_lateral_m


def obstacles(rig: Rig, exclude_xy: tuple[float, float]) -> list[tuple[float, float, float]]:
    """Circles (x, y, radius; metres) the base must not turn into: the baskets and areas other than
    the target (a circle within ``mission.obstacle_target_radius_m`` of ``exclude_xy`` is the target)."""
    m = rig.cfg.mission
    basket_r = rig.cfg.baskets.outer_radius_m
    target_r = m.obstacle_target_radius_m
    out = [(x, y, basket_r) for x, y in rig.map.baskets_xy if math.dist((x, y), exclude_xy) > target_r]
    area_r = rig.world.area_radius_m + m.obstacle_area_margin_m
    out += [(x, y, area_r) for x, y in rig.map.areas_xy if math.dist((x, y), exclude_xy) > target_r]
    return out


def approach_point(rig: Rig, xy_world_m: tuple[float, float], distance_m: float) -> None:
    """Stand so a point is ``distance_m`` straight ahead, re-localized on arrival.

    Raises:
        MotionInterrupted: when the gripper's signal stops the base on the way (a brick slipped out).
    """
    p = rig.loop.pose
    target = clear_stop_pose(
        xy_world_m, (p.x_m, p.y_m), distance_m, obstacles(rig, xy_world_m), rig.cfg.base.turning_radius_m
    )
    rig.driver.move_to(*target)
    rig.driver.arrive(*target)
    rig.loop.relocalize(rig.cfg.base.arrival_check_time_s)
