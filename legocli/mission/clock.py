"""The one loop that owns time: control steps over a scene, counted in integer physics steps.

It also keeps the mission's time budget: past ``mission.max_mission_time_s`` of simulated time or
``mission.max_wall_time_s`` of wall-clock time, the next step raises :class:`MissionTimeout`
instead of stepping, wherever the mission is (driving, holding, moving the arm). The episode catches
it at its top level, records the reason and writes its outputs as for any unfinished run.
"""

from __future__ import annotations

import time
from collections.abc import Callable

from legocli.config import Config
from legocli.control.averaging import mean_pose
from legocli.control.diffdrive import rate_limit, wheel_speeds
from legocli.control.estimator import PoseEstimate, PoseEstimator
from legocli.sim.scene import Scene
from legocli.sim.sensors import PoseSensor

RELOCALIZE_SETTLE_S = 0.25
"""Standing still, the first this long after braking runs every physics step (the base and the arm
settle on their soft contacts); the rest of a re-localization is steady. Settling at 60 Hz physics
too (tried) left assignment 3's localization errors larger: median 1.68 mm and max 4.46 mm against
1.25 and 3.29 (greedy, seeds 2720-2725)."""


class MissionTimeout(Exception):
    """The mission used up its time budget; the message says which limit, e.g.
    ``mission time limit of 1200 s (simulated) reached``."""


