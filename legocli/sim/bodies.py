"""Frames of PyBullet bodies.

PyBullet reports a body's base pose at its centre of mass, while URDF frames (the robot's
``base_link`` on the ground, a brick's bottom-face centre) are what the rest of legocli speaks in.
These helpers convert once, here.
"""

from __future__ import annotations

import numpy as np
import pybullet as pb

from legocli.geometry.transforms import invert, matrix_to_quat, quat_to_matrix, se3


def com_to_link(client: int, body: int) -> np.ndarray:
    """Fixed transform ``T_com_link`` from the base's centre-of-mass frame to its URDF frame."""
    dyn = pb.getDynamicsInfo(body, -1, physicsClientId=client)
    return invert(se3(quat_to_matrix(dyn[4]), np.asarray(dyn[3])))


def T_world_frame(client: int, body: int, T_com_link: np.ndarray) -> np.ndarray:
    """World pose of a body's base URDF frame."""
    pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=client)
    return se3(quat_to_matrix(orn), np.asarray(pos)) @ T_com_link


def frame_pose(client: int, body: int, T_com_link: np.ndarray) -> tuple[tuple, tuple]:
    """World pose of a body's base URDF frame as (position, quaternion xyzw) tuples."""
    T = T_world_frame(client, body, T_com_link)
    return tuple(float(v) for v in T[:3, 3]), tuple(float(v) for v in matrix_to_quat(T[:3, :3]))
