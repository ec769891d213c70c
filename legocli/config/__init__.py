"""Configuration as data: one frozen dataclass per subsystem, units in the field names.

A :class:`Config` is serialised to JSON into every run's outputs (``summary.json``) and trace, so a
result can be reproduced from its files. Derived values are properties, never stored twice.

Fault profiles (``--faults``, :data:`FAULT_PROFILES`): ``none`` (the default) injects nothing;
``default`` is a robot having a bad day: wheel friction dropping to as low as 60 % at random about
every 10 s (slip), a pose sensor with extra noise of 1 cm / 10 mrad and a bias of up to 1 cm /
10 mrad, camera images with noise (3 gray levels, 0.5 mm of depth), a 3-pixel blur, light colour
changing by up to 20 % and a 30 % lighting gradient, a grasp that slips with probability 0.2 % per
second of carrying (a few % of the bricks), one approach in five nudging its brick by up to 2 cm and 0.2 rad,
and one drop in ten released early, 0.25 m from the basket's centre, so the brick lands on the floor beside it;
``harsh`` doubles most of that, for testing the recovery.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from legocli.errors import ConfigError

REPO_ROOT = Path(__file__).resolve().parent.parent
"""Checkout root: holds urdf/, maps/, worlds/ (the package is used from a source checkout)."""
URDF_DIR = REPO_ROOT / "urdf"
MAPS_DIR = REPO_ROOT / "maps"
WORLDS_DIR = REPO_ROOT / "worlds"
ROBOT_URDF = URDF_DIR / "robot.urdf"
BRICK_URDF_DIR = URDF_DIR / "bricks"


@dataclass(frozen=True)
class SimConfig:
    """Physics settings. Time is counted in integer physics steps (see :attr:`steps_per_control`)."""

    # 120 Hz physics: a step of this robot costs the same at any dt (~55 us, its contacts and
    # 10-link multibody), so 240 Hz would halve the real-time factor with no visible gain in
    # accuracy (measured: stop and localization errors alike).
    physics_dt_s: float = 1.0 / 120.0
    control_dt_s: float = 1.0 / 60.0
    solver_iterations: int = 10
    brick_sleeping: bool = True

    @property
    def steps_per_control(self) -> int:
        """Physics steps per control step; refuses a ratio that is not a whole number."""
        from legocli.control.timing import steps_per_control

        return steps_per_control(self.physics_dt_s, self.control_dt_s)


@dataclass(frozen=True)
class BaseConfig:
    """The MiR100-like differential base, its motion plan and its controller (report ch. 4)."""

    wheel_radius_m: float = 0.0625
    wheel_separation_m: float = 0.445
    wheel_max_torque_nm: float = 40.0
    drive_speed_mps: float = 0.5
    turn_rate_first_radps: float = 0.3
    turn_rate_final_radps: float = 0.5
    max_speed_mps: float = 1.0
    max_turn_rate_radps: float = 1.5
    max_accel_mps2: float = 1.0
    max_angular_accel_radps2: float = 2.0
    lyapunov_kp: float = 10.0
    lyapunov_ktheta: float = 10.0
    pose_noise_xy_m: float = 0.01
    pose_noise_yaw_rad: float = 0.01
    estimator_gain: float = 0.02
    stop_distance_m: float = 0.9
    # Half-diagonal of the 0.90 x 0.58 m body plus a margin: what turning on the spot sweeps.
    turning_radius_m: float = 0.6
    relocalize_time_s: float = 2.0
    arrival_check_time_s: float = 0.5
    arrival_yaw_tolerance_rad: float = 0.01
    max_arrival_corrections: int = 2
    start_yaw_rad: float = 0.0


@dataclass(frozen=True)
class CameraConfig:
    """A depth camera's image size, field of view and clipping range.

    Its mount pose on the base is read from the robot URDF (joint ``<name>_camera_joint``), so the
    camera model is computed from the robot description, never hand-tuned.
    """

    name: str
    width_px: int
    height_px: int
    fov_vertical_rad: float
    near_m: float
    far_m: float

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
    """Both cameras of the robot."""

    upper: CameraConfig = field(default_factory=_upper_camera)
    lower: CameraConfig = field(default_factory=_lower_camera)


@dataclass(frozen=True)
class VisionConfig:
    """Perception thresholds (report ch. 5: bricks bright on a black floor)."""

    gray_threshold: int = 50
    min_blob_area_px: int = 20
    min_height_above_ground_m: float = 0.004
    # "geometry" (depth only), "cnn" (the learned classifier on camera crops) or "fused" (both).
    classifier: str = "fused"
    # Weights of the CNN; None for the ones shipped in the package.
    cnn_weights: str | None = None
    # Below this fused confidence (or when geometry and CNN disagree) take a second look from
    # another viewpoint before deciding.
    second_look_confidence: float = 0.9
    second_look_turn_rad: float = 0.15
    # Drop check (perception.dropcheck): how much closer a pixel must come, and how many of them.
    drop_check_min_rise_m: float = 0.004
    drop_check_min_px: int = 30


@dataclass(frozen=True)
class ArmConfig:
    """The UR5's motion limits and the pick-and-place procedure (report ch. 3)."""

    joint_speed_limit_radps: float = 3.0
    joint_accel_limit_radps2: float = 8.0
    min_segment_s: float = 0.3
    approach_height_m: float = 0.10
    lift_height_m: float = 0.12
    # Open this much wider than the brick on each side: enough for 2-3 mm of localization error
    # and a few degrees of yaw error, small enough not to hit a neighbour 25 mm away.
    grip_margin_m: float = 0.012
    # Commanded this much narrower than the brick: holding it, the force-limited fingers stall short
    # of the target (the soft contact lets them sink several mm); empty, they reach it.
    grip_squeeze_m: float = 0.020
    min_grasp_height_m: float = 0.018
    gripper_time_s: float = 0.35
    grip_settle_steps: int = 15
    grip_detect_tolerance_m: float = 0.003  # stalled this far short of the target: object detected
    max_pick_attempts: int = 2
    release_height_above_basket_m: float = 0.12
    reach_min_m: float = 0.62
    reach_max_m: float = 0.95
    reach_lateral_m: float = 0.2
    # Far enough that the base's front (0.45 m ahead) stays 0.4 m from the brick: clear of its
    # neighbours in the same area (at most 0.3 m away, plus their half-length).
    pick_distance_m: float = 0.85
    # The base's turning circle (0.535 m) plus the basket's half-diagonal (0.226 m) and a margin:
    # closer, turning away after a drop swings the base's corner into the basket.
    basket_stop_distance_m: float = 0.85
    ik_restarts: int = 12


