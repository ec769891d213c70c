"""Driving the base from its estimated pose to a goal pose: turn, drive with Lyapunov, turn."""

from __future__ import annotations

import math
from dataclasses import dataclass

from legocli.config import BaseConfig
from legocli.control.diffdrive import saturate_twist
from legocli.control.lyapunov import lyapunov_command
from legocli.geometry.angles import angle_diff
from legocli.mission.clock import ControlLoop
from legocli.planning.turn_drive_turn import Turn, heading_to, plan_drive, plan_turn


@dataclass(frozen=True)
class DriveReport:
    """What one move did: simulated duration and distance planned."""

    duration_s: float
    distance_m: float


class MotionInterrupted(Exception):
    """A move was stopped early because :attr:`BaseDriver.should_stop` said so (e.g. a lost brick)."""


class BaseDriver:
    """Executes turn-drive-turn moves on a control loop (report ch. 4).

    ``should_stop``, when set, is asked every control step of a move; when it answers True the base
    brakes and :class:`MotionInterrupted` is raised, so the mission can react at once.
    """

    def __init__(self, loop: ControlLoop, base: BaseConfig) -> None:
        self.loop = loop
        self.base = base
        self.should_stop = None

    def _check(self) -> None:
        if self.should_stop is not None and self.should_stop():
            self.loop.stop()
            raise MotionInterrupted()

    def reverse(self, distance_m: float, speed_mps: float = 0.25) -> None:
        """Back up straight by ``distance_m`` (open loop in time, acceleration-limited)."""
        ramp_s = speed_mps / self.base.max_accel_mps2
        n = round((distance_m / speed_mps) / self.loop.control_dt_s)
        for _ in range(max(0, n - round(ramp_s / self.loop.control_dt_s))):
            self.loop.step(-speed_mps, 0.0)
        self.loop.stop()

    def _turn(self, turn: Turn) -> None:
        # Acceleration ramps are symmetric, so the angle lost ramping up is regained ramping down
        # (plan_turn sees to it) and t = angle / omega stays exact.
        dt = self.loop.control_dt_s
        n = round(turn.duration_s / dt)
        # The turn's ramp down is the stop() after the loop: steady up to its last step.
        first, last = _steady_window(n, abs(turn.omega_radps) / self.base.max_angular_accel_radps2, dt, False)
        k = 0
        while k < n:
            self._check()
            k += self.loop.turn_step(turn.omega_radps, _steady_ahead(k, first, last))
        self.loop.stop()

    def turn_to(self, yaw_rad: float, turn_rate_radps: float) -> None:
        """Open-loop-in-time rotation on the spot, planned from the current estimate."""
        self._turn(plan_turn(self.loop.pose.yaw_rad, yaw_rad, turn_rate_radps, self.base.max_angular_accel_radps2))

    def drive_to(self, x_m: float, y_m: float) -> float:
        """Straight drive at constant speed with the Lyapunov correction; returns planned distance."""
        p = self.loop.pose
        drive = plan_drive(p.x_m, p.y_m, x_m, y_m, self.base.drive_speed_mps, self.base.max_accel_mps2)
        n = round(drive.duration_s / self.loop.control_dt_s)
        dt = self.loop.control_dt_s
        first, last = _steady_window(n, drive.peak_speed_mps / self.base.max_accel_mps2, dt, True)
        k = 0
        while k < n:
            self._check()
            x_ref, y_ref, yaw_ref, v_ref = drive.reference((k + 1) * dt)
            est = self.loop.pose
            v, w = lyapunov_command(
                est.x_m,
                est.y_m,
                est.yaw_rad,
                x_ref,
                y_ref,
                yaw_ref,
                v_ref,
                0.0,
                self.base.lyapunov_kp,
                self.base.lyapunov_ktheta,
            )
            v, w = saturate_twist(v, w, self.base.max_speed_mps, self.base.max_turn_rate_radps)
            k += self.loop.step(v, w, steady=_steady_ahead(k, first, last))
        return drive.distance_m

    def arrive(self, x_m: float, y_m: float, yaw_rad: float) -> int:
        """Re-localize at the goal and correct the heading until within tolerance.

        Returns:
            The number of corrections made (at most ``base.max_arrival_corrections``).
        """
        corrections = 0
        while corrections < self.base.max_arrival_corrections:
            est = self.loop.relocalize(self.base.arrival_check_time_s)
            if abs(angle_diff(yaw_rad, est.yaw_rad)) <= self.base.arrival_yaw_tolerance_rad:
                break
            self.turn_to(yaw_rad, self.base.turn_rate_final_radps)
            corrections += 1
        return corrections

    def move_to(self, x_m: float, y_m: float, yaw_rad: float) -> DriveReport:
        """Turn towards the goal, drive to it, turn to the final heading (each from the estimate)."""
        t0 = self.loop.mission_time_s
        p = self.loop.pose
        distance = 0.0
        if (x_m - p.x_m) ** 2 + (y_m - p.y_m) ** 2 > 1e-6:
            self.turn_to(heading_to(p.x_m, p.y_m, x_m, y_m), self.base.turn_rate_first_radps)
            distance = self.drive_to(x_m, y_m)
        self.turn_to(yaw_rad, self.base.turn_rate_final_radps)
        self.loop.stop()
        return DriveReport(self.loop.mission_time_s - t0, distance)


def _steady_window(n: int, ramp_s: float, dt_s: float, ramps_down: bool) -> tuple[int, int]:
    """Control steps ``[first, last)`` of an n-step motion command that lie between its ramps.

    The rate limits ramp the twist up over ``ramp_s`` at the start; with ``ramps_down`` the
    command itself ramps it down over as long at its end (the drive's trapezoid). Between the two
    the command is steady and physics may take longer steps (``ControlLoop.step(steady=True)``):
    measured on assignment 2, stop, heading, grasp and localization errors stay as they were, while
    running every step at 60 Hz doubles the stop errors (the ramps are where the contacts need it).
    """
    ramp = math.ceil(ramp_s / dt_s)
    return ramp, n - ramp if ramps_down else n


def _steady_ahead(k: int, first: int, last: int) -> int:
    """Control steps from step ``k`` on that lie in the steady window ``[first, last)`` (0 outside it)."""
    return last - k if first <= k < last else 0
