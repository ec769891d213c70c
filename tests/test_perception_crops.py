"""Crops of the brick CNN: where they look, how they are turned, what they store."""

import math

import numpy as np
import pytest
from perception_synth import PlacedBrick, render, upper_camera_pose

from legocli.catalog import brick
from legocli.config import CamerasConfig
from legocli.geometry.transforms import rot_x, rot_z, se3
from legocli.learning.scenes import T_base_camera, brick_box, camera_pose
from legocli.perception.camera import CameraModel
from legocli.perception.classification.crops import (
    CROP_HEIGHT_PX,
    CROP_PIXEL_M,
    CROP_SHAPE,
    CROP_WIDTH_PX,
    HEIGHT_UNIT_M,
    SIDE_CROP_SHAPE,
    CameraView,
    detection_box,
    encode_height,
)

UPPER = CameraModel.from_config(CamerasConfig().upper)


def _view_of(b: PlacedBrick) -> CameraView:
    T = upper_camera_pose(0.0, 0.0, 0.0)
    rgb, depth = render(UPPER, T, [b])
    return CameraView.from_images(rgb, depth, UPPER, T)


def test_encode_height_steps_and_clips():
    assert encode_height(np.array([-0.01, 0.0, 0.0105, 1.0])).tolist() == [0, 0, 21, 255]


@pytest.mark.parametrize("brick_yaw_rad", [0.0, 0.4, -1.2])
def test_top_crop_is_centred_and_turns_the_long_axis_along_the_columns(brick_yaw_rad):
    b = brick(7)  # X1_Y4_Z1: 0.031 x 0.127 x 0.038 m
    placed = PlacedBrick(b, 0.92, 0.02, brick_yaw_rad)
    long_axis_yaw = brick_yaw_rad + math.pi / 2  # the brick's y axis is its long side
    crop = _view_of(placed).top_crop((0.92, 0.02), long_axis_yaw)
    assert crop.shape == CROP_SHAPE and crop.dtype == np.uint8
    raised = crop[3] > 0.01 / HEIGHT_UNIT_M  # the body top is at 19 mm
    rows, cols = np.nonzero(raised)
    assert (cols.max() - cols.min() + 1) * CROP_PIXEL_M == pytest.approx(b.size_y_m, abs=3 * CROP_PIXEL_M)
    assert (rows.max() - rows.min() + 1) * CROP_PIXEL_M == pytest.approx(b.size_x_m, abs=3 * CROP_PIXEL_M)
    assert cols.mean() == pytest.approx((CROP_WIDTH_PX - 1) / 2, abs=1.0)
    assert rows.mean() == pytest.approx((CROP_HEIGHT_PX - 1) / 2, abs=1.0)
    assert crop[3].max() * HEIGHT_UNIT_M == pytest.approx(b.height_m, abs=0.002)


def test_top_crop_is_a_rotation_not_a_mirror_image():
    # A 1x2 brick seen with yaw 0 and with yaw pi: the same crop turned by a half turn.
    placed = PlacedBrick(brick(3), 0.9, 0.0, 0.3)  # chamfer: not symmetric along its long axis
    view = _view_of(placed)
    a = view.top_crop((0.9, 0.0), 0.3 + math.pi / 2).astype(int)
    b = view.top_crop((0.9, 0.0), 0.3 - math.pi / 2).astype(int)
    assert np.abs(a[3] - b[3][::-1, ::-1]).mean() < 2.0
    assert np.abs(a[3] - b[3]).mean() > 2.0


def test_side_crop_centres_the_brick_in_the_lower_camera():
    lower = CamerasConfig().lower
    model = CameraModel.from_config(lower)
    T = camera_pose((0.0, 0.0, 0.0), T_base_camera("lower"))
    # A flat synthetic image: mark the pixels whose rays pass near the aim point.
    u, v = model.project(np.array([0.9, 0.0, 0.025]), T)
    rgb = np.zeros((lower.height_px, lower.width_px, 3), np.uint8)
    rgb[int(v) - 1 : int(v) + 2, int(u) - 1 : int(u) + 2] = 255
    view = CameraView(rgb, np.zeros(rgb.shape[:2], np.float32), model, T, 0.0)
    crop = view.side_crop((0.9, 0.0))
    assert crop.shape == SIDE_CROP_SHAPE
    rows, cols = np.nonzero(crop[0] > 100)
    assert rows.mean() == pytest.approx(15.5, abs=2.0) and cols.mean() == pytest.approx(15.5, abs=2.0)
    behind = view.side_crop((-1.0, 0.0))
    assert not behind.any()


def test_detection_box_prefers_the_silhouette():
    class Box:
        centre_xy_m = (1.0, 2.0)
        yaw_rad = 0.5

    class Det:
        xy_world_m = (0.0, 0.0)
        yaw_rad = 0.1
        silhouette = Box()

    assert detection_box(Det()) == ((1.0, 2.0), 0.5)
    Det.silhouette = None
    assert detection_box(Det()) == ((0.0, 0.0), 0.1)


def test_brick_box_of_standing_and_lying_bricks():
    b = brick(8)  # X1_Y4_Z2
    T = se3(rot_z(0.3), np.array([1.0, 2.0, 0.0]))
    centre, yaw, long_m, short_m = brick_box(8, T)
    assert centre == pytest.approx((1.0, 2.0), abs=1e-9)
    assert math.cos(2 * (yaw - (0.3 + math.pi / 2))) == pytest.approx(1.0)
    assert (long_m, short_m) == pytest.approx((b.size_y_m, b.size_x_m))
    # Lying on a long side (a quarter turn about y): the box is height x length, shifted sideways.
    T_lying = se3(rot_z(0.3) @ rot_x(0.0) @ np.array([[0, 0, 1], [0, 1, 0], [-1, 0, 0]]), np.zeros(3))
    _, _, long_m, short_m = brick_box(8, T_lying)
    assert (long_m, short_m) == pytest.approx((b.size_y_m, b.height_m))
