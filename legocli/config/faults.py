"""Injected faults: the ``faults`` section of the configuration and the named profiles of ``--faults``.

Profiles (:data:`FAULT_PROFILES`): ``none`` (the default) injects nothing; ``default`` is a robot
having a bad day: wheel friction dropping to as low as 60 % at random about every 10 s (slip), a
pose sensor with extra noise of 1 cm / 10 mrad and a bias of up to 1 cm / 10 mrad, camera images
with noise (3 gray levels, 0.5 mm of depth), a 3-pixel blur, light colour changing by up to 20 % and
a 30 % lighting gradient, a grasp that slips with probability 0.2 % per second of carrying (a few %
of the bricks), one approach in five nudging its brick by up to 2 cm and 0.2 rad, and one drop in ten
released early, 0.25 m from the basket's centre, so the brick lands on the floor beside it; ``harsh``
doubles most of that, for testing the recovery.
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
        nudge_probability: [probability] that the target brick is nudged during the approach, below 1.
        nudge_distance_m: how far a nudge pushes the brick.
        nudge_yaw_rad: how far a nudge turns the brick.
        early_release_probability: [probability] that the gripper opens early on its way over a basket,
            so the brick falls beside it (the drop check must notice), below 1.
        early_release_distance_m: how far from the basket's centre it then opens.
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
    nudge_probability: Probability = 0.0
    nudge_distance_m: NonNegative = 0.0
    nudge_yaw_rad: NonNegative = 0.0
    early_release_probability: Probability = 0.0
    early_release_distance_m: NonNegative = 0.0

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