@dataclass(frozen=True)
class BasketConfig:
    """Baskets: open boxes at the map's basket positions."""

    inner_size_m: float = 0.30
    wall_height_m: float = 0.10
    wall_thickness_m: float = 0.01


@dataclass(frozen=True)
class FaultConfig:
    """Faults injected into a run (``--faults PROFILE``); all off by default.

    Attributes:
        profile: the profile's name (see :data:`FAULT_PROFILES`).
        wheel_friction_scale_min, wheel_friction_scale_max: the wheels' friction is multiplied by a
            factor drawn from this range (wheel slip); 1 and 1 for none.
        wheel_friction_change_interval_s: mean time between friction changes, s (0: never).
        pose_noise_xy_m, pose_noise_yaw_rad: extra Gaussian noise of the pose sensor.
        pose_bias_xy_m, pose_bias_yaw_rad: size of a constant bias of the pose sensor.
        camera_noise_sigma: Gaussian noise of the camera images, gray levels.
        depth_noise_m: Gaussian noise of the depth images, m.
        blur_kernel_px: odd size of the blur applied to images (1: none).
        light_colour_range: relative change of the light's colour per look (0: none).
        light_gradient: strength of an uneven lighting gradient across the image, 0-1.
        grasp_slip_per_s: probability per second of carrying that the grasp slips, < 1.
        nudge_probability: probability that the target brick is nudged during the approach.
        nudge_distance_m, nudge_yaw_rad: size of a nudge.
        early_release_probability: probability that the gripper opens early on its way over a
            basket, so the brick falls beside it (the drop check must notice), < 1.
        early_release_distance_m: how far from the basket's centre it then opens, metres.
    """

    profile: str = "none"
    wheel_friction_scale_min: float = 1.0
    wheel_friction_scale_max: float = 1.0
    wheel_friction_change_interval_s: float = 0.0
    pose_noise_xy_m: float = 0.0
    pose_noise_yaw_rad: float = 0.0
    pose_bias_xy_m: float = 0.0
    pose_bias_yaw_rad: float = 0.0
    camera_noise_sigma: float = 0.0
    depth_noise_m: float = 0.0
    blur_kernel_px: int = 1
    light_colour_range: float = 0.0
    light_gradient: float = 0.0
    grasp_slip_per_s: float = 0.0
    nudge_probability: float = 0.0
    nudge_distance_m: float = 0.0
    nudge_yaw_rad: float = 0.0
    early_release_probability: float = 0.0
    early_release_distance_m: float = 0.0

    def __post_init__(self) -> None:
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.name == "profile":
                if not isinstance(value, str):
                    raise ConfigError("faults.profile must be a string")
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ConfigError(f"faults.{f.name} must be a finite number, got {value!r}")
            if value < 0:
                raise ConfigError(f"faults.{f.name} must not be negative, got {value!r}")
        if not 0 < self.wheel_friction_scale_min <= self.wheel_friction_scale_max:
            raise ConfigError("faults.wheel_friction_scale_min must be > 0 and <= wheel_friction_scale_max")
        if not isinstance(self.blur_kernel_px, int) or self.blur_kernel_px % 2 == 0:
            raise ConfigError(f"faults.blur_kernel_px must be an odd whole number, got {self.blur_kernel_px!r}")
        for name in ("grasp_slip_per_s", "nudge_probability", "light_gradient", "early_release_probability"):
            if getattr(self, name) >= 1:
                raise ConfigError(f"faults.{name} must be below 1, got {getattr(self, name)!r}")

    @property
    def enabled(self) -> bool:
        """Whether this profile injects anything."""
        return self != FaultConfig(profile=self.profile)


