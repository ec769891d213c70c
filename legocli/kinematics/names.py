"""Names of the robot's joints and frames in ``urdf/robot.urdf``, and the arm's named poses.

Pure data (no Pinocchio), so the simulator and the mission can share it without loading the
kinematics. Arm configurations are in the order of :data:`ARM_JOINT_NAMES`, radians.
"""

from __future__ import annotations

import math

import numpy as np

BASE_LINK = "base_link"
"""Root frame: on the ground midway between the drive wheels, x forward, z up."""
TOOL0_LINK = "tool0"
"""UR5 flange frame (DH frame 6), z out of the flange."""
TCP_LINK = "tcp_link"
"""Tool centre point: midway between the finger pads, z along tool0's z."""
UPPER_CAMERA_LINK = "upper_camera_link"
LOWER_CAMERA_LINK = "lower_camera_link"

ARM_JOINT_NAMES = (
    "shoulder_pan_joint",
    "shoulder_lift_joint",
    "elbow_joint",
    "wrist_1_joint",
    "wrist_2_joint",
    "wrist_3_joint",
)
WHEEL_JOINT_NAMES = ("left_wheel_joint", "right_wheel_joint")
"""Left then right; positive velocity drives the robot forward on both."""
FINGER_JOINT_NAMES = ("left_finger_joint", "right_finger_joint")
"""Each from 0 (closed) to :data:`FINGER_OPEN_M`; the opening between the pads is twice the value."""
FINGER_OPEN_M = 0.0425

UR5_DH_A_M = (0.0, -0.425, -0.39225, 0.0, 0.0, 0.0)
UR5_DH_D_M = (0.089159, 0.0, 0.0, 0.10915, 0.09465, 0.0823)
UR5_DH_ALPHA_RAD = (math.pi / 2, 0.0, 0.0, math.pi / 2, -math.pi / 2, 0.0)
"""Standard Denavit-Hartenberg parameters of the UR5 that the URDF reproduces exactly."""

# The carry pose: arm facing forward (pan -pi/2 because the UR5 is mounted with yaw -pi/2), upper arm
# leaning back, forearm folded forward, gripper pointing straight down with the wrist on the far side of
# the tool axis (q5 = +pi/2); picks ahead of the robot stay on that IK branch, the one that keeps the
# wrist away from the base's front face. The TCP sits at (0.32, 0.11, 0.79) m in the base frame: a
# carried brick (up to 127 x 63 x 57 mm) keeps >= 5 cm from every arm link and the base (searched
# over the shoulder and elbow angles; the earlier, lower pose let a carried brick rub the upper arm,
# and that internal contact pushed the whole robot off course). Every link stays out of both
# cameras' views (checked by rendering).
# q2 + q3 + q4 = pi/2: the gripper points straight down.
CARRY_Q_RAD = np.array([-math.pi / 2, -2.2, 1.8, math.pi / 2 + 0.4, math.pi / 2, 0.0])
CARRY_Q_RAD.setflags(write=False)