class ControlLoop:
    """Steps physics at the control rate and keeps the pose estimate up to date.

    Every control step: limit the commanded body twist's rate of change (the base's acceleration
    limits, which also keep the wheels from slipping), apply it as wheel speeds, step physics
    ``steps_per_control`` times, integrate odometry, blend in one pose-sensor reading. Hooks
    (``on_step``) let a recorder sample the state without the loop knowing about traces.
    """

    def __init__(self, cfg: Config, scene: Scene, sensor: PoseSensor, initial: PoseEstimate) -> None:
        self.cfg = cfg
        self.scene = scene
        self.robot = scene.robot
        self.sensor = sensor
        self.steps_per_control = cfg.sim.steps_per_control
        self.control_dt_s = cfg.sim.control_dt_s
        base = cfg.base
        self._dv = base.max_accel_mps2 * self.control_dt_s
        self._dw = base.max_angular_accel_radps2 * self.control_dt_s
        self.twist = (0.0, 0.0)
        self._braked = False
        self.estimator = PoseEstimator(initial, base.wheel_radius_m, base.wheel_separation_m, base.estimator_gain)
        self.estimator.predict(*self.robot.wheel_angles())
        self.mission_start_step = scene.steps
        self._physics_dt_s = cfg.sim.physics_dt_s
        self.steady_stride = cfg.sim.steady_stride
        self.turn_stride = cfg.sim.turn_stride
        self.steady_periods = cfg.sim.steady_periods
        """Control periods one control step of a steady phase may span (``sim.steady_periods``)."""
        self.stride_allowed: Callable[[], bool] = lambda: True
        """The physics' say whether a steady phase may take long steps now (the rig sets it: not
        while the fingers squeeze a brick, whose soft contacts need the short step)."""
        self.on_step: list[Callable[[ControlLoop], None]] = []
        self._last_readings: list[tuple[float, float, float]] = [(initial.x_m, initial.y_m, initial.yaw_rad)]
        """The pose readings of the last control step, one per period it spanned."""
        self.max_mission_time_s = cfg.mission.max_mission_time_s
        self.max_wall_time_s = cfg.mission.max_wall_time_s
        self._wall_start_s = time.perf_counter()

    @property
    def mission_time_s(self) -> float:
        """Simulated time since the mission started, seconds."""
        return (self.scene.steps - self.mission_start_step) * self._physics_dt_s

    @property
    def pose(self) -> PoseEstimate:
        """The current pose estimate (never ground truth)."""
        return self.estimator.pose

    def check_budget(self) -> None:
        """Raise :class:`MissionTimeout` when the mission has used up its simulated or wall-clock time.

        Called before every control step; a mission loop that may decide without stepping calls it
        too. Reading the wall clock never changes what is simulated, so within the budget a run is
        the same whatever the machine.
        """
        if self.mission_time_s >= self.max_mission_time_s:
            raise MissionTimeout(f"mission time limit of {self.max_mission_time_s:g} s (simulated) reached")
        if time.perf_counter() - self._wall_start_s >= self.max_wall_time_s:
            raise MissionTimeout(
                f"wall-clock limit of {self.max_wall_time_s:g} s reached after {self.mission_time_s:.2f} s simulated"
            )

    def step(self, v_mps: float, omega_radps: float, steady: int = 0) -> int:
        """One control step commanding a body twist (acceleration-limited); returns the control
        periods it advanced.

        ``steady``: for how many control periods from now on the caller's motion stays steady
        (cruising, a free arm motion, standing still; 0 when it is not, ``True`` counts as 1). A
        steady step is integrated with longer physics steps (``sim.steady_stride``); with
        :attr:`steady_periods` steady periods ahead it spans that many, the command held over
        them, as a slower controller would (``sim.steady_periods``: the drive asks for it while
        cruising, a re-localization while standing, the arm never, as its grasps need every
        period). The pose sensor is still read and blended once per period (its readings taken at
        the step's end, kept in :attr:`_last_readings`).

        Raises:
            MissionTimeout: before stepping, when the time budget is used up (:meth:`check_budget`).
        """
        return self._steady_step(v_mps, omega_radps, steady, self.steady_stride)

    def turn_step(self, omega_radps: float, steady_ahead: int) -> int:
        """One control step of a turn on the spot, as :meth:`step` with ``steady=steady_ahead``
        (0 in the turn's ramps), its steady part integrated at ``sim.turn_stride``: a turn on the
        spot is open loop in time, and the wheels roll the same at longer steps."""
        return self._steady_step(0.0, omega_radps, steady_ahead, self.turn_stride)

    def _steady_step(self, v_mps: float, omega_radps: float, steady: int, steady_stride: int) -> int:
        self.check_budget()
        periods, stride = 1, 1
        if steady and self.stride_allowed():  # asked once: the rig's answer reads the grip
            if steady >= self.steady_periods > 1:
                periods = self.steady_periods
            stride = min(steady_stride, self.steps_per_control * periods)
        self._advance(v_mps, omega_radps, periods, stride)
        return periods

    def _advance(self, v_mps: float, omega_radps: float, periods: int, stride: int) -> None:
        """Command the twist (rate-limited over ``periods``), step physics ``periods`` control
        periods at ``stride``, then odometry, one pose reading per period and the hooks."""
        robot, estimator, twist = self.robot, self.estimator, self.twist
        v = rate_limit(twist[0], v_mps, self._dv * periods)
        w = rate_limit(twist[1], omega_radps, self._dw * periods)
        if v == 0.0 and w == 0.0:
            if not self._braked:
                robot.brake()
                self._braked = True
        else:
            base = self.cfg.base
            robot.set_wheel_speeds(*wheel_speeds(v, w, base.wheel_radius_m, base.wheel_separation_m))
            self._braked = False
        self.twist = (v, w)
        self.scene.step(self.steps_per_control * periods, stride)
        estimator.predict(*robot.wheel_angles())
        # One reading per period, each blended as it comes (the sensor never sees the estimate).
        read, correct = self.sensor.read, estimator.correct
        self._last_readings = readings = []
        for _ in range(periods):
            reading = read()
            correct(*reading)
            readings.append(reading)
        for hook in self.on_step:
            hook(self)

    def hold(self, duration_s: float) -> None:
        """Stand still (commanding zero twist) for ``duration_s``."""
        for _ in range(round(duration_s / self.control_dt_s)):
            self.step(0.0, 0.0)

    def stop(self) -> None:
        """Command zero twist until the acceleration limits have brought the base to rest."""
        while self.twist != (0.0, 0.0):
            self.step(0.0, 0.0)

    def relocalize(self, duration_s: float) -> PoseEstimate:
        """Stand still and replace the estimate by the mean of the pose readings meanwhile.

        Standing still, odometry adds nothing, and averaging n readings shrinks the sensor noise by
        sqrt(n): with sigma 0.01 and 1 s at 60 Hz, about 1.3 mm and 1.3 mrad — what the upper camera's
        0.9 m lever arm needs for millimetre localization. Once settled, standing is steady: control
        steps span ``sim.steady_periods`` periods, one reading still taken every period, the physics
        at ``sim.steady_stride``. Not at 30 Hz physics: the braked base creeps (measured on the robot
        alone: about 1 mm and 5 mrad a second), and assignment 1's localization errors doubled (median 2.9 mm, not 1.3).
        """
        self.stop()
        readings: list[tuple[float, float, float]] = []
        settle = round(RELOCALIZE_SETTLE_S / self.control_dt_s)
        total = max(1, round(duration_s / self.control_dt_s))
        while len(readings) < total:
            k = len(readings)
            self.step(0.0, 0.0, steady=0 if k < settle else total - k)
            readings.extend(self._last_readings)
        self.estimator.reset(*mean_pose(readings))
        return self.pose
