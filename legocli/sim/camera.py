"""Rendering a depth camera with PyBullet's CPU renderer.

The camera pose is an OPTICAL frame (z along the optical axis, x to the image right, y to the image
bottom). PyBullet's view matrix is OpenGL's (looking along -z, y up), so the eye looks at
``eye + z_opt`` with ``up = -y_opt``. Rows of the returned image go top to bottom, columns left to
right. PyBullet's TinyRenderer samples pixel (row r, col c) at image point (u, v) = (c, r + 1),
not at its centre (c + 0.5, r + 0.5); ``perception.camera.CameraModel.from_config`` accounts for
that half-pixel shift (a render test pins it to 0.1 px).
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb

from legocli.config import CameraConfig


def depth_buffer_to_metric(depth_buffer: np.ndarray, near_m: float, far_m: float) -> np.ndarray:
    """OpenGL depth buffer values in [0, 1] to metric depth along the optical axis, metres."""
    d = np.asarray(depth_buffer, dtype=np.float64)
    return (far_m * near_m / (far_m - (far_m - near_m) * d)).astype(np.float32)


def render(
    client: int, T_world_camera: np.ndarray, camera: CameraConfig, light: dict | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Render RGB and metric depth from a camera pose.

    Args:
        client: PyBullet client id.
        T_world_camera: 4x4 pose of the optical frame in the world.
        camera: image size, vertical field of view and clipping planes.
        light: extra ``getCameraImage`` lighting arguments (``lightDirection``, ...), or None for
            the renderer's default light (the mission's).

    Returns:
        ``(rgb, depth_m)``: uint8 array (H, W, 3) and float32 array (H, W) of depth along the optical
        axis in metres.
    """
    eye = T_world_camera[:3, 3]
    z_opt = T_world_camera[:3, 2]
    y_opt = T_world_camera[:3, 1]
    view = pb.computeViewMatrix(
        cameraEyePosition=eye.tolist(),
        cameraTargetPosition=(eye + z_opt).tolist(),
        cameraUpVector=(-y_opt).tolist(),
        physicsClientId=client,
    )
    proj = pb.computeProjectionMatrixFOV(
        fov=math.degrees(camera.fov_vertical_rad),
        aspect=camera.width_px / camera.height_px,
        nearVal=camera.near_m,
        farVal=camera.far_m,
        physicsClientId=client,
    )
    _, _, rgba, depth_buffer, _ = pb.getCameraImage(
        camera.width_px,
        camera.height_px,
        viewMatrix=view,
        projectionMatrix=proj,
        renderer=pb.ER_TINY_RENDERER,
        flags=pb.ER_NO_SEGMENTATION_MASK,
        physicsClientId=client,
        **(light or {}),
    )
    rgb = np.asarray(rgba, dtype=np.uint8).reshape(camera.height_px, camera.width_px, 4)[:, :, :3]
    depth = np.asarray(depth_buffer, dtype=np.float32).reshape(camera.height_px, camera.width_px)
    return np.ascontiguousarray(rgb), depth_buffer_to_metric(depth, camera.near_m, camera.far_m)
