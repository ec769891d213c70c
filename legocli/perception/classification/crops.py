"""Crops: the classifier's views of one brick, cut from the robot's two camera images.

**Top crop** (upper camera, looking down from 3 m): a window of :data:`CROP_WIDTH_PX` x
:data:`CROP_HEIGHT_PX` pixels of :data:`CROP_PIXEL_M` on the floor (0.16 m x 0.10 m), centred on
the brick and turned so that its long axis (the detection's yaw) runs along the crop's columns.
Crop column ``j`` goes along ``(cos yaw, sin yaw)``, crop row ``i`` along ``(sin yaw, -cos yaw)``:
seen from above the crop is a rotated copy of the floor, not a mirror image. The world point of
each crop pixel, on a plane :data:`SAMPLING_PLANE_M` above the floor (half a brick, so the points
of a brick are at most ~2 mm from where the plane puts them), is projected through the camera
model and the image is sampled there.

**Side crop** (lower camera, 0.3 m up on the base, looking ahead and down at ~37 deg): a square of
:data:`SIDE_CROP_PX` pixels covering :data:`SIDE_WINDOW_M` at the brick's distance, centred on the
projection of the point :data:`SIDE_AIM_HEIGHT_M` above the brick's centre, not turned. It shows
the side faces that the top view cannot (an upside-down X1_Y2_Z2 and X1_Y2_Z2_TWINFILLET have the
same flat bottom seen from above; their sides, studs against fillets, differ).

Both are stored as uint8 ``(4, rows, columns)``: channels :data:`CHANNELS` = red, green, blue, and
the height above the floor in units of :data:`HEIGHT_UNIT_M` (0.5 mm, saturating at 127.5 mm).
The floor height is the median of the dark pixels, as in :mod:`legocli.perception.detection.localize`. A
missing side crop is all zeros (nothing seen).

This module is part of the classifier's run-time side (with :mod:`~legocli.perception.classification.network` and
:mod:`~legocli.perception.classification.cnn`): it imports numpy, OpenCV and the perception layer only.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from legocli.perception.camera import CameraModel
from legocli.perception.detection.localize import estimate_floor_z
from legocli.perception.detection.segment import threshold

CROP_WIDTH_PX = 64
"""Top crop width (along the brick's long axis), pixels."""
CROP_HEIGHT_PX = 40
"""Top crop height (across the brick), pixels."""
CROP_PIXEL_M = 0.0025
"""Size of a top-crop pixel on the floor, metres (the upper camera's pixel is ~2.0 mm)."""
SAMPLING_PLANE_M = 0.02
"""Height above the floor of the plane the top crop's grid is laid on, metres."""
SIDE_CROP_PX = 32
"""Side of the (square) side crop, pixels."""
SIDE_WINDOW_M = 0.14
"""Extent of the side crop at the brick's distance, metres (the lower camera's pixel there is 3-5 mm)."""
SIDE_AIM_HEIGHT_M = 0.025
"""Height above the floor of the point the side crop is centred on, metres."""
HEIGHT_UNIT_M = 0.0005
"""Height step of the stored height channel, metres."""
CHANNELS = ("red", "green", "blue", "height")
"""Stored channels of a crop, in order."""
CROP_SHAPE = (len(CHANNELS), CROP_HEIGHT_PX, CROP_WIDTH_PX)
"""Shape of one stored top crop: (channels, rows, columns)."""
SIDE_CROP_SHAPE = (len(CHANNELS), SIDE_CROP_PX, SIDE_CROP_PX)
"""Shape of one stored side crop."""
GRAY_THRESHOLD = 50
"""Gray level below which a pixel counts as floor when its height is estimated (VisionConfig's value)."""


def crop_layout() -> dict:
    """The crop layout, as recorded with datasets and weights (which must match it)."""
    return {
        "top": {"width_px": CROP_WIDTH_PX, "height_px": CROP_HEIGHT_PX, "pixel_m": CROP_PIXEL_M},
        "side": {"size_px": SIDE_CROP_PX, "window_m": SIDE_WINDOW_M, "aim_height_m": SIDE_AIM_HEIGHT_M},
        "height_unit_m": HEIGHT_UNIT_M,
        "channels": list(CHANNELS),
    }


def encode_height(height_m: np.ndarray) -> np.ndarray:
    """Heights above the floor, metres, to the stored uint8 channel (0.5 mm steps, clipped)."""
    return np.clip(np.rint(np.asarray(height_m) / HEIGHT_UNIT_M), 0, 255).astype(np.uint8)


@dataclass(frozen=True)
class CameraView:
    """A camera image with the height of every pixel above the floor.

    Attributes:
        rgb: (H, W, 3) uint8 image.
        height_m: (H, W) float32 height above the floor, metres (0 where the depth is not finite).
        camera_model: the camera's intrinsics.
        T_world_camera: 4x4 pose of the optical frame used to interpret the image.
        floor_z_m: world height of the floor, metres.
    """

    rgb: np.ndarray
    height_m: np.ndarray
    camera_model: CameraModel
    T_world_camera: np.ndarray
    floor_z_m: float

    @classmethod
    def from_images(
        cls,
        rgb: np.ndarray,
        depth_m: np.ndarray,
        camera_model: CameraModel,
        T_world_camera: np.ndarray,
        gray_threshold: int = GRAY_THRESHOLD,
        points_world: np.ndarray | None = None,
    ) -> CameraView:
        """Heights of an RGB-D image: back-projected depth minus the floor (median of dark pixels).

        Args:
            rgb: (H, W, 3) uint8 image.
            depth_m: (H, W) depth along the optical axis, metres.
            camera_model: the camera's intrinsics.
            T_world_camera: 4x4 pose of the optical frame in the world.
            gray_threshold: gray level (0-255) below which a pixel may be floor.
            points_world: ``camera_model.backproject(depth_m, T_world_camera)`` if the caller has
                it already (it is made here otherwise).
        """
        points = points_world
        if points is None:
            points = camera_model.backproject(np.asarray(depth_m, dtype=np.float64), T_world_camera)
        floor = ~threshold(rgb, gray_threshold) & np.isfinite(depth_m)
        floor_z_m = estimate_floor_z(points, floor, default_z_m=0.0)
        height = np.nan_to_num(points[..., 2] - floor_z_m, nan=0.0).astype(np.float32)
        return cls(np.ascontiguousarray(rgb, dtype=np.uint8), height, camera_model, T_world_camera, floor_z_m)

    def _sample(self, u_px: np.ndarray, v_px: np.ndarray) -> np.ndarray:
        """The stored crop at image points (u, v) (pixel-centre convention), black floor outside."""
        # Image point (u, v) = pixel index + 0.5 (see perception.camera).
        map_x, map_y = (u_px - 0.5).astype(np.float32), (v_px - 0.5).astype(np.float32)
        rgb = cv2.remap(self.rgb, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0)
        h = cv2.remap(self.height_m, map_x, map_y, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=0.0)
        return np.concatenate([rgb.transpose(2, 0, 1), encode_height(h)[None]], axis=0)

    def top_crop(self, centre_xy_m, yaw_rad: float) -> np.ndarray:
        """The top crop of a brick (meaningful for the upper camera).

        Args:
            centre_xy_m: centre of the brick's box in the world, metres.
            yaw_rad: direction of the brick's long side in the world, radians.

        Returns:
            :data:`CROP_SHAPE` uint8 (see :data:`CHANNELS`).
        """
        c, s = np.cos(yaw_rad), np.sin(yaw_rad)
        j = (np.arange(CROP_WIDTH_PX) - (CROP_WIDTH_PX - 1) / 2.0) * CROP_PIXEL_M
        i = (np.arange(CROP_HEIGHT_PX) - (CROP_HEIGHT_PX - 1) / 2.0) * CROP_PIXEL_M
        jj, ii = np.meshgrid(j, i)
        x = centre_xy_m[0] + jj * c + ii * s
        y = centre_xy_m[1] + jj * s - ii * c
        z = np.full(x.shape, self.floor_z_m + SAMPLING_PLANE_M)
        u, v = self.camera_model.project(np.stack([x, y, z], axis=-1), self.T_world_camera)
        return self._sample(u, v)

    def side_crop(self, centre_xy_m) -> np.ndarray:
        """The side crop of a brick (meaningful for the lower camera); zeros if it is not in front.

        Args:
            centre_xy_m: centre of the brick's box in the world, metres.

        Returns:
            :data:`SIDE_CROP_SHAPE` uint8 (see :data:`CHANNELS`).
        """
        aim = np.array([centre_xy_m[0], centre_xy_m[1], self.floor_z_m + SIDE_AIM_HEIGHT_M])
        depth_m = float(self.camera_model.depth_of(aim, self.T_world_camera))
        if depth_m <= 0.0:
            return np.zeros(SIDE_CROP_SHAPE, np.uint8)
        u0, v0 = (float(a) for a in self.camera_model.project(aim, self.T_world_camera))
        step_px = SIDE_WINDOW_M * self.camera_model.fx_px / depth_m / SIDE_CROP_PX
        k = (np.arange(SIDE_CROP_PX) - (SIDE_CROP_PX - 1) / 2.0) * step_px
        u, v = np.meshgrid(u0 + k, v0 + k)
        return self._sample(u, v)


def detection_box(detection) -> tuple[tuple[float, float], float]:
    """Centre (world xy, metres) and long-side yaw (radians) of a detection to crop around.

    The bounding box of everything seen (``detection.silhouette``) when the detection has one (for
    a lying brick it holds studs and slopes, like the dataset's boxes), else its footprint.
    """
    box = getattr(detection, "silhouette", None)
    if box is not None:
        return (float(box.centre_xy_m[0]), float(box.centre_xy_m[1])), float(box.yaw_rad)
    return (float(detection.xy_world_m[0]), float(detection.xy_world_m[1])), float(detection.yaw_rad)
