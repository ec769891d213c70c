"""Localization on synthetic top views (perception/localize.py, segment.py).

The images are ray-cast from the catalogue geometry (tests/perception_synth.py), so the true
poses are exact; PyBullet renders of the real meshes are in test_perception_render.py.
"""

import math

import numpy as np
import pytest
from perception_synth import PlacedBrick, render, upper_camera_pose

from legocli.catalog import BRICKS, brick
from legocli.config import CamerasConfig, VisionConfig
from legocli.perception import CameraModel, detect_bricks
from legocli.perception.detection.localize import _percentiles

MODEL = CameraModel.from_config(CamerasConfig().upper)
VISION = VisionConfig()


def _axis_error_deg(det_yaw, brick_yaw, square):
    period = math.pi / 2 if square else math.pi
    return abs(math.degrees((det_yaw - (brick_yaw + math.pi / 2) + period / 2) % period - period / 2))


def _scene(rng, robot_yaw=None):
    T = upper_camera_pose(
        rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-math.pi, math.pi) if robot_yaw is None else robot_yaw
    )
    r, a = 0.2 * math.sqrt(rng.uniform()), rng.uniform(0, 2 * math.pi)
    return T, T[0, 3] + r * math.cos(a), T[1, 3] + r * math.sin(a), rng.uniform(-math.pi, math.pi)


@pytest.mark.parametrize("index", range(len(BRICKS)))
def test_every_class_is_localized_to_a_millimetre(index):
    b = brick(index)
    rng = np.random.default_rng(100 + index)
    for _ in range(2):
        T, x, y, yaw = _scene(rng)
        rgb, depth = render(MODEL, T, [PlacedBrick(b, x, y, yaw)])
        (det,) = detect_bricks(rgb, depth, MODEL, T, VISION)
        assert math.hypot(det.xy_world_m[0] - x, det.xy_world_m[1] - y) < 0.001
        assert _axis_error_deg(det.yaw_rad, yaw, b.studs_x == b.studs_y) < 1.5
        assert -math.pi / 2 <= det.yaw_rad < math.pi / 2
        assert det.size_short_m == pytest.approx(b.size_x_m, abs=0.0025)
        assert det.size_long_m == pytest.approx(b.size_y_m, abs=0.0025)
        assert det.height_m == pytest.approx(b.height_m, abs=0.0015)
        assert det.polygon_vertices == 4
        assert not det.touches_border
        assert det.floor_z_m == pytest.approx(0.0, abs=1e-6)
        assert len(det.profile.positions_m) == len(det.profile.low_m) > 5


def test_profile_shows_the_chamfer_going_down_along_the_brick_y_axis():
    b = brick(3)  # X1_Y2_Z2_CHAMFER: studs at -y, slope down to the lip at +y
    T = upper_camera_pose(0.0, 0.0, 0.0)
    yaw = 0.3
    rgb, depth = render(MODEL, T, [PlacedBrick(b, T[0, 3], T[1, 3], yaw)])
    (det,) = detect_bricks(rgb, depth, MODEL, T, VISION)
    pos, low, high, _ = det.profile.as_arrays()
    # Profile positions run along (cos yaw_rad, sin yaw_rad); the brick's +y is (-sin yaw, cos yaw).
    along_brick_y = math.cos(det.yaw_rad - (yaw + math.pi / 2)) * pos
    stud_end, lip_end = low[along_brick_y < -0.01], low[along_brick_y > 0.02]
    assert np.all(np.abs(stud_end - b.body_height_m) < 0.002)
    assert np.all(lip_end < b.body_height_m - 0.01)
    assert high[along_brick_y < -0.01].max() == pytest.approx(b.height_m, abs=0.001)


def test_a_raised_floor_is_measured_not_assumed():
    b = brick(8)
    rng = np.random.default_rng(7)
    T, x, y, yaw = _scene(rng)
    rgb, depth = render(MODEL, T, [PlacedBrick(b, x, y, yaw)], floor_z_m=0.02)
    (det,) = detect_bricks(rgb, depth, MODEL, T, VISION)
    assert det.floor_z_m == pytest.approx(0.02, abs=1e-6)
    assert det.height_m == pytest.approx(b.height_m, abs=0.0015)
    assert math.hypot(det.xy_world_m[0] - x, det.xy_world_m[1] - y) < 0.001


