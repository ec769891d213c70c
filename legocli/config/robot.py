"""The robot's sections of the configuration: physics, base, cameras, arm (units in the field names).

Each section documents its fields in an ``Attributes:`` section (a unit in ``[...]`` first when the
name's suffix does not give it); ``legocli config show --explain`` prints those lines, so they are
the one description of every key. Types, choices and ranges are the fields' annotations, checked
by :func:`legocli.config.check.check_section` whenever a section is built.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Annotated

from legocli.config.check import Bounds, Count, FieldError, NonNegative, Positive, PositiveInt, check_section
from legocli.control.timing import steps_per_control
from legocli.errors import ConfigError

Gain = Annotated[float, Bounds(gt=0, le=1)]
"""A fraction in (0, 1]."""


@dataclass(frozen=True)
class SimConfig:
    """Physics settings. Time is counted in integer physics steps (see :attr:`steps_per_control`).

    Attributes:
        physics_dt_s: physics time step.
        control_dt_s: control period: a whole number of physics steps.
        solver_iterations: [iterations] PyBullet's constraint solver iterations per physics step.
        brick_sleeping: let bricks at rest sleep (skipped by the solver until touched).
        steady_stride: [steps] physics steps integrated as one in the steady part of a motion
            (cruising, turning at a constant rate, standing still) while every brick but a carried
            one sleeps: a divisor of the physics steps per control step; 1 integrates every step.
        steady_periods: [periods] control periods one control step spans in the steady part of a
            drive or a turn (the command held over them, as by a slower controller); 1: every period.
        turn_stride: [steps] physics steps integrated as one in the steady part of a turn on the
            spot: it divides the physics steps of one control period or of ``steady_periods``.
    """

    # 120 Hz physics: a step of this robot costs the same at any dt (~55 us, its contacts and
    # 10-link multibody), so 240 Hz would halve the real-time factor with no visible gain in
    # accuracy (measured: stop and localization errors alike).
    physics_dt_s: Positive = 1.0 / 120.0
    control_dt_s: Positive = 1.0 / 60.0
    solver_iterations: PositiveInt = 10
    brick_sleeping: bool = True
    # 2: steady phases (cruising, turning at a constant rate, standing still, free arm motions) at
    # 60 Hz, ramps at 120 Hz. Long steps alone made a settled brick resting upside down on its studs
    # creep across the floor (seed 2118: 82 mm within 3 s, against 1.6 mm at 120 Hz); the scene's
    # sleeper (legocli/sim/sleeper.py) puts bricks at rest to sleep and takes long steps only while
    # every brick but a carried one sleeps, so bricks are integrated at 120 Hz whenever they move
    # on their own (0.7 mm).
    # See tests/test_resting_bricks.py; 1 integrates every step at 120 Hz, without the sleeper.
    steady_stride: PositiveInt = 2
    # 2: cruising and steady turns are controlled at 30 Hz. Measured on assignment 2
    # (bench_physics_rate.py --steady-periods 1 2 --turn-strides 2 4, seeds 2700-2705): with turns
    # at 30 Hz physics, stop errors median 21.4 mm and max 39.8 mm against 21.3 and 39.7 with every
    # period at 60 Hz; the default run takes 21 193 control steps instead of 30 272. Free arm motions
    # stay at 60 Hz: at 30 Hz their grasps landed up to 11 mm off the brick's centre, against 3 mm.
    steady_periods: PositiveInt = 2
    # 4: a turn at a constant rate is integrated at 30 Hz, one physics step per 30 Hz control step
    # (a turn on the spot is open loop in time). Not for driving: at 30 Hz physics the wheels'
    # contacts made the worst stop error 69 mm (39 mm at 60 Hz); turns at 15 Hz lost bricks.
    turn_stride: PositiveInt = 4

    def __post_init__(self) -> None:
        check_section(self, "sim")
        try:
            steps_per_control(self.physics_dt_s, self.control_dt_s)
        except ConfigError:
            ratio = self.control_dt_s / self.physics_dt_s
            expected = f"a whole multiple of sim.physics_dt_s = {self.physics_dt_s:g} s (the ratio is {ratio:.4g})"
            raise FieldError(
                "sim.control_dt_s", self.control_dt_s, expected, ("sim.control_dt_s", "sim.physics_dt_s")
            ) from None
        if self.steps_per_control % self.steady_stride:
            raise FieldError(
                "sim.steady_stride",
                self.steady_stride,
                f"a divisor of the {self.steps_per_control} physics steps per control step",
                ("sim.steady_stride", "sim.control_dt_s", "sim.physics_dt_s"),
            )

        n, turn, periods = self.steps_per_control, self.turn_stride, self.steady_periods
        if n % turn and (turn % n or (n * periods) % turn):
            raise FieldError(
                "sim.turn_stride",
                turn,
                f"a divisor of the {n} physics steps per control period, or of the {n * periods} of "
                f"sim.steady_periods = {periods} periods",
                ("sim.turn_stride", "sim.steady_periods", "sim.control_dt_s", "sim.physics_dt_s"),
            )

    @property
    def steps_per_control(self) -> int:
        """Physics steps per control step (a whole number: checked when the section is built)."""
        return steps_per_control(self.physics_dt_s, self.control_dt_s)


@dataclass(frozen=True)
class BaseConfig:
    """The MiR100-like differential base, its motion plan and its controller (report ch. 4).

    Attributes:
        wheel_radius_m: drive wheel radius (odometry and wheel speeds).
        wheel_separation_m: distance between the drive wheels.
        wheel_max_torque_nm: torque limit of the wheel velocity motors.
        drive_speed_mps: cruise speed of a straight drive.
        turn_rate_first_radps: turn rate of the first turn on the spot (towards the goal).
        turn_rate_final_radps: turn rate of the final turn (to the goal heading).
        max_speed_mps: limit of the commanded linear speed.
        max_turn_rate_radps: limit of the commanded turn rate.
        max_accel_mps2: limit of the commanded linear acceleration.
        max_angular_accel_radps2: limit of the commanded angular acceleration.
        lyapunov_kp: [1/s] gain of the Lyapunov law on the position error (0: no correction).
        lyapunov_ktheta: [1/s] gain of the Lyapunov law on the heading error (0: no correction).
        pose_noise_xy_m: standard deviation of the pose sensor's position noise.
        pose_noise_yaw_rad: standard deviation of the pose sensor's heading noise.
        estimator_gain: [fraction] share of the innovation the estimator applies per measurement.
        stop_distance_m: distance from an area's centre to its stop pose.
        turning_radius_m: radius the base sweeps turning on the spot (kept clear of obstacles).
        relocalize_time_s: standing still this long at an area to average the pose readings.
        arrival_check_time_s: averaging time of the heading check on arrival.
        arrival_yaw_tolerance_rad: heading error on arrival above which the base turns again.
        max_arrival_corrections: [turns] heading corrections at most on arrival.
        start_yaw_rad: the base's heading at the start (world frame).
        landmark_relocalization: estimate the pose sensor's bias from the baskets' rims the upper camera
            sees, and take it off the readings (see :mod:`legocli.mission.relocalize`).
    """

    wheel_radius_m: Positive = 0.0625
    wheel_separation_m: Positive = 0.445
    wheel_max_torque_nm: Positive = 40.0
    drive_speed_mps: Positive = 0.5
    turn_rate_first_radps: Positive = 0.3
    turn_rate_final_radps: Positive = 0.5
    max_speed_mps: Positive = 1.0
    max_turn_rate_radps: Positive = 1.5
    max_accel_mps2: Positive = 1.0
    max_angular_accel_radps2: Positive = 2.0
    lyapunov_kp: NonNegative = 10.0
    lyapunov_ktheta: NonNegative = 10.0
    pose_noise_xy_m: NonNegative = 0.01
    pose_noise_yaw_rad: NonNegative = 0.01
    estimator_gain: Gain = 0.02
    stop_distance_m: Positive = 0.9
    # Half-diagonal of the 0.90 x 0.58 m body plus a margin: what turning on the spot sweeps.
    turning_radius_m: Positive = 0.6
    relocalize_time_s: Positive = 2.0
    arrival_check_time_s: Positive = 0.5
    arrival_yaw_tolerance_rad: NonNegative = 0.01
    max_arrival_corrections: Count = 2
    start_yaw_rad: float = 0.0
    landmark_relocalization: bool = True

    def __post_init__(self) -> None:
        check_section(self, "base")


@dataclass(frozen=True)
class CameraConfig:
    """A depth camera's image size, field of view and clipping range.

    Its mount pose on the base is read from the robot URDF (joint ``<name>_camera_joint``), so the
    camera model is computed from the robot description, never hand-tuned.

    Attributes:
        name: which camera (its URDF joint is ``<name>_camera_joint``).
        width_px: image width.
        height_px: image height.
        fov_vertical_rad: vertical field of view.
        near_m: near clipping distance of the depth image.
        far_m: far clipping distance of the depth image.
    """

    name: str
    width_px: PositiveInt
    height_px: PositiveInt
    fov_vertical_rad: Annotated[float, Bounds(gt=0, lt=math.pi)]
    near_m: Positive
    far_m: Positive

    def __post_init__(self) -> None:
        where = f"cameras.{self.name}" if isinstance(self.name, str) else "cameras"
        check_section(self, where)
        if not self.far_m > self.near_m:
            raise FieldError(f"{where}.far_m", self.far_m, f"a number > {where}.near_m = {self.near_m:g}")

    @property
    def fy_px(self) -> float:
        """Focal length in pixels from the vertical field of view."""
        return (self.height_px / 2.0) / math.tan(self.fov_vertical_rad / 2.0)

    @property
    def fx_px(self) -> float:
        """Square pixels: same focal length in x."""
        return self.fy_px


def _upper_camera() -> CameraConfig:
    # 3.0 m up; 0.17 rad covers ~0.51 m on the ground: an area of radius 0.15 m with its longest
    # brick and a few centimetres of stop error, at ~2 mm per pixel for 256 px (the original's
    # 0.3 rad at 1024 px wasted 15/16 of its pixels on empty floor at 4x the render cost).
    return CameraConfig("upper", 256, 256, 0.17, 2.0, 3.5)


def _lower_camera() -> CameraConfig:
    return CameraConfig("lower", 160, 120, 1.0, 0.05, 5.0)


@dataclass(frozen=True)
class CamerasConfig:
    """Both cameras of the robot.

    Attributes:
        upper: the upper camera, looking down at an area from above (detection, localization).
        lower: the lower camera, looking ahead from the base (side views for the CNN).
    """

    upper: CameraConfig = field(default_factory=_upper_camera)
    lower: CameraConfig = field(default_factory=_lower_camera)

    def __post_init__(self) -> None:
        check_section(self, "cameras")
        for slot in ("upper", "lower"):
            if getattr(self, slot).name != slot:
                raise FieldError(f"cameras.{slot}.name", getattr(self, slot).name, f'"{slot}"')


@dataclass(frozen=True)
class ArmConfig:
    """The UR5's motion limits and the pick-and-place procedure (report ch. 3).

    Attributes:
        joint_speed_limit_radps: joint speed limit of every motion.
        joint_accel_limit_radps2: joint acceleration limit of every motion.
        min_segment_s: shortest duration of one joint motion.
        approach_height_m: height above the brick's top of the pose before the descent.
        lift_height_m: how high a grasped brick is lifted before the arm folds.
        grip_margin_m: the gripper opens this much wider than the brick on each side.
        grip_squeeze_m: the gripper is commanded this much narrower than the brick.
        min_grasp_height_m: lowest grasp height of the fingers above the floor.
        gripper_time_s: time to open or close the gripper.
        grip_settle_steps: [control steps] waited for the fingers to stall on the brick.
        grip_detect_tolerance_m: fingers stalled this far short of their target hold an object.
        max_pick_attempts: [attempts] grasps of one brick at most (the first included).
        release_height_above_basket_m: height above the basket's walls where a brick is let go.
        reach_min_m: nearest point ahead of the base the arm picks at.
        reach_max_m: farthest point ahead of the base the arm picks at.
        reach_lateral_m: farthest point to the side the arm picks at.
        pick_distance_m: distance from the base to a brick it stops to pick.
        basket_stop_distance_m: distance from the base to a basket it stops at to drop.
        ik_restarts: [restarts] random restarts of the inverse kinematics.
        start_gripper_opening_m: gripper opening when the episode starts (fully open).
    """

    joint_speed_limit_radps: Positive = 3.0
    joint_accel_limit_radps2: Positive = 8.0
    min_segment_s: Positive = 0.3
    approach_height_m: Positive = 0.10
    lift_height_m: Positive = 0.12
    # Open this much wider than the brick on each side: enough for 2-3 mm of localization error
    # and a few degrees of yaw error, small enough not to hit a neighbour 25 mm away.
    grip_margin_m: NonNegative = 0.012
    # Commanded this much narrower than the brick: holding it, the force-limited fingers stall short
    # of the target (the soft contact lets them sink several mm); empty, they reach it.
    grip_squeeze_m: NonNegative = 0.020
    min_grasp_height_m: Positive = 0.018
    gripper_time_s: Positive = 0.35
    grip_settle_steps: Count = 15
    grip_detect_tolerance_m: Positive = 0.003
    max_pick_attempts: PositiveInt = 2
    release_height_above_basket_m: NonNegative = 0.12
    reach_min_m: Positive = 0.62
    reach_max_m: Positive = 0.95
    reach_lateral_m: Positive = 0.2
    # Far enough that the base's front (0.45 m ahead) stays 0.4 m from the brick: clear of its
    # neighbours in the same area (at most 0.3 m away, plus their half-length).
    pick_distance_m: Positive = 0.85
    # The base's turning circle (0.535 m) plus the basket's half-diagonal (0.226 m) and a margin:
    # closer, turning away after a drop swings the base's corner into the basket.
    basket_stop_distance_m: Positive = 0.85
    ik_restarts: Count = 12
    start_gripper_opening_m: Annotated[float, Bounds(ge=0, le=0.085)] = 0.085

    def __post_init__(self) -> None:
        check_section(self, "arm")
        if not self.reach_max_m > self.reach_min_m:
            raise FieldError("arm.reach_max_m", self.reach_max_m, f"a number > arm.reach_min_m = {self.reach_min_m:g}")
