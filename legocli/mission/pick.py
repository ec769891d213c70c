"""Collecting a brick and storing it (report ch. 3, "procedure for collecting a brick").

Pick: open the gripper to the brick's width plus a margin; move above the brick with the gripper
aligned to its long side; descend straight down; close to narrower than the brick; once the
gripper reports an object held (its fingers stalled on it, squeezing at their force limit), lift
vertically first (so neighbours are not hit), then fold to the carry pose. The fingers keep
squeezing while carrying, so the gripper can tell when the brick leaves them. Store: above the
basket, open, back to carry: the brick falls into the basket under physics. Grip width and heights
come from the ESTIMATED class and pose only; whether a brick is held, only from the gripper's
signals (:class:`legocli.sim.gripper.GripperSensor`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from legocli.catalog import brick
from legocli.config import ArmConfig, BasketConfig
from legocli.geometry.transforms import apply, invert, se3_from_se2
from legocli.mission.arm import GRIPPER_MAX_OPENING_M, ArmDriver
from legocli.sim.gripper import GripperSensor


@dataclass(frozen=True)
class GraspPlan:
    """Where and how to grasp a brick, from its estimate.

    Attributes:
        xy_world_m: centre of the brick's footprint, world frame.
        yaw_world_rad: direction of the brick's long side, world frame.
        width_m: the dimension the fingers close across.
        grasp_height_m: height of the TCP (finger pad centre) above the ground when closing.
        top_height_m: height of the brick's top above the ground.
    """

    xy_world_m: tuple[float, float]
    yaw_world_rad: float
    width_m: float
    grasp_height_m: float
    top_height_m: float


def plan_grasp(
    xy_world_m: tuple[float, float], yaw_world_rad: float, brick_class: int, pose: str, cfg: ArmConfig
) -> GraspPlan:
    """Grasp of a brick in its estimated pose; the fingers close across the dimension that lies flat.

    * standing: across the short side x; pads around the body's middle (the studs are narrower).
    * lying on a side (x vertical): across the height (studs included, at most 57 mm); pads at half
      the lying brick's height.
    * upside down (resting on its studs): across x, pads around the body, which sits on the studs.

    The long axis stays horizontal in every pose, so the gripper is aligned with it (report ch. 3).
    """
    b = brick(brick_class)
    lowest = cfg.min_grasp_height_m
    if pose == "lying":
        return GraspPlan(xy_world_m, yaw_world_rad, b.height_m, max(lowest, b.size_x_m / 2.0), b.size_x_m)
    if pose == "upside_down":
        from legocli.catalog import STUD_HEIGHT_M

        centre = STUD_HEIGHT_M + b.body_height_m / 2.0
        return GraspPlan(xy_world_m, yaw_world_rad, b.size_x_m, max(lowest, centre), b.height_m)
    return GraspPlan(xy_world_m, yaw_world_rad, b.size_x_m, max(lowest, b.body_height_m / 2.0), b.height_m)


def plan_measured_grasp(
    xy_world_m: tuple[float, float], closing_yaw_world_rad: float, width_m: float, top_m: float, cfg: ArmConfig
) -> GraspPlan:
    """Grasp from perception's measurements: fingers closing along ``closing_yaw``, pads at half the top.

    Half the top height puts the pads on the body in every pose: a standing Z2 brick's body (up to
    37.5 mm) under its studs, an upside-down one's body above its studs, a lying brick's side.
    """
    return GraspPlan(
        xy_world_m, closing_yaw_world_rad + math.pi / 2, width_m, max(cfg.min_grasp_height_m, top_m / 2.0), top_m
    )


@dataclass(frozen=True)
class ArmOutcome:
    """What a pick or a store did."""

    success: bool
    duration_s: float
    reason: str = ""


def _to_base(T_world_base: np.ndarray, xy_world_m, z_m: float) -> np.ndarray:
    return apply(invert(T_world_base), np.array([xy_world_m[0], xy_world_m[1], z_m]))


BASE_TURNED_RAD = 0.03
BASE_SHIFTED_M = 0.02
"""The estimate moving this much during a store's swing means the base moved under the arm."""
RELEASE_WALL_CLEARANCE_M = 0.04
"""A brick is let go only with the gripper at least this far inside the basket's walls (by the pose
estimate): a 1x4 brick hangs 32 mm from the gripper's centre along its length."""

GRIP_CONFIRM_READINGS = 4
"""Readings in a row the gripper must report an object held before the arm lifts: at the first
touch the fingers are still centring the brick between them."""


