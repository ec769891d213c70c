"""The one loop that owns time: control steps over a scene, counted in integer physics steps."""

from __future__ import annotations

from collections.abc import Callable

from legocli.config import Config
from legocli.control.estimator import PoseEstimate, PoseEstimator
from legocli.sim.scene import Scene
from legocli.sim.sensors import PoseSensor


class ControlLoop:
    """Steps physics at the control rate and keeps the pose estimate up to date.

    Every control step: apply the commanded wheel speeds, step physics ``steps_per_control``
    times, integrate odometry, blend in one pose-sensor reading. Hooks (``on_step``) let a recorder
    sample the state without the loop knowing about traces.
    """

    def __init__(self, cfg: Config, scene: Scene, sensor: PoseSensor, initial: PoseEstimate) -> None:
        self.cfg = cfg
        self.scene = scene
        self.robot = scene.robot
        self.sensor = sensor
        self.steps_per_control = cfg.sim.steps_per_control
        self.control_dt_s = cfg.sim.control_dt_s
        self.estimator = PoseEstimator(
            initial, cfg.base.wheel_radius_m, cfg.base.wheel_separation_m, cfg.base.estimator_gain
        )
        self.estimator.predict(*self.robot.wheel_angles())
        self.mission_start_step = scene.steps
        self.on_step: list[Callable[[ControlLoop], None]] = []

    @property
    def mission_time_s(self) -> float:
        """Simulated time since the mission started, seconds."""
        return (self.scene.steps - self.mission_start_step) * self.cfg.sim.physics_dt_s

    @property
    def pose(self) -> PoseEstimate:
        """The current pose estimate (never ground truth)."""
        return self.estimator.pose

    def step(self, left_radps: float, right_radps: float) -> None:
        """One control step with the given wheel speed targets."""
        self.robot.set_wheel_speeds(left_radps, right_radps)
        self.scene.step(self.steps_per_control)
        self.estimator.predict(*self.robot.wheel_angles())
        self.estimator.correct(*self.sensor.read())
        for hook in self.on_step:
            hook(self)

    def hold(self, duration_s: float) -> None:
        """Stand still (wheels braked by their velocity motors) for ``duration_s``."""
        for _ in range(round(duration_s / self.control_dt_s)):
            self.step(0.0, 0.0)
