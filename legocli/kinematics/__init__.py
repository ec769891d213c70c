"""Arm kinematics with Pinocchio: the UR5 + gripper model built from ``urdf/robot.urdf``, FK and IK.

Quaternions are not used here: poses are 4x4 homogeneous matrices ``T_base_frame``.
"""

from legocli.kinematics.ik import IKOptions, IKResult, solve_ik, top_down_rotation
from legocli.kinematics.model import ArmModel, Clearance

__all__ = ["ArmModel", "Clearance", "IKOptions", "IKResult", "solve_ik", "top_down_rotation"]
