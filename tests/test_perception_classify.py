"""Geometric classification (perception/classify.py) on synthetic top views and hand-made detections."""

import dataclasses
import math

import numpy as np
import pytest
from perception_synth import PlacedBrick, render, upper_camera_pose

from legocli.catalog import BRICKS, NUM_CLASSES, brick
from legocli.config import CamerasConfig, VisionConfig
from legocli.perception import CameraModel, Classification, classify_geometry, detect_bricks
from legocli.perception.classification.geometric import expected_body_top_m
from legocli.perception.fitting.match import HEIGHT_SIGMA_M

MODEL = CameraModel.from_config(CamerasConfig().upper)


def _yaw_error_deg(estimate, truth, period):
    return abs(math.degrees((estimate - truth + period / 2) % period - period / 2))


def _detect(b, x_off, y_off, yaw, robot_yaw):
    T = upper_camera_pose(0.2, -0.1, robot_yaw)
    rgb, depth = render(MODEL, T, [PlacedBrick(b, T[0, 3] + x_off, T[1, 3] + y_off, yaw)])
    (det,) = detect_bricks(rgb, depth, MODEL, T, VisionConfig())
    return det


@pytest.mark.parametrize("index", range(NUM_CLASSES))
def test_every_class_and_its_orientation(index):
    b = brick(index)
    rng = np.random.default_rng(index)
    for _ in range(3):
        yaw = rng.uniform(-math.pi, math.pi)
        det = _detect(b, rng.uniform(-0.14, 0.14), rng.uniform(-0.14, 0.14), yaw, rng.uniform(-math.pi, math.pi))
        c = classify_geometry(det)
        assert c.class_index == index
        assert c.brick is b
        assert len(c.scores) == NUM_CLASSES and sum(c.scores) == pytest.approx(1.0)
        assert c.confidence == pytest.approx(max(c.scores)) and c.confidence > 0.99
        assert c.plausible and c.pose == "standing"
        # The full brick yaw, up to the class's symmetry: a sloped brick's high end is known.
        assert _yaw_error_deg(c.brick_yaw_rad, yaw, c.yaw_period_rad) < 1.5
        assert -math.pi / 2 <= c.axis_yaw_rad < math.pi / 2
        assert c.slope_direction_sign in ((1, -1) if b.slope in ("chamfer", "fillet") else (0,))


def test_symmetry_periods():
    periods = {b.name: Classification(b.index, 1.0, (0.0,) * 11, 0.0, 0, 0.0).yaw_period_rad for b in BRICKS}
    assert periods["X1_Y1_Z2"] == periods["X2_Y2_Z2"] == pytest.approx(math.pi / 2)
    assert periods["X1_Y2_Z2"] == periods["X1_Y2_Z2_TWINFILLET"] == pytest.approx(math.pi)
    assert periods["X1_Y2_Z2_CHAMFER"] == periods["X2_Y2_Z2_FILLET"] == pytest.approx(2 * math.pi)


def test_brick_yaw_follows_the_slope_sign():
    up = Classification(3, 1.0, (0.0,) * 11, 0.25, 1, 0.0)
    down = dataclasses.replace(up, slope_direction_sign=-1)
    # Brick +y (towards the lip) along the axis: the brick frame is the axis turned by -90 deg.
    assert up.brick_yaw_rad == pytest.approx(0.25 - math.pi / 2)
    assert down.brick_yaw_rad == pytest.approx(0.25 + math.pi / 2)


def test_expected_body_top_follows_the_catalogue():
    chamfer, fillet, plain = brick(3), brick(6), brick(5)
    assert expected_body_top_m(plain, np.array([-0.04, 0.0, 0.04])) == pytest.approx([0.038] * 3)
    assert expected_body_top_m(chamfer, np.array([-0.02, chamfer.size_y_m / 2])) == pytest.approx([0.038, 0.008])
    # A concave fillet lies below the straight chord from the flat top to the lip.
    y0, y1 = fillet.flat_top_y_range_m()[1], fillet.size_y_m / 2
    mid = expected_body_top_m(fillet, np.array([(y0 + y1) / 2]))[0]
    assert mid < (0.038 + 0.008) / 2


def test_a_footprint_of_no_class_is_not_plausible():
    det = _detect(brick(9), 0.0, 0.0, 0.3, 0.0)
    merged = dataclasses.replace(det, size_short_m=0.09, size_long_m=0.10)
    c = classify_geometry(merged)
    assert not c.plausible
    assert sum(c.scores) == pytest.approx(1.0)


def test_height_is_part_of_the_evidence():
    det = _detect(brick(7), 0.05, 0.05, 1.0, 0.5)  # X1_Y4_Z1
    c = classify_geometry(det)
    assert c.class_index == 7
    taller = classify_geometry(dataclasses.replace(det, height_m=0.057))
    # A top 19 mm higher than the brick's: its surface still says X1_Y4_Z1, which pays the height term.
    assert taller.class_index == 7
    assert taller.chi2 - c.chi2 == pytest.approx((0.019 / HEIGHT_SIGMA_M) ** 2, rel=0.05)


def test_grasp_of_a_standing_brick():
    b = brick(5)  # X1_Y3_Z2
    det = _detect(b, -0.06, 0.04, 0.8, 2.0)
    c = classify_geometry(det)
    assert (c.pose, c.rest) == ("standing", "standing")
    assert c.centre_xy_world_m == pytest.approx(det.xy_world_m, abs=1e-9)
    # Close across the short side (the brick's x axis), at the top of the studs.
    assert c.grasp_width_m == pytest.approx(b.size_x_m, abs=1e-4)
    assert c.grasp_height_m == pytest.approx(b.height_m, abs=1e-4)
    assert _yaw_error_deg(c.grasp_yaw_rad, det.yaw_rad + math.pi / 2, math.pi) < 1e-6
    R = c.R_world_brick
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-9)
    assert R[2, 2] == pytest.approx(1.0)


def test_a_detection_without_samples_is_classified_as_standing_from_its_profiles():
    b = brick(3)  # X1_Y2_Z2_CHAMFER
    yaw = 0.7
    det = dataclasses.replace(_detect(b, 0.03, -0.02, yaw, 1.0), samples=None)
    c = classify_geometry(det)
    assert c.class_index == 3 and c.pose == "standing" and c.plausible
    assert _yaw_error_deg(c.brick_yaw_rad, yaw, c.yaw_period_rad) < 1.5
    assert c.centre_xy_world_m == det.xy_world_m
