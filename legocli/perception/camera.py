"""Pinhole model of a depth camera: pixels, rays, back-projection and projection.

Frames follow :mod:`legocli.sim.camera`: the camera pose ``T_world_camera`` is an OPTICAL frame
(z along the optical axis, x to the image right, y to the image bottom). Pixel (row r, col c) has
its centre at image coordinates ``(u, v) = (c + 0.5, r + 0.5)``; the principal point is the image
centre and pixels are square. Depth is measured along the optical axis (not along the ray), so a
pixel's point in the optical frame is ``depth * ((u - cx) / fx, (v - cy) / fy, 1)``.

PyBullet's TinyRenderer does not sample pixels at their centres: measured with a straight edge
moved in steps of 1/1000 pixel, pixel (r, c) sees the ray of image point (c, r + 1), i.e. half a
pixel left of and below its centre (OpenGL's bottom-up rows sampled at integer coordinates, then
flipped). For the rendered camera the principal point, in pixel-centre coordinates, is therefore at
``(W/2 + 0.5, H/2 - 0.5)`` (:data:`RENDERER_PRINCIPAL_SHIFT_PX`); ignoring it costs ~1.4 mm at 3 m.
Reference: Hartley and Zisserman, *Multiple View Geometry*, ch. 6 (finite cameras).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

from legocli.config import CameraConfig

RENDERER_PRINCIPAL_SHIFT_PX = (0.5, -0.5)
"""Principal point of a PyBullet TinyRenderer image minus the image centre, (u, v) pixels."""


@dataclass(frozen=True)
class CameraModel:
    """Intrinsics of a pinhole camera without distortion.

    Attributes:
        width_px: image width, pixels.
        height_px: image height, pixels.
        fx_px: focal length along u, pixels.
        fy_px: focal length along v, pixels.
        cx_px: principal point u, pixels (image coordinates, pixel centres at +0.5).
        cy_px: principal point v, pixels.
    """

    width_px: int
    height_px: int
    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float

    @classmethod
    def from_config(
        cls, camera: CameraConfig, principal_shift_px: tuple[float, float] = RENDERER_PRINCIPAL_SHIFT_PX
    ) -> CameraModel:
        """The model of a simulated camera: square pixels, principal point near the image centre.

        Args:
            camera: image size and vertical field of view.
            principal_shift_px: principal point minus the image centre, (u, v) pixels; the default
                is PyBullet's TinyRenderer (see the module docstring); ``(0, 0)`` gives the ideal
                camera of the pixel-centre convention.
        """
        return cls(
            width_px=camera.width_px,
            height_px=camera.height_px,
            fx_px=camera.fx_px,
            fy_px=camera.fy_px,
            cx_px=camera.width_px / 2.0 + principal_shift_px[0],
            cy_px=camera.height_px / 2.0 + principal_shift_px[1],
        )

    def pixel_grid(self) -> tuple[np.ndarray, np.ndarray]:
        """Image coordinates of every pixel centre.

        Returns:
            ``(u, v)``: two float arrays of shape (H, W); ``u[r, c] = c + 0.5``, ``v[r, c] = r + 0.5``.
        """
        u = np.arange(self.width_px, dtype=np.float64) + 0.5
        v = np.arange(self.height_px, dtype=np.float64) + 0.5
        return np.meshgrid(u, v)

    def pixel_rays(self) -> np.ndarray:
        """:meth:`pixel_to_ray` of every pixel centre (:meth:`pixel_grid`), (H, W, 3), read-only.

        Made once per camera model: every look back-projects whole images of the same cameras.
        """
        return _grid_rays(self)

    def pixel_to_ray(self, u_px, v_px) -> np.ndarray:
        """Viewing rays of image points in the optical frame.

        Args:
            u_px: image coordinate(s) u, pixels (scalar or array).
            v_px: image coordinate(s) v, pixels, same shape as ``u_px``.

        Returns:
            Array (..., 3) of ray directions scaled so that their z component is 1: multiplied by
            a depth along the optical axis, they give the point in the optical frame, metres.
        """
        u = np.asarray(u_px, dtype=np.float64)
        v = np.asarray(v_px, dtype=np.float64)
        x = (u - self.cx_px) / self.fx_px
        y = (v - self.cy_px) / self.fy_px
        return np.stack([x, y, np.ones_like(x)], axis=-1)

    def backproject_pixels(self, u_px, v_px, depth_m, T_world_camera: np.ndarray) -> np.ndarray:
        """World points of image points with known depth.

        Args:
            u_px: image coordinate(s) u, pixels.
            v_px: image coordinate(s) v, pixels, same shape.
            depth_m: depth along the optical axis, metres, same shape.
            T_world_camera: 4x4 pose of the optical frame in the world.

        Returns:
            Array (..., 3) of points in the world frame, metres.
        """
        p_camera = self.pixel_to_ray(u_px, v_px) * np.asarray(depth_m, dtype=np.float64)[..., None]
        return p_camera @ T_world_camera[:3, :3].T + T_world_camera[:3, 3]

    def points_at_height(self, u_px, v_px, z_m, T_world_camera: np.ndarray) -> np.ndarray:
        """Where the rays of image points cross the horizontal plane ``z = z_m`` of the world.

        Args:
            u_px: image coordinate(s) u, pixels.
            v_px: image coordinate(s) v, pixels, same shape.
            z_m: height(s) of the plane in the world, metres (broadcast against ``u_px``).
            T_world_camera: 4x4 pose of the optical frame in the world.

        Returns:
            Array (..., 3) of world points, metres; NaN where a ray is parallel to the plane.
        """
        rays_world = self.pixel_to_ray(u_px, v_px) @ T_world_camera[:3, :3].T
        origin = T_world_camera[:3, 3]
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = (np.asarray(z_m, dtype=np.float64) - origin[2]) / rays_world[..., 2]
        lam = np.where(np.isfinite(lam), lam, np.nan)
        return origin + lam[..., None] * rays_world

    def backproject(self, depth_m: np.ndarray, T_world_camera: np.ndarray) -> np.ndarray:
        """World points of every pixel of a depth image.

        Args:
            depth_m: (H, W) depth along the optical axis, metres.
            T_world_camera: 4x4 pose of the optical frame in the world.

        Returns:
            (H, W, 3) float64 array of world points, metres.
        """
        depth = np.asarray(depth_m)
        if depth.shape != (self.height_px, self.width_px):
            raise ValueError(f"depth image shape {depth.shape} != ({self.height_px}, {self.width_px})")
        p_camera = self.pixel_rays() * np.asarray(depth, dtype=np.float64)[..., None]
        return p_camera @ T_world_camera[:3, :3].T + T_world_camera[:3, 3]

    def project(self, points_world: np.ndarray, T_world_camera: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Image coordinates of world points.

        Args:
            points_world: (..., 3) points in the world frame, metres.
            T_world_camera: 4x4 pose of the optical frame in the world.

        Returns:
            ``(u, v)``: image coordinates, pixels, each of shape (...); NaN for points that are not
            in front of the camera (depth <= 0).
        """
        p = np.asarray(points_world, dtype=np.float64)
        R = T_world_camera[:3, :3]
        p_camera = (p - T_world_camera[:3, 3]) @ R
        z = p_camera[..., 2]
        with np.errstate(divide="ignore", invalid="ignore"):
            z_safe = np.where(z > 0.0, z, np.nan)
            u = self.fx_px * p_camera[..., 0] / z_safe + self.cx_px
            v = self.fy_px * p_camera[..., 1] / z_safe + self.cy_px
        return u, v

    def depth_of(self, points_world: np.ndarray, T_world_camera: np.ndarray) -> np.ndarray:
        """Depth along the optical axis of world points, metres (negative behind the camera)."""
        p = np.asarray(points_world, dtype=np.float64)
        return (p - T_world_camera[:3, 3]) @ T_world_camera[:3, 2]

    def ground_spacing_m(self, depth_m: float) -> float:
        """Size of one pixel on a fronto-parallel surface at this depth, metres."""
        return depth_m / self.fx_px


@cache
def _grid_rays(model: CameraModel) -> np.ndarray:
    """(H, W, 3) :meth:`CameraModel.pixel_to_ray` of every pixel centre, made once per camera model."""
    rays = model.pixel_to_ray(*model.pixel_grid())
    rays.setflags(write=False)
    return rays
