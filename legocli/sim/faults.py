"""Fault injection: the simulator's side of ``--faults`` (see ``config.FaultConfig`` and its profiles).

A :class:`FaultInjector` perturbs one run's robot: it changes the drive wheels' friction at random
times (wheel slip), biases and adds noise to pose-sensor readings and degrades camera images (noise,
blur, lighting). The faults of the world around it (nudged bricks, slips, early releases, camera
outages) come at random times from :class:`legocli.sim.fault_schedule.FaultScheduler`, which owns
an injector. It is the world misbehaving, so it may read ground truth; the robot only ever sees the
consequences.

Every random draw comes from the generator passed in, split into one independent stream per kind
of fault, so the same seed and profile give the same faults, and turning one kind of fault up or
down does not move the others. A profile that turns a kind off draws nothing for it. Every fault
injected is recorded as an :class:`InjectedFault` in :attr:`FaultInjector.records`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from legocli.config import FaultConfig
from legocli.sim import camera_noise as noise
from legocli.sim.robot import SimRobot
from legocli.sim.scene import Scene

FAULT_KINDS = (
    "wheel_friction",
    "pose_bias",
    "camera",
    "grasp_slip",
    "brick_nudge",
    "early_release",
    "camera_dropout",
)
"""Values of :attr:`InjectedFault.kind` (the last four come from :mod:`legocli.sim.fault_schedule`)."""
NUDGE_DIRECTIONS = 8
"""Directions tried (from the drawn one, in steps of 45 degrees) for a nudge that overlaps nothing."""
_POSE_BLOCK = 4096


@dataclass(frozen=True)
class InjectedFault:
    """One fault the injector caused.

    Attributes:
        time_s: mission time of the control step it happened at (or the last one before), seconds.
        kind: one of :data:`FAULT_KINDS`.
        detail: what exactly, in words and numbers.
    """

    time_s: float
    kind: str
    detail: str

    def to_dict(self) -> dict:
        """JSON-ready form for summary.json and the trace."""
        return {"time_s": self.time_s, "kind": self.kind, "detail": self.detail}


class FaultInjector:
    """The faults of one run.

    Args:
        scene: the scene (its bricks, and baskets when there are some, for nudges).
        robot: the robot (its wheels).
        faults: what to inject.
        rng: the run's fault generator; only this injector should draw from it.
    """

    def __init__(
        self,
        scene: Scene,
        robot: SimRobot,
        faults: FaultConfig,
        rng: np.random.Generator,
    ) -> None:
        self.scene = scene
        self.robot = robot
        self.faults = faults
        self.records: list[InjectedFault] = []
        self.time_s = 0.0
        # One stream per kind (the last three, once for slips, nudges and early releases, stay unused:
        # spawning them keeps the later streams where they were).
        self._wheel_rng, self._pose_rng, self._camera_rng = rng.spawn(6)[:3]
        c = robot.client
        self._wheel_friction = [pb.getDynamicsInfo(robot.body, j, physicsClientId=c)[1] for j in robot.wheels]
        self._next_friction_change_s = self._draw_friction_interval()
        self._pose_bias = self._draw_pose_bias()
        sigma_xy_m, sigma_yaw_rad = faults.pose_noise_xy_m, faults.pose_noise_yaw_rad
        self._pose_sigma = np.array([sigma_xy_m, sigma_xy_m, sigma_yaw_rad])
        self._pose_noise = np.zeros((0, 3))
        self._pose_next = 0

    # --- records ------------------------------------------------------------------------------
    def _record(self, kind: str, detail: str) -> None:
        self.records.append(InjectedFault(round(self.time_s, 6), kind, detail))

    def summary(self) -> list[dict]:
        """Every injected fault, JSON-ready, in the order they happened."""
        return [r.to_dict() for r in self.records]

    def counts(self) -> dict[str, int]:
        """How many faults of each kind were injected (every kind listed, zeros included)."""
        out = dict.fromkeys(FAULT_KINDS, 0)
        for r in self.records:
            out[r.kind] += 1
        return out

    # --- every control step --------------------------------------------------------------------
    def on_control_step(self, time_s: float) -> None:
        """Advance the faults to mission time ``time_s``: wheel friction changes.

        Call once per control step (e.g. from ``ControlLoop.on_step``) with the mission time.
        """
        self.time_s = time_s
        while time_s >= self._next_friction_change_s:
            self._change_wheel_friction()
            self._next_friction_change_s += self._draw_friction_interval()

    def _draw_friction_interval(self) -> float:
        f = self.faults
        constant = f.wheel_friction_scale_min == f.wheel_friction_scale_max == 1
        if f.wheel_friction_change_interval_s <= 0 or constant:
            return math.inf
        return float(self._wheel_rng.exponential(f.wheel_friction_change_interval_s))

    def _change_wheel_friction(self) -> None:
        f, robot = self.faults, self.robot
        low, high = f.wheel_friction_scale_min, f.wheel_friction_scale_max
        scales = self._wheel_rng.uniform(low, high, size=len(robot.wheels))
        for joint, nominal, scale in zip(robot.wheels, self._wheel_friction, scales, strict=True):
            friction = nominal * float(scale)
            pb.changeDynamics(robot.body, joint, lateralFriction=friction, physicsClientId=robot.client)
        self._record("wheel_friction", f"wheel friction x{scales[0]:.3f} left, x{scales[1]:.3f} right")

    # --- pose sensor ---------------------------------------------------------------------------
    def _draw_pose_bias(self) -> tuple[float, float, float]:
        f = self.faults
        if f.pose_bias_xy_m == 0 and f.pose_bias_yaw_rad == 0:
            return (0.0, 0.0, 0.0)
        direction = float(self._pose_rng.uniform(-math.pi, math.pi))
        sign = 1.0 if self._pose_rng.random() < 0.5 else -1.0
        r = f.pose_bias_xy_m
        bias = (r * math.cos(direction), r * math.sin(direction), sign * f.pose_bias_yaw_rad)
        x, y, yaw = bias
        self._record("pose_bias", f"pose sensor bias ({x:+.4f} m, {y:+.4f} m, {yaw:+.4f} rad)")
        return bias

    def perturb_pose_reading(self, x_m: float, y_m: float, yaw_rad: float) -> tuple[float, float, float]:
        """A pose-sensor reading with the run's bias and the extra noise added.

        Args:
            x_m, y_m, yaw_rad: the reading of the (already noisy) pose sensor, world frame.

        Returns:
            The faulty reading (yaw not wrapped, like the sensor's own).
        """
        bx, by, byaw = self._pose_bias
        if not self._pose_sigma.any():
            return x_m + bx, y_m + by, yaw_rad + byaw
        if self._pose_next >= len(self._pose_noise):
            self._pose_noise = self._pose_rng.normal(size=(_POSE_BLOCK, 3)) * self._pose_sigma
            self._pose_next = 0
        n = self._pose_noise[self._pose_next]
        self._pose_next += 1
        return x_m + bx + float(n[0]), y_m + by + float(n[1]), yaw_rad + byaw + float(n[2])

    def wrap_pose_sensor(self, sensor) -> FaultyPoseSensor:
        """``sensor`` (anything with ``read() -> (x, y, yaw)``) with this injector's pose faults."""
        return FaultyPoseSensor(sensor, self)

    # --- cameras -------------------------------------------------------------------------------
    def perturb_image(self, rgb: np.ndarray, depth_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One camera image as a faulty camera delivers it: new lighting, blur, then sensor noise.

        Args:
            rgb: uint8 (H, W, 3) image.
            depth_m: float32 (H, W) depth along the optical axis, metres.

        Returns:
            New ``(rgb, depth_m)`` arrays (the inputs are not modified); the inputs themselves when
            the profile has no camera faults.
        """
        f = self.faults
        lit = f.light_colour_range > 0 or f.light_gradient > 0
        if not (lit or f.blur_kernel_px > 1 or f.camera_noise_sigma > 0 or f.depth_noise_m > 0):
            return rgb, depth_m
        rng = self._camera_rng
        lighting = noise.sample_lighting(rng, f.light_colour_range, f.light_gradient) if lit else noise.Lighting()
        out = noise.relight(rgb, lighting) if lit else rgb
        out = noise.blur(out, f.blur_kernel_px)
        out = noise.add_intensity_noise(out, f.camera_noise_sigma, rng)
        depth = noise.add_depth_noise(depth_m, f.depth_noise_m, rng)
        r, g, b = lighting.gain_rgb
        self._record(
            "camera",
            f"{rgb.shape[1]}x{rgb.shape[0]} image: light gain ({r:.3f}, {g:.3f}, {b:.3f}), gradient "
            f"{lighting.gradient:.3f} towards {lighting.direction_rad:+.2f} rad, blur {f.blur_kernel_px} px, "
            f"noise {f.camera_noise_sigma:g} levels, depth noise {f.depth_noise_m:g} m",
        )
        return out, depth

    # --- bricks --------------------------------------------------------------------------------
    def brick_name(self, body: int) -> str:
        scene = self.scene
        if body in scene.brick_bodies:
            index = scene.brick_bodies.index(body)
            return f"brick {index} (class {scene.brick_classes[index]})"
        return f"body {body}"


class FaultyPoseSensor:
    """A pose sensor whose readings go through :meth:`FaultInjector.perturb_pose_reading`."""

    def __init__(self, sensor, injector: FaultInjector) -> None:
        self._sensor = sensor
        self._injector = injector

    def read(self) -> tuple[float, float, float]:
        """One faulty reading (x_m, y_m, yaw_rad)."""
        return self._injector.perturb_pose_reading(*self._sensor.read())
