"""Did a dropped brick land in its basket? A before/after comparison of the upper camera's depth.

The robot looks at the basket from its parked pose just before it opens the gripper and again once
the arm is back in its carrying pose. Whatever is new in the scene is closer to the camera than
what was there before (a brick on the basket's floor, or on the ground beside it), so the pixels
whose depth shrank by more than a few millimetres are the dropped brick. Back-projected through
the robot's *estimated* camera pose, they fall inside the basket's inner square (from the map, not
from the simulator) or outside it. Comparing two images from the same pose makes the test blind
to what the basket already holds and to the basket's own walls, which single-image brick detection
takes for a brick.

The base is braked while the arm works, but a wide lateral swing of the arm still turns it by up to
a few tens of milliradians, which shifts the image by several pixels: the before image is first
registered to the after one on the basket's rim (its walls stand 10 cm above the floor), found in
both as the largest blob that high, and the rigid motion of its bounding square is undone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import cv2
import numpy as np

from legocli.perception.camera import CameraModel

LANDED = ("in_basket", "outside", "not_seen")
"""Values of :attr:`DropCheck.landed`."""
RIM_MIN_HEIGHT_M = 0.07
"""Pixels this far above the floor are the basket's walls (10 cm); no brick stands that high."""
FLOOR_PERCENTILE = 95
"""The floor's depth is this percentile of the image's depths (the floor fills most of the view)."""
WALL_MARGIN_PX = 12
"""Pixels at rim height this far inside the rim's outer rectangle are not wall: a brick dropped on
another one in the basket reaches that high (two 2x2 bricks stack to ~7.6 cm). The walls are 1 cm
(5 px) thick; the margin adds what is left of their top edges after registration."""


class _Rim(NamedTuple):
    """The basket's rim in one depth image."""

    floor_m: float  # depth of the floor
    mask: np.ndarray  # pixels at rim height, uint8
    rect: tuple | None  # minimum-area rectangle of their largest blob, None without any


def _rim(depth_m: np.ndarray) -> _Rim:
    floor_m = float(np.percentile(depth_m, FLOOR_PERCENTILE))
    mask = ((floor_m - depth_m) > RIM_MIN_HEIGHT_M).astype(np.uint8)
    contours = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)[0]
    rect = cv2.minAreaRect(max(contours, key=cv2.contourArea)) if contours else None
    return _Rim(floor_m, mask, rect)


def _inside_rect(u_px: np.ndarray, v_px: np.ndarray, rect) -> np.ndarray:
    """Whether image points lie inside an OpenCV rotated rectangle ``((cx, cy), (w, h), angle_deg)``."""
    (cx, cy), (w, h), angle_deg = rect
    a = math.radians(angle_deg)
    du, dv = u_px - cx, v_px - cy
    along = du * math.cos(a) + dv * math.sin(a)
    across = -du * math.sin(a) + dv * math.cos(a)
    return (np.abs(along) <= w / 2.0) & (np.abs(across) <= h / 2.0)


def register_on_rim(before_m: np.ndarray, after_m: np.ndarray) -> np.ndarray:
    """The before depth image moved onto the after one by the rigid image motion of the basket's rim.

    A square's rectangle gives its angle modulo 90 degrees and OpenCV's angle sign convention is
    easy to get backwards, so both signs of the smallest turn are tried and the one whose rim
    overlaps best is kept. Pixels with nothing mapped onto them get depth 0 (never "new").
    Without a rim in both images the before image is returned as it is.
    """
    return _register(before_m, _rim(before_m), _rim(after_m))


def _register(before_m: np.ndarray, rim_b: _Rim, rim_a: _Rim) -> np.ndarray:
    mask_b, rect_b = rim_b.mask, rim_b.rect
    mask_a, rect_a = rim_a.mask, rim_a.rect
    if rect_b is None or rect_a is None:
        return before_m
    h, w = before_m.shape
    turn_deg = (rect_a[2] - rect_b[2] + 45.0) % 90.0 - 45.0
    best = None
    for angle in (turn_deg, -turn_deg):
        M = cv2.getRotationMatrix2D(rect_b[0], angle, 1.0)
        M[:, 2] += np.subtract(rect_a[0], rect_b[0])
        mismatch = int((cv2.warpAffine(mask_b, M, (w, h), flags=cv2.INTER_NEAREST) != mask_a).sum())
        if best is None or mismatch < best[0]:
            best = (mismatch, M)
    return cv2.warpAffine(
        before_m.astype(np.float32), best[1], (w, h), flags=cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT
    )