def pick(arm: ArmDriver, gripper: GripperSensor, est_pose: tuple[float, float, float], plan: GraspPlan) -> ArmOutcome:
    """Run the four steps of the report to collect a brick; True when it is held."""
    cfg = arm.cfg
    t0 = arm.loop.mission_time_s
    T_world_base = se3_from_se2(*est_pose)
    yaw_base = plan.yaw_world_rad - est_pose[2]
    low = _to_base(T_world_base, plan.xy_world_m, plan.grasp_height_m)
    high = _to_base(T_world_base, plan.xy_world_m, plan.top_height_m + cfg.approach_height_m)
    arm.set_gripper(min(GRIPPER_MAX_OPENING_M, plan.width_m + 2 * cfg.grip_margin_m))
    if not arm.move_tcp(high, yaw_base, free=True).success:
        arm.carry()
        return ArmOutcome(False, arm.loop.mission_time_s - t0, "no IK solution above the brick")
    if not arm.move_tcp(low, yaw_base).success:
        arm.carry()
        return ArmOutcome(False, arm.loop.mission_time_s - t0, "no IK solution at the grasp height")
    arm.set_gripper(plan.width_m - cfg.grip_squeeze_m)
    held = _grip(arm, gripper)
    if not held:
        # Open before leaving, so a missed brick is not dragged along.
        arm.set_gripper(min(GRIPPER_MAX_OPENING_M, plan.width_m + 2 * cfg.grip_margin_m))
    lift = _to_base(T_world_base, plan.xy_world_m, plan.top_height_m + cfg.lift_height_m)
    arm.move_tcp(lift, yaw_base)  # straight up first: the neighbours stay untouched (report ch. 3)
    arm.carry(free=True)
    if not held:
        return ArmOutcome(False, arm.loop.mission_time_s - t0, "fingers closed on nothing")
    if gripper.reading().lost:
        arm.set_gripper(GRIPPER_MAX_OPENING_M)
        return ArmOutcome(False, arm.loop.mission_time_s - t0, "the brick left the fingers while lifting")
    return ArmOutcome(True, arm.loop.mission_time_s - t0)


def _grip(arm: ArmDriver, gripper: GripperSensor) -> bool:
    """Wait for the gripper's "object detected": the fingers stalled short of their target.

    The force-limited fingers were commanded well narrower than the brick; stalling short of that
    target while pushing at their force limit (as a Robotiq reports from its motor) means they
    closed on something, reaching it means they missed. The command stays: the fingers keep
    squeezing the brick while it is carried.
    """
    in_a_row = 0
    for _ in range(arm.cfg.grip_settle_steps + 1):
        in_a_row = in_a_row + 1 if gripper.reading().holding else 0
        if in_a_row >= GRIP_CONFIRM_READINGS:
            return True
        arm.hold(1)
    return False


def store(arm: ArmDriver, est_pose: tuple[float, float, float], basket_xy_m, baskets: BasketConfig) -> ArmOutcome:
    """Bring the held brick over the basket, open, and fold back to carry.

    Whether the brick landed in the basket (it may also have left the gripper on the way) is for
    the drop check to find out, not for this function to assume.
    """
    t0 = arm.loop.mission_time_s
    T_world_base = se3_from_se2(*est_pose)
    above = _to_base(T_world_base, basket_xy_m, baskets.wall_height_m + arm.cfg.release_height_above_basket_m)
    # Any gripper yaw will do over a basket: try a few, nearest the current wrist first.
    ok = any(arm.move_tcp(above, yaw, free=True).success for yaw in (0.0, math.pi / 4, -math.pi / 4, math.pi / 2))
    if not ok:
        arm.carry()
        return ArmOutcome(False, arm.loop.mission_time_s - t0, "no IK solution above the basket")
    # An arm swung out near its reach can turn the braked base under it (by 0.18 rad once, where
    # 10-20 mrad is usual). The estimate follows the pose sensor only slowly, so when it has moved
    # noticeably, stand still and re-localize before asking where the gripper is.
    pose = arm.loop.pose
    turned = abs(math.remainder(pose.yaw_rad - est_pose[2], 2.0 * math.pi))
    if turned > BASE_TURNED_RAD or math.hypot(pose.x_m - est_pose[0], pose.y_m - est_pose[1]) > BASE_SHIFTED_M:
        pose = arm.loop.relocalize(arm.loop.cfg.base.arrival_check_time_s)
    x, y, _ = apply(se3_from_se2(pose.x_m, pose.y_m, pose.yaw_rad), above)
    off_m = math.hypot(x - basket_xy_m[0], y - basket_xy_m[1])
    if off_m > baskets.inner_size_m / 2.0 - RELEASE_WALL_CLEARANCE_M:
        arm.carry()
        return ArmOutcome(
            False, arm.loop.mission_time_s - t0, f"the base turned under the arm: the gripper was {off_m:.2f} m off"
        )
    arm.set_gripper(GRIPPER_MAX_OPENING_M)  # the simulator's grip lets go as the fingers open
    arm.carry(free=True)
    return ArmOutcome(True, arm.loop.mission_time_s - t0)


def grasp_plan_for(report, view, cfg: ArmConfig) -> GraspPlan:
    """The grasp of a reported brick from its latest view (``view``, or None for the report's own):
    perception's measured grasp when it has one, else the catalogue's for its class and pose."""
    if view is not None:
        xy, yaw, pose = view.xy_world_m, view.yaw_rad, view.pose
        measured = (view.grasp_width_m, view.grasp_yaw_rad, view.top_height_m)
    else:
        xy, yaw, pose = report.estimated_xy_m, report.estimated_yaw_rad, report.estimated_pose
        measured = (report.grasp_width_m, report.grasp_yaw_rad, report.top_height_m)
    if all(m is not None and math.isfinite(m) for m in measured):
        width, closing_yaw, top = measured
        return plan_measured_grasp(xy, closing_yaw, width, top, cfg)
    return plan_grasp(xy, yaw, report.estimated_class, pose, cfg)