def test_an_empty_floor_has_no_bricks():
    T = upper_camera_pose(0.0, 0.0, 1.0)
    rgb, depth = render(MODEL, T, [])
    assert detect_bricks(rgb, depth, MODEL, T, VISION) == []


def test_a_face_too_dark_for_the_threshold_is_found_by_depth():
    b = brick(2)
    T = upper_camera_pose(0.0, 0.0, 0.0)
    rgb, depth = render(MODEL, T, [PlacedBrick(b, T[0, 3] + 0.05, T[1, 3], 0.4)], gray=30)
    (det,) = detect_bricks(rgb, depth, MODEL, T, VISION)
    assert math.hypot(det.xy_world_m[0] - T[0, 3] - 0.05, det.xy_world_m[1] - T[1, 3]) < 0.001


def test_something_far_above_the_floor_is_not_a_brick():
    T = upper_camera_pose(0.0, 0.0, 0.0)
    rgb, depth = render(MODEL, T, [])
    rgb[100:140, 100:140] = 220  # e.g. the arm, 0.5 m above the floor
    depth[100:140, 100:140] = 2.5
    assert detect_bricks(rgb, depth, MODEL, T, VISION) == []


def test_a_brick_cut_by_the_image_border_is_flagged():
    T = upper_camera_pose(0.0, 0.0, 0.0)
    # The view's ground footprint is ~0.51 m wide: 0.25 m to the side puts the brick on the border.
    rgb, depth = render(MODEL, T, [PlacedBrick(brick(7), T[0, 3], T[1, 3] + 0.25, 0.0)])
    (det,) = detect_bricks(rgb, depth, MODEL, T, VISION)
    assert det.touches_border


def _match(dets, bricks):
    """Distance (m) from every true brick to the nearest detection."""
    xy = np.array([d.xy_world_m for d in dets])
    return [float(np.min(np.hypot(*(xy - [b.x_m, b.y_m]).T))) for b in bricks]


def test_bricks_with_clearance_are_separate_detections():
    T = upper_camera_pose(0.5, 0.5, 2.0)
    cx, cy = T[0, 3], T[1, 3]
    bricks = [
        PlacedBrick(brick(8), cx - 0.03, cy + 0.02, 0.2),
        PlacedBrick(brick(9), cx + 0.06, cy - 0.05, 1.0),
        PlacedBrick(brick(3), cx + 0.07, cy + 0.08, -2.5),
    ]
    rgb, depth = render(MODEL, T, bricks)
    dets = detect_bricks(rgb, depth, MODEL, T, VISION)
    assert len(dets) == 3
    assert max(_match(dets, bricks)) < 0.001


@pytest.mark.parametrize(
    "layout",
    [
        # An L: the end of one 1x2 against the side of another.
        [(2, 0.0, 0.0, 0.0), (2, 0.0475, 0.016, math.pi / 2)],
        # A 1x3 touching the side of a 1x2 at an angle.
        [(2, 0.1, 0.0, 0.3), (5, 0.1332, 0.01, 0.7)],
        # A 1x1 half a millimetre from a 2x2.
        [(0, -0.05, 0.0, 0.2), (9, -0.0025, 0.005, 0.5)],
    ],
)
def test_touching_bricks_are_split(layout):
    T = upper_camera_pose(0.0, 0.0, 0.4)
    bricks = [PlacedBrick(brick(k), T[0, 3] + dx, T[1, 3] + dy, yaw) for k, dx, dy, yaw in layout]
    rgb, depth = render(MODEL, T, bricks)
    dets = detect_bricks(rgb, depth, MODEL, T, VISION)
    assert len(dets) == len(bricks)
    assert max(_match(dets, bricks)) < 0.002


def test_percentiles_are_numpys_to_the_bit():
    rng = np.random.default_rng(0)
    for n in [1, 2, 3, 7, 10, 11, 40, 101]:
        for values in (rng.normal(size=n), np.round(rng.random(n), 2), np.full(n, 0.03)):
            q = (10.0, 90.0, float(rng.integers(0, 101)))
            assert np.array_equal(np.percentile(values, q), _percentiles(values, q))
    with_nan = np.array([0.01, np.nan, 0.02])
    assert all(math.isnan(p) for p in _percentiles(with_nan, (10.0, 90.0)))
