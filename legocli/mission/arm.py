"""Moving the UR5: Pinocchio IK for poses, cubic joint trajectories at the control rate (report ch. 3).

Every motion is one rest-to-rest cubic per joint (position and velocity imposed at both ends),
its duration the shortest that keeps every joint within the configured speed and acceleration
limits. Samples are sent to PyBullet's joint motors with velocity feed-forward; the measured
tracking error is recorded.
"""

from __future__ import annotations

import math

import numpy as np

from legocli.config import ArmConfig
from legocli.kinematics.ik import IKOptions, IKResult, solve_ik, top_down_rotation
from legocli.kinematics.model import ArmModel
from legocli.kinematics.names import CARRY_Q_RAD
from legocli.mission.clock import ControlLoop
from legocli.planning.cubic import CubicSegment, min_duration_s

GRIPPER_MAX_OPENING_M = 0.085


class ArmDriver:
    """Commands the arm and the gripper through the control loop (the base stands still meanwhile)."""

    def __init__(self, loop: ControlLoop, cfg: ArmConfig, rng: np.random.Generator, model: ArmModel | None = None):
        self.loop = loop
        self.robot = loop.robot
        self.cfg = cfg
        self.rng = rng
        self.model = model or ArmModel.from_urdf()
        self.q = np.array(CARRY_Q_RAD, dtype=float)
        self.opening_m = GRIPPER_MAX_OPENING_M
        self.max_tracking_error_rad = 0.0
        self.ik_options = IKOptions(restarts=cfg.ik_restarts)

    # --- joint space ------------------------------------------------------------------------
    def move_joints(self, q_goal, free: bool = False) -> float:
        """Follow a cubic from the current commanded configuration to ``q_goal``; returns its duration.

        ``free``: the motion is through free space (nothing is grasped or pushed on the way), so
        the control loop may integrate it with longer physics steps (``ControlLoop.step(steady=True)``).
        """
        q_goal = np.asarray(q_goal, dtype=float)
        cfg = self.cfg
        duration = min_duration_s(
            self.q, q_goal, cfg.joint_speed_limit_radps, cfg.joint_accel_limit_radps2, cfg.min_segment_s
        )
        seg = CubicSegment.fit(self.q, q_goal, duration)
        dt = self.loop.control_dt_s
        n = max(1, math.ceil(duration / dt - 1e-9))
        # The whole reference at once (the same elementwise operations as one time at a time).
        times = np.minimum(np.arange(1, n + 1) * dt, duration)
        q_refs, qd_refs = seg.position(times), seg.velocity(times).tolist()
        for k in range(n):
            q_ref = q_refs[k]
            self.robot.command_arm(q_ref, self.opening_m, qd_refs[k])
            self.loop.step(0.0, 0.0, steady=free)
            err = float(np.abs(self.robot.arm_angles() - q_ref).max())
            self.max_tracking_error_rad = max(self.max_tracking_error_rad, err)
        self.q = q_goal
        return n * dt

    def carry(self, free: bool = False) -> float:
        """Back to the carry pose (folded over the base, out of the cameras' view); ``free`` as in
        :meth:`move_joints`."""
        return self.move_joints(CARRY_Q_RAD, free)

    # --- task space ---------------------------------------------------------------------------
    def solve(self, T_base_tcp: np.ndarray) -> IKResult:
        """IK for the tool centre point, seeded from the current configuration."""
        return solve_ik(self.model, T_base_tcp, self.q, self.rng, options=self.ik_options)

    def move_tcp(self, position_base_m, yaw_base_rad: float, free: bool = False) -> IKResult:
        """Put the TCP at a base-frame position with the gripper pointing down at a yaw.

        The gripper is symmetric under a half turn, so of ``yaw`` and ``yaw + pi`` the one nearer
        the current wrist is tried first. Returns the IK result; the arm moves only on success.
        ``free`` as in :meth:`move_joints`.
        """
        current = self.model.fk(self.q)
        current_yaw = math.atan2(current[1, 0], current[0, 0])
        candidates = sorted(
            (yaw_base_rad, yaw_base_rad + math.pi),
            key=lambda y: abs(math.remainder(y - current_yaw, 2 * math.pi)),
        )
        result = None
        for yaw in candidates:
            T = np.eye(4)
            T[:3, :3] = top_down_rotation(yaw)
            T[:3, 3] = position_base_m
            result = self.solve(T)
            if result.success:
                self.move_joints(result.q, free)
                return result
        return result

    def hold(self, steps: int) -> None:
        """Keep the current arm and gripper command for ``steps`` control steps."""
        for _ in range(steps):
            self.robot.command_arm(self.q, self.opening_m)
            self.loop.step(0.0, 0.0)

    # --- gripper --------------------------------------------------------------------------------
    def set_gripper(self, opening_m: float) -> float:
        """Open or close the fingers to ``opening_m`` (clamped to 0-85 mm) over the gripper time."""
        target = min(GRIPPER_MAX_OPENING_M, max(0.0, opening_m))
        start = self.opening_m
        n = max(1, round(self.cfg.gripper_time_s / self.loop.control_dt_s))
        for k in range(1, n + 1):
            self.opening_m = start + (target - start) * k / n
            self.robot.command_arm(self.q, self.opening_m)
            self.loop.step(0.0, 0.0)
        return n * self.loop.control_dt_s
