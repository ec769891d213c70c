"""What the dataset and the evaluation share: where the robot looks from, and where a brick is.

The robot looks at an area from its stop pose: the base ``stop_distance_m`` (0.9 m) short of the
area centre, facing it, so the upper camera (0.9 m ahead of the base, 3 m up) is above the centre.
The heading of the approach depends on the route, so it is drawn uniformly; the stop error is a
Gaussian in position and heading.

A brick's box is its catalogue bounding box (studs included) in its settled pose, seen from above:
the rectangle of least area around the projection of its eight corners, aligned with one of the
brick's axes. That is what a detection's silhouette measures.
"""

from __future__ import annotations

import colorsys
import math

import numpy as np

from legocli.catalog import BRIGHT_COLOURS, brick
from legocli.config import ROBOT_URDF, Config
from legocli.formats.urdf_frames import fixed_transform
from legocli.geometry.transforms import se3_from_se2


def T_base_camera(name: str) -> np.ndarray:
    """Mount of a camera's optical frame (``upper`` or ``lower``) on the base, from the robot URDF."""
    return fixed_transform(ROBOT_URDF, "base_link", f"{name}_camera_link")


def stop_pose(
    centre_xy_m, heading_rad: float, cfg: Config, rng: np.random.Generator, sigma_xy_m: float, sigma_yaw_rad: float
) -> tuple[float, float, float]:
    """A base pose ``(x_m, y_m, yaw_rad)`` looking at an area, with a random stop error.

    Args:
        centre_xy_m: centre of the area, world metres.
        heading_rad: direction of the approach (the base's yaw without error).
        cfg: the base's stop distance.
        rng: generator of the error (three normal draws).
        sigma_xy_m: standard deviation of the position error per axis, metres.
        sigma_yaw_rad: standard deviation of the heading error, radians.
    """
    d = cfg.base.stop_distance_m
    ex, ey, eyaw = rng.normal(size=3) * (sigma_xy_m, sigma_xy_m, sigma_yaw_rad)
    x = centre_xy_m[0] - d * math.cos(heading_rad) + ex
    y = centre_xy_m[1] - d * math.sin(heading_rad) + ey
    return float(x), float(y), float(heading_rad + eyaw)


def camera_pose(base_pose: tuple[float, float, float], T_base_camera: np.ndarray) -> np.ndarray:
    """T_world_camera of a camera with mount ``T_base_camera`` for a base pose ``(x_m, y_m, yaw_rad)``."""
    return se3_from_se2(*base_pose) @ T_base_camera


def brick_box(brick_class: int, T_world_brick: np.ndarray) -> tuple[tuple[float, float], float, float, float]:
    """The top-view box of a settled brick.

    Args:
        brick_class: class index 0-10.
        T_world_brick: 4x4 pose of the brick's URDF frame (centre of the bottom face).

    Returns:
        ``(centre_xy_m, yaw_rad, size_long_m, size_short_m)``: centre in the world, direction of the
        long side (modulo pi) and the two sides, metres.
    """
    b = brick(brick_class)
    hx, hy = b.size_x_m / 2.0, b.size_y_m / 2.0
    corners = np.array([[sx * hx, sy * hy, z] for sx in (-1, 1) for sy in (-1, 1) for z in (0.0, b.height_m)])
    xy = (corners @ T_world_brick[:3, :3].T + T_world_brick[:3, 3])[:, :2]
    best = None
    for axis in T_world_brick[:3, :3].T:
        if math.hypot(axis[0], axis[1]) < 0.2:
            continue  # nearly vertical: its projection gives no direction
        yaw = math.atan2(axis[1], axis[0])
        e1 = np.array([math.cos(yaw), math.sin(yaw)])
        e2 = np.array([-e1[1], e1[0]])
        a, c = xy @ e1, xy @ e2
        area = np.ptp(a) * np.ptp(c)
        if best is None or area < best[0]:
            mid = e1 * (a.max() + a.min()) / 2 + e2 * (c.max() + c.min()) / 2
            best = (area, mid, yaw, float(np.ptp(a)), float(np.ptp(c)))
    _, mid, yaw, side_1, side_2 = best
    if side_2 > side_1:
        yaw, side_1, side_2 = yaw + math.pi / 2, side_2, side_1
    yaw = (yaw + math.pi / 2) % math.pi - math.pi / 2
    return (float(mid[0]), float(mid[1])), yaw, side_1, side_2


def random_colour(rng: np.random.Generator) -> tuple[float, float, float, float]:
    """A brick colour: one of the worlds' bright colours, or a random bright one (half each)."""
    if rng.random() < 0.5:
        return BRIGHT_COLOURS[int(rng.integers(len(BRIGHT_COLOURS)))]
    hue, saturation, value = rng.uniform((0.0, 0.0, 0.6), (1.0, 1.0, 1.0))
    return (*(float(v) for v in colorsys.hsv_to_rgb(hue, saturation, value)), 1.0)