FAULT_PROFILES: dict[str, FaultConfig] = {
    "none": FaultConfig(),
    # A robot having a bad day: wheel friction dropping to 60 % at random every ~10 s, a pose sensor
    # with twice the noise and a 1 cm / 10 mrad bias, noisy, slightly blurred images under changing
    # light, a grasp that slips 0.2 % of the carrying seconds, one approach in five nudging its
    # brick by 2 cm, and one drop in ten let go early, beside the basket.
    "default": FaultConfig(
        profile="default",
        wheel_friction_scale_min=0.6,
        wheel_friction_change_interval_s=10.0,
        pose_noise_xy_m=0.01,
        pose_noise_yaw_rad=0.01,
        pose_bias_xy_m=0.01,
        pose_bias_yaw_rad=0.01,
        camera_noise_sigma=3.0,
        depth_noise_m=0.0005,
        blur_kernel_px=3,
        light_colour_range=0.2,
        light_gradient=0.3,
        grasp_slip_per_s=0.002,
        nudge_probability=0.2,
        nudge_distance_m=0.02,
        nudge_yaw_rad=0.2,
        early_release_probability=0.1,
        early_release_distance_m=0.25,
    ),
    # Everything worse: for testing the recovery, not for judging a strategy.
    "harsh": FaultConfig(
        profile="harsh",
        wheel_friction_scale_min=0.4,
        wheel_friction_change_interval_s=5.0,
        pose_noise_xy_m=0.02,
        pose_noise_yaw_rad=0.02,
        pose_bias_xy_m=0.02,
        pose_bias_yaw_rad=0.02,
        camera_noise_sigma=6.0,
        depth_noise_m=0.001,
        blur_kernel_px=5,
        light_colour_range=0.4,
        light_gradient=0.5,
        grasp_slip_per_s=0.03,
        nudge_probability=0.5,
        nudge_distance_m=0.04,
        nudge_yaw_rad=0.4,
        early_release_probability=0.3,
        early_release_distance_m=0.25,
    ),
}
"""Named fault profiles for ``--faults``."""


