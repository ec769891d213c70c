"""Rendering a depth camera with PyBullet's CPU renderer.

The camera pose is an OPTICAL frame (z along the optical axis, x to the image right, y to the image
bottom). PyBullet's view matrix is OpenGL's (looking along -z, y up), so the eye looks at
``eye + z_opt`` with ``up = -y_opt``. Rows of the returned image go top to bottom, columns left to
right. PyBullet's TinyRenderer samples pixel (row r, col c) at image point (u, v) = (c, r + 1),
not at its centre (c + 0.5, r + 0.5); ``perception.camera.CameraModel.from_config`` accounts for
that half-pixel shift (a render test pins it to 0.1 px).

The black ground fills most of every image, and rasterising it is most of a render's cost (about
70 %: its two screen-sized triangles are tested and shaded at every pixel, ~11 ms of ~16 ms for the
upper camera). Given the ground's body, :func:`render` hides it from the rasteriser for the call
and draws it itself: each pixel's ray (the rasteriser's own sampling, above) is cut with the
ground's top plane, and wherever that is nearer than what was rasterised (and within the clipping
range) the pixel is the ground's. Black stays black whatever the light, so the colours are the
rasteriser's to the bit; the depth differs from the rasteriser's by its float32 rounding (under
1 um at 3 m, ~15 um at 5 m for the wide lower camera). A ground that is not a black box, or not
at the world's origin, is rasterised as before.
"""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pybullet as pb

from legocli.config import CameraConfig


def depth_buffer_to_metric(depth_buffer: np.ndarray, near_m: float, far_m: float) -> np.ndarray:
    """OpenGL depth buffer values in [0, 1] to metric depth along the optical axis, metres."""
    d = np.asarray(depth_buffer, dtype=np.float64)
    return (far_m * near_m / (far_m - (far_m - near_m) * d)).astype(np.float32)


def render(
    client: int,
    T_world_camera: np.ndarray,
    camera: CameraConfig,
    light: dict | None = None,
    ground: int | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Render RGB and metric depth from a camera pose.

    Args:
        client: PyBullet client id.
        T_world_camera: 4x4 pose of the optical frame in the world.
        camera: image size, vertical field of view and clipping planes.
        light: extra ``getCameraImage`` lighting arguments (``lightDirection``, ...), or None for
            the renderer's default light (the mission's).
        ground: body id of the ground, drawn as its top plane rather than rasterised when it is
            a black box at the origin (see the module docstring); None rasterises everything.

    Returns:
        ``(rgb, depth_m)``: uint8 array (H, W, 3) and float32 array (H, W) of depth along the optical
        axis in metres.
    """
    ground_z_m, ground_rgba = _black_ground(client, ground) if ground is not None else (None, None)
    if ground_z_m is None:
        return _rasterise(client, T_world_camera, camera, light)
    pb.changeVisualShape(ground, -1, rgbaColor=[*ground_rgba[:3], 0.0], physicsClientId=client)
    try:  # TinyRenderer skips a shape whose alpha is 0
        rgb, depth = _rasterise(client, T_world_camera, camera, light)
    finally:
        pb.changeVisualShape(ground, -1, rgbaColor=list(ground_rgba), physicsClientId=client)
    plane_m = plane_depth_m(T_world_camera, camera, ground_z_m)
    with np.errstate(invalid="ignore"):
        ground_px = (plane_m >= camera.near_m) & (plane_m <= camera.far_m) & (plane_m < depth)
    rgb[ground_px] = 0
    depth[ground_px] = plane_m[ground_px]
    return rgb, depth


def _black_ground(client: int, body: int) -> tuple[float | None, tuple | None]:
    """Height of the top of a ground that is one black box at the world's origin, and its colour.

    Returns ``(None, None)`` for any other ground (it is then rasterised).
    """
    shapes = pb.getVisualShapeData(body, physicsClientId=client)
    position, orientation = pb.getBasePositionAndOrientation(body, physicsClientId=client)
    if len(shapes) != 1 or tuple(position) != (0.0, 0.0, 0.0) or tuple(orientation) != (0.0, 0.0, 0.0, 1.0):
        return None, None
    shape = shapes[0]
    geometry, dimensions, frame_position, frame_orientation, rgba = shape[2], shape[3], shape[5], shape[6], shape[7]
    if geometry != pb.GEOM_BOX or tuple(rgba[:3]) != (0.0, 0.0, 0.0) or rgba[3] == 0.0:
        return None, None
    if tuple(frame_orientation) != (0.0, 0.0, 0.0, 1.0):
        return None, None
    return float(frame_position[2] + dimensions[2] / 2.0), tuple(rgba)


@cache
def _pixel_rays(camera: CameraConfig) -> np.ndarray:
    """(H, W, 3) rays of the rendered pixels in the optical frame, z = 1 (the sampling of the module docstring)."""
    u = np.arange(camera.width_px, dtype=np.float64)
    v = np.arange(camera.height_px, dtype=np.float64) + 1.0
    x = (u - camera.width_px / 2.0) / camera.fx_px
    y = (v - camera.height_px / 2.0) / camera.fy_px
    rays = np.ones((camera.height_px, camera.width_px, 3))
    rays[:, :, 0] = x[None, :]
    rays[:, :, 1] = y[:, None]
    rays.setflags(write=False)  # shared by every render of this camera
    return rays


def plane_depth_m(T_world_camera: np.ndarray, camera: CameraConfig, z_m: float) -> np.ndarray:
    """Depth along the optical axis at which each pixel's ray meets the horizontal plane ``z = z_m``.

    Returns:
        (H, W) float32, metres; NaN where the ray does not go towards the plane.
    """
    rise = _pixel_rays(camera) @ T_world_camera[2, :3]
    with np.errstate(divide="ignore", invalid="ignore"):
        depth = (z_m - T_world_camera[2, 3]) / rise
    return np.where(depth > 0.0, depth, np.nan).astype(np.float32)


def _rasterise(
    client: int, T_world_camera: np.ndarray, camera: CameraConfig, light: dict | None
) -> tuple[np.ndarray, np.ndarray]:
    """RGB and metric depth of everything TinyRenderer draws."""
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