@dataclass(frozen=True)
class DropCheck:
    """What the before/after comparison saw.

    Attributes:
        landed: ``in_basket`` (the largest new blob lies mostly inside the basket), ``outside``
            (mostly outside it) or ``not_seen`` (no new blob of ``min_pixels``).
        inside_px, outside_px: pixels of the largest new blob inside and outside the basket.
        outside_xy_world_m: centroid of that blob (world x, y, metres) when it is outside: where
            to look for a brick that missed; else None.
    """

    landed: str
    inside_px: int
    outside_px: int
    outside_xy_world_m: tuple[float, float] | None


def check_drop(
    depth_before_m: np.ndarray,
    depth_after_m: np.ndarray,
    camera: CameraModel,
    T_world_camera_est: np.ndarray,
    basket_xy_m: tuple[float, float],
    inner_size_m: float,
    min_rise_m: float = 0.004,
    min_pixels: int = 30,
) -> DropCheck:
    """Compare depth images taken before and after a drop, from one camera pose.

    Args:
        depth_before_m, depth_after_m: (H, W) depth along the optical axis, metres.
        camera: the camera's intrinsics.
        T_world_camera_est: 4x4 estimated pose of the optical frame in the world.
        basket_xy_m: the basket's centre (world x, y, metres; from the map).
        inner_size_m: side of the basket's inner square, metres (the baskets are axis-aligned).
            Both are used only when the rim is not in view; otherwise inside means inside the rim
            as the after image shows it.
        min_rise_m: how much closer to the camera a pixel must come to count as new, metres; above
            the depth noise and below the thinnest brick (9.6 mm lying flat).
        min_pixels: fewest pixels of a new blob that make a brick (after removing specks; the
            smallest brick, 1x1 studs, covers about 50 at the upper camera's 2 mm per pixel).

    Raises:
        ValueError: when the two images differ in shape.
    """
    before = np.asarray(depth_before_m, dtype=np.float64)
    after = np.asarray(depth_after_m, dtype=np.float64)
    if before.shape != after.shape:
        raise ValueError(f"depth images differ in shape: {before.shape} and {after.shape}")
    rim = _rim(after)
    before = _register(before, _rim(before), rim).astype(np.float64)
    # What is left of the walls after registration does not count: new pixels at rim height only
    # count well inside the rim, where a brick dropped onto another one may reach that high.
    keep = (rim.floor_m - after) < RIM_MIN_HEIGHT_M
    if rim.rect is not None:
        (cx, cy), (w, h), angle_deg = rim.rect
        interior = ((cx, cy), (max(w - 2 * WALL_MARGIN_PX, 0.0), max(h - 2 * WALL_MARGIN_PX, 0.0)), angle_deg)
        v_all, u_all = np.indices(after.shape)
        keep |= _inside_rect(u_all.astype(float), v_all.astype(float), interior)
    new = (((before - after) > min_rise_m) & keep).astype(np.uint8)
    # An opening removes one-pixel specks: noise, and edges that moved by a pixel if the base crept.
    new = cv2.morphologyEx(new, cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    # The brick is the largest new blob (a drop brings one); what else changed is noise or debris.
    count, labels, stats, _ = cv2.connectedComponentsWithStats(new, connectivity=8)
    if count <= 1:
        return DropCheck("not_seen", 0, 0, None)
    largest = 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))
    v, u = np.nonzero(labels == largest)
    points = camera.backproject_pixels(u.astype(float), v.astype(float), after[v, u], T_world_camera_est)
    if rim.rect is not None:
        # Inside the rim as the image shows it: right even when the pose estimate is off by the creep.
        inside = _inside_rect(u, v, rim.rect)
    else:
        half = inner_size_m / 2.0
        inside = (np.abs(points[:, 0] - basket_xy_m[0]) <= half) & (np.abs(points[:, 1] - basket_xy_m[1]) <= half)
    n_in, n_out = int(inside.sum()), int((~inside).sum())
    centre = points[:, :2].mean(axis=0)
    outside_xy = (float(centre[0]), float(centre[1])) if all(math.isfinite(c) for c in centre) else None
    if n_in + n_out < min_pixels:
        landed, outside_xy = "not_seen", None
    elif n_in >= n_out:
        # Most of the blob inside the rim: in the basket (a brick leaning on a wall from outside
        # has most of itself outside).
        landed, outside_xy = "in_basket", None
    elif outside_xy is not None:
        landed = "outside"
    else:
        landed = "not_seen"
    return DropCheck(landed, n_in, n_out, outside_xy)
