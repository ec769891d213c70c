"""Injected faults: the ``faults`` section of the configuration and the named profiles of ``--faults``.

Profiles (:data:`FAULT_PROFILES`): ``none`` (the default) injects nothing; ``default`` is a robot
having a bad day: wheel friction dropping to as low as 60 % at random about every 10 s (slip), a
pose sensor with extra noise of 1 cm / 10 mrad and a constant bias of exactly 1 cm (in a random
direction) and 10 mrad (either way), camera images with noise (3 gray levels, 0.5 mm of depth), a
3-pixel blur, light colour changing by up to 20 % and a 30 % lighting gradient, a grasp that slips
with probability 0.2 % per second of carrying, a loose brick somewhere nudged by up to 2 cm and
0.2 rad about every 250 s, the gripper letting go early near a basket at 0.03 per second spent
within 0.5 m of one (the brick pushed by up to 1 m/s in any direction), and camera outages of
about 1 s every 100 s; ``harsh`` makes most of that worse, for testing the recovery. The faults
that come at random times are placed by :class:`legocli.sim.fault_schedule.FaultScheduler`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Annotated

from legocli.config.check import Bounds, FieldError, NonNegative, Positive, Probability, check_section
from legocli.errors import ConfigError


@dataclass(frozen=True)
class FaultConfig:
    """Faults injected into a run (``--faults PROFILE``); all off by default.

    Attributes:
        profile: [name] the profile's name (see :data:`FAULT_PROFILES`); a label, ``--faults`` sets the values.
        wheel_friction_scale_min: [factor] least factor the wheels' friction is multiplied by (slip).
        wheel_friction_scale_max: [factor] greatest factor the wheels' friction is multiplied by (1: no slip).
        wheel_friction_change_interval_s: mean time between friction changes (0: never).
        pose_noise_xy_m: extra Gaussian noise of the pose sensor's position.
        pose_noise_yaw_rad: extra Gaussian noise of the pose sensor's heading.
        pose_bias_xy_m: size of a constant bias of the pose sensor's position.
        pose_bias_yaw_rad: size of a constant bias of the pose sensor's heading.
        camera_noise_sigma: [gray levels] Gaussian noise of the camera images.
        depth_noise_m: Gaussian noise of the depth images.
        blur_kernel_px: odd size of the blur applied to images (1: none).
        light_colour_range: [fraction] relative change of the light's colour per look (0: none).
        light_gradient: [fraction] strength of an uneven lighting gradient across the image, below 1.
        grasp_slip_per_s: probability per second of carrying that the grasp slips, below 1.
        nudge_per_s: rate of nudges of any loose brick in the world, per second of mission time.
        nudge_distance_m: how far a nudge pushes the brick at most (drawn from a quarter of it to all of it).
        nudge_yaw_rad: how far a nudge turns the brick at most (drawn uniformly up to it, either way).
        early_release_per_s: rate at which the gripper lets go early, per second that the carried
            brick spends within ``early_release_zone_m`` of a basket's centre.
        early_release_zone_m: radius of that zone around each basket.
        early_release_push_mps: the dropped brick gets a horizontal push of up to this, in any
            direction (the fingers parting unevenly).
        camera_dropout_per_s: rate of camera outages (every frame lost while one lasts).
        camera_dropout_s: mean length of an outage (drawn from 0.5 to 1.5 times this).
    """

    profile: str = "none"
    wheel_friction_scale_min: Positive = 1.0
    wheel_friction_scale_max: Positive = 1.0
    wheel_friction_change_interval_s: NonNegative = 0.0
    pose_noise_xy_m: NonNegative = 0.0
    pose_noise_yaw_rad: NonNegative = 0.0
    pose_bias_xy_m: NonNegative = 0.0
    pose_bias_yaw_rad: NonNegative = 0.0
    camera_noise_sigma: NonNegative = 0.0
    depth_noise_m: NonNegative = 0.0
    blur_kernel_px: Annotated[int, Bounds(ge=1, odd=True)] = 1
    light_colour_range: NonNegative = 0.0
    light_gradient: Probability = 0.0
    grasp_slip_per_s: Probability = 0.0
    nudge_per_s: NonNegative = 0.0
    nudge_distance_m: NonNegative = 0.0
    nudge_yaw_rad: NonNegative = 0.0
    early_release_per_s: NonNegative = 0.0
    early_release_zone_m: NonNegative = 0.0
    early_release_push_mps: NonNegative = 0.0
    camera_dropout_per_s: NonNegative = 0.0
    camera_dropout_s: NonNegative = 0.0

    def __post_init__(self) -> None:
        check_section(self, "faults")
        if not self.wheel_friction_scale_min <= self.wheel_friction_scale_max:
            raise FieldError(
                "faults.wheel_friction_scale_min",
                self.wheel_friction_scale_min,
                f"a number <= faults.wheel_friction_scale_max = {self.wheel_friction_scale_max:g}",
                ("faults.wheel_friction_scale_min", "faults.wheel_friction_scale_max"),
            )

    @property
    def enabled(self) -> bool:
        """Whether this profile injects anything."""
        return self != FaultConfig(profile=self.profile)


FAULT_PROFILES: dict[str, FaultConfig] = {
    "none": FaultConfig(),
    # A robot having a bad day: wheel friction dropping to 60 % at random every ~10 s, a pose sensor
    # with twice the noise and a 1 cm / 10 mrad bias, noisy, slightly blurred images under changing
    # light, a grasp that slips 0.2 % of the carrying seconds, a loose brick nudged by up to 2 cm
    # every ~250 s, an early release near a basket now and then, and a camera
    # outage of ~1 s every ~100 s.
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
        nudge_per_s=0.004,
        nudge_distance_m=0.02,
        nudge_yaw_rad=0.2,
        early_release_per_s=0.03,
        early_release_zone_m=0.5,
        early_release_push_mps=1.0,
        camera_dropout_per_s=0.01,
        camera_dropout_s=1.0,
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
        nudge_per_s=0.01,
        nudge_distance_m=0.04,
        nudge_yaw_rad=0.4,
        early_release_per_s=0.1,
        early_release_zone_m=0.5,
        early_release_push_mps=1.5,
        camera_dropout_per_s=0.03,
        camera_dropout_s=2.0,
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