def fault_profile(name: str) -> FaultConfig:
    """The fault profile of a name.

    Raises:
        ConfigError: for an unknown name (the message lists the known ones).
    """
    if name not in FAULT_PROFILES:
        raise ConfigError(f"unknown fault profile {name!r}; known: {', '.join(FAULT_PROFILES)}")
    return FAULT_PROFILES[name]


@dataclass(frozen=True)
class WorldConfig:
    """World generation."""

    area_radius_m: float = 0.15
    drop_height_m: float = 0.003
    settle_time_s: float = 1.0


@dataclass(frozen=True)
class MissionConfig:
    """Mission-level settings."""

    assignment: int = 3
    strategy: str = "greedy"
    max_mission_time_s: float = 1200.0
    relook_radius_m: float = 0.06
    slip_backup_m: float = 0.3
    # Radius around where a slipped brick should have fallen to look for it (it rolls and bounces).
    slip_search_m: float = 0.8
    # Drops of one brick (the first included): a drop seen to miss its basket is picked up again.
    max_drop_attempts: int = 3


@dataclass(frozen=True)
class TraceConfig:
    """The run's MCAP trace (``trace.mcap``, see :mod:`legocli.trace`)."""

    tf_rate_hz: float = 30.0
    image_format: str = "png"
    enabled: bool = True


@dataclass(frozen=True)
class Config:
    """Everything that determines a run, apart from the seed, the map and the world."""

    sim: SimConfig = field(default_factory=SimConfig)
    base: BaseConfig = field(default_factory=BaseConfig)
    arm: ArmConfig = field(default_factory=ArmConfig)
    baskets: BasketConfig = field(default_factory=BasketConfig)
    cameras: CamerasConfig = field(default_factory=CamerasConfig)
    vision: VisionConfig = field(default_factory=VisionConfig)
    world: WorldConfig = field(default_factory=WorldConfig)
    mission: MissionConfig = field(default_factory=MissionConfig)
    trace: TraceConfig = field(default_factory=TraceConfig)
    faults: FaultConfig = field(default_factory=FaultConfig)

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready nested dict."""
        return dataclasses.asdict(self)

    def to_json(self) -> str:
        """Canonical JSON (sorted keys), as recorded in outputs."""
        return json.dumps(self.to_dict(), sort_keys=True)

    def replace(self, **sections: Any) -> Config:
        """A copy with whole sections replaced, e.g. ``cfg.replace(mission=MissionConfig(2))``."""
        return dataclasses.replace(self, **sections)


def _build(cls, data: dict[str, Any], where: str):
    if not isinstance(data, dict):
        raise ConfigError(f"config {where}: expected an object")
    kwargs = {}
    names = {f.name: f for f in dataclasses.fields(cls)}
    for key, value in data.items():
        if key not in names:
            raise ConfigError(f"config {where}: unknown key {key!r}")
        sub = names[key].type
        sub_cls = globals().get(sub) if isinstance(sub, str) else sub
        if dataclasses.is_dataclass(sub_cls):
            kwargs[key] = _build(sub_cls, value, f"{where}.{key}")
        else:
            kwargs[key] = value
    return cls(**kwargs)


def config_from_dict(data: dict[str, Any]) -> Config:
    """Rebuild a :class:`Config` from :meth:`Config.to_dict` output (e.g. a trace's metadata)."""
    return _build(Config, data, "")
