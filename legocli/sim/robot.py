"""The robot in PyBullet: loading the URDF, wheel motors, arm motors, link and camera poses.

Ground-truth reads (``true_base_pose``) exist for the pose sensor and for scoring; mission logic
never decides from them directly.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb

from legocli.config import BaseConfig
from legocli.formats.urdf_frames import fixed_transform, rigid_ancestor
from legocli.geometry.transforms import quat_from_yaw, quat_to_matrix, se3
from legocli.kinematics.names import ARM_JOINT_NAMES as ARM_JOINTS
from legocli.kinematics.names import FINGER_JOINT_NAMES as FINGER_JOINTS
from legocli.kinematics.names import WHEEL_JOINT_NAMES as WHEEL_JOINTS
from legocli.sim.bodies import T_world_frame, com_to_link
from legocli.sim.quiet import native_output_silenced

FINGER_SQUEEZE_FORCE_N = 20.0
MOTOR_POSITION_GAIN = 0.5
MOTOR_VELOCITY_GAIN = 1.0
"""PyBullet position-motor gains of the arm's and the fingers' joints (every command uses them)."""


class SimRobot:
    """Handle on the robot body in one PyBullet client.

    Args:
        client: PyBullet client id.
        urdf_path: the robot URDF (the same file Pinocchio loads).
        x_m, y_m, yaw_rad: initial pose of ``base_link`` (a frame on the ground).
        base: wheel torque limit and geometry.
        cache_reads: the joint states and the base's pose are read once and kept until
            :meth:`physics_stepped` (the scene that steps the robot calls it after every step),
            however many sensors ask; False reads them at every call.
    """

    def __init__(
        self,
        client: int,
        urdf_path: str,
        x_m: float,
        y_m: float,
        yaw_rad: float,
        base: BaseConfig,
        cache_reads: bool = False,
    ):
        self.client = client
        self.base_cfg = base
        with native_output_silenced():
            self.body = pb.loadURDF(
                str(urdf_path),
                basePosition=[x_m, y_m, 0.0],
                baseOrientation=quat_from_yaw(yaw_rad),
                # Merging the frame-only links (cameras, tool0, tcp, mount) into their bodies saves
                # ~15 % of each physics step; their poses come from the URDF's fixed transforms.
                flags=pb.URDF_USE_INERTIA_FROM_FILE | pb.URDF_MERGE_FIXED_LINKS,
                physicsClientId=client,
            )
        self.urdf_path = str(urdf_path)
        self.joint_index: dict[str, int] = {}
        self.link_index: dict[str, int] = {"base_link": -1}
        for j in range(pb.getNumJoints(self.body, physicsClientId=client)):
            info = pb.getJointInfo(self.body, j, physicsClientId=client)
            self.joint_index[info[1].decode()] = j
            self.link_index[info[12].decode()] = j
        self.wheels = [self.joint_index[n] for n in WHEEL_JOINTS]
        self.arm = [self.joint_index[n] for n in ARM_JOINTS]
        self.fingers = [self.joint_index[n] for n in FINGER_JOINTS]
        self.movable_joints = [
            j
            for j in range(pb.getNumJoints(self.body, physicsClientId=client))
            if pb.getJointInfo(self.body, j, physicsClientId=client)[2] != pb.JOINT_FIXED
        ]
        """Indices of the joints that move, in index order (the order of :meth:`joint_states`)."""
        slot = {j: k for k, j in enumerate(self.movable_joints)}
        self._wheel_slots = tuple(slot[j] for j in self.wheels)
        self._arm_slots = tuple(slot[j] for j in self.arm)
        self._finger_slots = tuple(slot[j] for j in self.fingers)
        self._cache_reads = cache_reads
        # What PyBullet said since the last physics step (None: not asked yet); see physics_stepped.
        self._states: tuple | None = None
        self._com_pose: tuple | None = None
        self._planar_pose: tuple[float, float, float] | None = None
        self._T_com_link = com_to_link(client, self.body)
        T = self._T_com_link
        self._com_link_rows = tuple(tuple(float(v) for v in T[i, :]) for i in range(2))
        self._com_link_tz = float(T[2, 3])
        self._com_link_a20 = float(T[2, 0])
        pb.changeDynamics(self.body, -1, activationState=pb.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=client)
        # Arm joints get their full effort limits; the fingers squeeze with a gentle 20 N (enough for a
        # 0.1 kg brick, which the grasp constraint holds anyway): at the URDF's 100 N the soft contact
        # let them sink up to 12 mm into a brick, which blinds the width sensor.
        arm_efforts = [pb.getJointInfo(self.body, j, physicsClientId=client)[10] for j in self.arm]
        self._arm_forces = arm_efforts + [FINGER_SQUEEZE_FORCE_N] * len(self.fingers)
        self.finger_force_n = FINGER_SQUEEZE_FORCE_N
        """Force limit of each finger motor, N (the gripper's force setting)."""
        self.finger_target_opening_m = 2.0 * pb.getJointState(self.body, self.fingers[0], physicsClientId=client)[0]
        """The opening last commanded to the finger motors, m (what a gripper reports as its requested position)."""
        self.finger_widest_target_m = self.finger_target_opening_m
        """The widest opening commanded since the gripper's sensor last read it, m (the gripper's
        controller sees every command, so an opening between two readings is not missed)."""
        self.set_wheel_speeds(0.0, 0.0)

    # --- base -------------------------------------------------------------------------------
    def T_world_base(self) -> np.ndarray:
        """True 4x4 pose of ``base_link`` (ground truth)."""
        return T_world_frame(self.client, self.body, self._T_com_link)

    def true_base_pose(self) -> tuple[float, float, float]:
        """True planar pose (x, y, yaw) of ``base_link`` (ground truth: sensors and scoring only).

        Called for every pose reading (a steady control step spanning several periods takes one
        per period, all after its last physics step), so it is kept with :meth:`base_com_pose`
        and made of plain float arithmetic rather than 4x4 numpy products (which cost several
        times more for one pose).
        """
        if self._planar_pose is not None:
            return self._planar_pose
        (px, py, _), (qx, qy, qz, qw) = self.base_com_pose()
        r00 = 1 - 2 * (qy * qy + qz * qz)
        r01 = 2 * (qx * qy - qz * qw)
        r02 = 2 * (qx * qz + qy * qw)
        r10 = 2 * (qx * qy + qz * qw)
        r11 = 1 - 2 * (qx * qx + qz * qz)
        r12 = 2 * (qy * qz - qx * qw)
        (a00, a01, a02, tx), (a10, a11, a12, ty) = self._com_link_rows
        tz, a20 = self._com_link_tz, self._com_link_a20
        x = px + r00 * tx + r01 * ty + r02 * tz
        y = py + r10 * tx + r11 * ty + r12 * tz
        # x axis of the link frame = R_com @ R_com_link[:, 0]
        xx = r00 * a00 + r01 * a10 + r02 * a20
        xy = r10 * a00 + r11 * a10 + r12 * a20
        pose = (x, y, math.atan2(xy, xx))
        if self._cache_reads:
            self._planar_pose = pose
        return pose

    def base_com_pose(self) -> tuple:
        """PyBullet's ``(position, xyzw)`` of the base's centre of mass (ground truth).

        Read once per physics step with ``cache_reads``, as :meth:`joint_states`: the pose sensor,
        the sleeper and the trace all ask after every control step. The numbers are PyBullet's
        either way (a body moves only in a physics step, or by :meth:`moved_by_hand`).
        """
        pose = self._com_pose
        if pose is None:
            pose = pb.getBasePositionAndOrientation(self.body, physicsClientId=self.client)
            if self._cache_reads:
                self._com_pose = pose
        return pose

    def physics_stepped(self) -> None:
        """Physics has advanced (the scene calls this after its steps): read the robot's state again
        at the next call."""
        self._states = self._com_pose = self._planar_pose = None

    def moved_by_hand(self) -> None:
        """The robot was re-posed without a physics step (``resetBasePositionAndOrientation``, a joint
        reset): read its state again at the next call."""
        self.physics_stepped()

    def joint_states(self) -> tuple:
        """PyBullet's states of the :attr:`movable_joints` (position, velocity, reaction, motor effort).

        Read once per physics step with ``cache_reads``: the encoders, the finger motors and the
        trace all ask within one control step, and one call for all the joints costs about what
        one call for two does. The numbers are PyBullet's either way.
        """
        states = self._states
        if states is None:
            states = pb.getJointStates(self.body, self.movable_joints, physicsClientId=self.client)
            if self._cache_reads:
                self._states = states
        return states

    def wheel_angles(self) -> tuple[float, float]:
        """Encoder readings (left, right), rad."""
        s = self.joint_states()
        left, right = self._wheel_slots
        return s[left][0], s[right][0]

    def brake(self) -> None:
        """Hold the wheels at their current angles (a parking brake).

        A velocity motor at zero lets small impulses (the arm swinging) integrate into drift; the
        brake restores position, so the base stays where the robot localized it.
        """
        f = self.base_cfg.wheel_max_torque_nm
        # Anchored friction while parked: without it the soft wheel contacts creep under the arm's
        # reaction forces (measured while the arm reaches out: 10 mm and 19 mrad; with it 1.5 mm and
        # 3 mrad). It must be off while rolling, where it fights the wheels.
        self._anchor(True)
        pb.setJointMotorControlArray(
            self.body,
            self.wheels,
            pb.POSITION_CONTROL,
            targetPositions=list(self.wheel_angles()),
            forces=[f, f],
            physicsClientId=self.client,
        )

    def _anchor(self, on: bool) -> None:
        if getattr(self, "_anchored", None) is on:
            return
        for j in self.wheels:
            pb.changeDynamics(self.body, j, frictionAnchor=int(on), physicsClientId=self.client)
        self._anchored = on

    def set_wheel_speeds(self, left_radps: float, right_radps: float) -> None:
        """Velocity targets for the wheel motors, limited by their torque."""
        self._anchor(False)
        f = self.base_cfg.wheel_max_torque_nm
        pb.setJointMotorControlArray(
            self.body,
            self.wheels,
            pb.VELOCITY_CONTROL,
            targetVelocities=[left_radps, right_radps],
            forces=[f, f],
            physicsClientId=self.client,
        )

    # --- arm ----------------------------------------------------------------------------------
    def reset_arm(self, q_rad, finger_opening_m: float) -> None:
        """Teleport the arm and fingers (used only when building the scene) and hold them there."""
        for j, q in zip(self.arm, q_rad, strict=True):
            self.reset_joint(j, q)
        for j in self.fingers:
            self.reset_joint(j, finger_opening_m / 2.0)
        self.command_arm(q_rad, finger_opening_m)

    def reset_joint(self, index: int, position: float) -> None:
        """Teleport one joint (building a scene, re-posing a recorded state); no physics step."""
        pb.resetJointState(self.body, index, position, physicsClientId=self.client)
        self.moved_by_hand()  # the joint moved without a physics step: read the states again

    def command_arm(self, q_rad, finger_opening_m: float, qd_radps=None) -> None:
        """Position targets (with optional velocity feed-forward) for the arm and the fingers.

        Args:
            q_rad: six arm joint targets, rad.
            finger_opening_m: distance between the finger pads, 0-0.085 m.
            qd_radps: six arm joint target velocities, rad/s (None: zero).
        """
        qd = [0.0] * 6 if qd_radps is None else [float(v) for v in qd_radps]
        self.finger_target_opening_m = float(finger_opening_m)
        self.finger_widest_target_m = max(self.finger_widest_target_m, self.finger_target_opening_m)
        targets = [float(v) for v in q_rad] + [finger_opening_m / 2.0] * 2
        pb.setJointMotorControlArray(
            self.body,
            self.arm + self.fingers,
            pb.POSITION_CONTROL,
            targetPositions=targets,
            targetVelocities=qd + [0.0, 0.0],
            forces=self._arm_forces,
            positionGains=[MOTOR_POSITION_GAIN] * 8,
            velocityGains=[MOTOR_VELOCITY_GAIN] * 8,
            physicsClientId=self.client,
        )

    def resend_finger_command(self) -> None:
        """Send the last commanded opening to the finger motors again, without moving the arm's targets.

        PyBullet clamps a motor's target into its joint's limits when it is set, so after the joint
        limits change (the simulator's grip, :mod:`legocli.sim.gripper`), this makes the motors aim
        at what was commanded again, as far as the new limits allow.
        """
        pb.setJointMotorControlArray(
            self.body,
            self.fingers,
            pb.POSITION_CONTROL,
            targetPositions=[self.finger_target_opening_m / 2.0] * 2,
            targetVelocities=[0.0, 0.0],
            forces=self._arm_forces[-2:],
            positionGains=[MOTOR_POSITION_GAIN] * 2,
            velocityGains=[MOTOR_VELOCITY_GAIN] * 2,
            physicsClientId=self.client,
        )

    def arm_angles(self) -> np.ndarray:
        """Measured arm joint angles, rad."""
        s = self.joint_states()
        return np.array([s[k][0] for k in self._arm_slots])

    def finger_opening_m(self) -> float:
        """Measured distance between the finger pads, m (the gripper's width sensor)."""
        s = self.joint_states()
        left, right = self._finger_slots
        return float(s[left][0] + s[right][0])

    def finger_joint_states(self) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
        """What the finger motors measure: positions (m), velocities (m/s) and applied motor forces (N).

        Each pair is (left, right); positive positions and velocities open the fingers, so a finger
        squeezing an object reports a negative force (PyBullet's applied motor torque of a prismatic
        joint, i.e. the force the position motor applied during the last physics step).
        """
        s, (k_left, k_right) = self.joint_states(), self._finger_slots
        left, right = s[k_left], s[k_right]
        return (left[0], right[0]), (left[1], right[1]), (left[3], right[3])

    # --- frames -----------------------------------------------------------------------------
    def T_world_link(self, link_name: str) -> np.ndarray:
        """True 4x4 world pose of any link's URDF frame, merged frame-only links included."""
        if link_name not in self.link_index:
            body = rigid_ancestor(self.urdf_path, link_name)
            return self.T_world_link(body) @ fixed_transform(self.urdf_path, body, link_name)
        idx = self.link_index[link_name]
        if idx == -1:
            return self.T_world_base()
        st = pb.getLinkState(self.body, idx, computeForwardKinematics=True, physicsClientId=self.client)
        return se3(quat_to_matrix(st[5]), np.asarray(st[4]))

    def base_tilt_rad(self) -> float:
        """Angle between the base's z axis and the world's vertical (ground truth, for checks)."""
        z = self.T_world_base()[:3, 2]
        return math.acos(max(-1.0, min(1.0, float(z[2]))))
