"""Synthetic top views for perception tests: ray casting a height field of catalogue bricks.

A standing brick is a height field over its footprint: the body top of the mesh generator's profile
and cylindrical studs. Walls are vertical, so a ray's first hit is found by marching down in height
until the field rises above the ray, then bisecting. Bricks are bright (gray 200), the floor black.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from legocli.assets.brick_mesh import top_profile_m
from legocli.catalog import STUD_RADIUS_M, BrickClass
from legocli.geometry.transforms import rot_z, se3
from legocli.perception.camera import CameraModel

BRICK_GRAY = 200


@dataclass(frozen=True)
class PlacedBrick:
    """A standing brick: class, position of its bottom-face centre and yaw of its frame."""

    brick: BrickClass
    x_m: float
    y_m: float
    yaw_rad: float


def upper_camera_pose(robot_x_m: float, robot_y_m: float, robot_yaw_rad: float) -> np.ndarray:
    """T_world_camera of the upper camera for a robot base pose (mount 0.9 m ahead, 3.0 m up)."""
    T_base_camera = se3(np.array([[0.0, -1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]), np.array([0.9, 0.0, 3.0]))
    T_world_base = se3(rot_z(robot_yaw_rad), np.array([robot_x_m, robot_y_m, 0.0]))
    return T_world_base @ T_base_camera


def height_field(bricks: list[PlacedBrick], x_m: np.ndarray, y_m: np.ndarray) -> np.ndarray:
    """Height of the scene at world (x, y) (any equal shapes), metres; 0 on the floor."""
    h = np.zeros(np.broadcast(x_m, y_m).shape)
    for pb in bricks:
        b = pb.brick
        c, s = math.cos(pb.yaw_rad), math.sin(pb.yaw_rad)
        dx, dy = x_m - pb.x_m, y_m - pb.y_m
        bx, by = c * dx + s * dy, -s * dx + c * dy
        inside = (np.abs(bx) <= b.size_x_m / 2) & (np.abs(by) <= b.size_y_m / 2)
        profile = top_profile_m(b)
        top = np.interp(by, [p[0] for p in profile], [p[1] for p in profile])
        for sx, sy in b.stud_centres_m():
            top = np.where((bx - sx) ** 2 + (by - sy) ** 2 <= STUD_RADIUS_M**2, b.height_m, top)
        h = np.where(inside, np.maximum(h, top), h)
    return h


def render(
    model: CameraModel,
    T_world_camera: np.ndarray,
    bricks: list[PlacedBrick],
    floor_z_m: float = 0.0,
    step_m: float = 0.0005,
    gray: int = BRICK_GRAY,
) -> tuple[np.ndarray, np.ndarray]:
    """RGB (H, W, 3) uint8 and depth (H, W) float32 along the optical axis, metres."""
    u, v = model.pixel_grid()
    rays = model.pixel_to_ray(u, v) @ T_world_camera[:3, :3].T  # world directions, optical z = 1
    origin = T_world_camera[:3, 3]
    depth = (floor_z_m - origin[2]) / rays[..., 2]
    hit = np.zeros(depth.shape, dtype=bool)
    top_m = floor_z_m + 0.06
    lam_top = (top_m - origin[2]) / rays[..., 2]
    near = np.zeros(depth.shape, dtype=bool)
    for pb in bricks:
        reach = math.hypot(pb.brick.size_x_m, pb.brick.size_y_m) / 2 + 0.01
        for lam in (lam_top, depth):
            gx = origin[0] + lam * rays[..., 0]
            gy = origin[1] + lam * rays[..., 1]
            near |= (gx - pb.x_m) ** 2 + (gy - pb.y_m) ** 2 < reach**2
    rows, cols = np.nonzero(near)
    d = rays[rows, cols]
    zs = np.arange(top_m, floor_z_m, -step_m)
    lam = (zs[None, :] - origin[2]) / d[:, 2:3]
    px = origin[0] + lam * d[:, 0:1]
    py = origin[1] + lam * d[:, 1:2]
    above = height_field(bricks, px, py) + floor_z_m >= zs[None, :]
    first = np.argmax(above, axis=1)
    found = above[np.arange(first.size), first]
    lo = np.where(first > 0, lam[np.arange(first.size), np.maximum(first - 1, 0)], lam[:, 0])
    hi = lam[np.arange(first.size), first]
    for _ in range(20):
        mid = (lo + hi) / 2
        z = origin[2] + mid * d[:, 2]
        inside = height_field(bricks, origin[0] + mid * d[:, 0], origin[1] + mid * d[:, 1]) + floor_z_m >= z
        hi = np.where(inside, mid, hi)
        lo = np.where(inside, lo, mid)
    depth[rows[found], cols[found]] = hi[found]
    hit[rows[found], cols[found]] = True
    rgb = np.zeros(depth.shape + (3,), dtype=np.uint8)
    rgb[hit] = gray
    return rgb, depth.astype(np.float32)
