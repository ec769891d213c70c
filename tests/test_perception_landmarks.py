"""Re-localization from baskets' rims (perception/landmarks.py) and the bias filter (control/pose_bias.py)."""

import math

import numpy as np
import pytest

from legocli.config import ROBOT_URDF, Config
from legocli.control.pose_bias import PoseBiasFilter
from legocli.formats.urdf_frames import fixed_transform
from legocli.formats.world import BrickPlacement
from legocli.geometry.transforms import se3_from_se2
from legocli.kinematics.names import CARRY_Q_RAD
from legocli.perception.camera import CameraModel
from legocli.perception.landmarks import BoxLandmark, LandmarkSettings, _fit, relocalize_from_boxes, reproject_xy
from legocli.sim import camera_noise as noise
from legocli.sim.camera import render
from legocli.sim.scene import Scene

CFG = Config()
BASKETS = [(-1.0, -2.0), (0.0, -2.0), (1.0, -2.0)]
B = CFG.baskets
LANDMARKS = [BoxLandmark(xy, B.inner_size_m / 2, B.wall_thickness_m, B.wall_height_m) for xy in BASKETS]
T_BASE_UPPER = fixed_transform(ROBOT_URDF, "base_link", "upper_camera_link")
UPPER = CameraModel.from_config(CFG.cameras.upper)


def _upper_depth(robot_pose, bricks=()):
    """The upper camera's depth image from a robot pose, in a scene with three baskets; and the true pose."""
    placements = [BrickPlacement(2, 1, p, (0, 0, 0, 1), "standing", (1, 0, 0, 1)) for p in bricks]
    with Scene(CFG, placements) as scene:
        scene.add_baskets(BASKETS)
        robot = scene.add_robot(*robot_pose)
        robot.reset_arm(CARRY_Q_RAD, 0.085)
        scene.step(60)
        _, depth = render(scene.client, robot.T_world_link("upper_camera_link"), CFG.cameras.upper)
        return depth, robot.true_base_pose()


def _parked(basket_xy, side_rad, distance_m=0.85, yaw_error_rad=0.0):
    """Base pose ``distance_m`` from a basket on one side, facing it (the basket stop pose)."""
    x = basket_xy[0] + distance_m * math.cos(side_rad)
    y = basket_xy[1] + distance_m * math.sin(side_rad)
    return (x, y, side_rad + math.pi + yaw_error_rad)


@pytest.mark.parametrize(
    ("basket", "side", "stop_error", "bias"),
    [
        (1, math.pi / 2, (0.02, 0.0, 0.02), (0.014, -0.014, 0.02)),
        (0, 2.2, (-0.02, 0.01, -0.015), (-0.01, 0.0, -0.01)),
        (2, 1.2, (0.0, -0.02, 0.0), (0.0, 0.02, -0.02)),
    ],
)
def test_a_basket_rim_corrects_a_biased_pose_estimate(basket, side, stop_error, bias):
    x, y, yaw = _parked(BASKETS[basket], side, 0.85 + stop_error[0], stop_error[2])
    bxy = BASKETS[basket]
    # a brick in the basket and one beside it, as after some deliveries and a missed drop
    depth, true = _upper_depth((x + stop_error[1], y, yaw), bricks=[(bxy[0] + 0.05, bxy[1] - 0.04, 0.012)])
    depth = noise.add_depth_noise(depth, 0.001, np.random.default_rng(0))  # the harsh profile's depth noise
    est = (true[0] + bias[0], true[1] + bias[1], true[2] + bias[2])
    c = relocalize_from_boxes(depth, UPPER, T_BASE_UPPER, est, LANDMARKS)
    assert c.found and c.landmark == basket and c.points > 1000
    error_xy = math.dist(c.corrected_pose[:2], true[:2])
    error_yaw = abs(c.corrected_pose[2] - true[2])
    bias_xy = math.hypot(bias[0], bias[1])
    assert error_xy < 0.002 and error_xy < bias_xy / 5
    assert error_yaw < 0.002 and error_yaw < abs(bias[2]) / 5
    cam = (se3_from_se2(*c.corrected_pose) @ T_BASE_UPPER)[:2, 3]
    true_cam = (se3_from_se2(*true) @ T_BASE_UPPER)[:2, 3]
    assert np.linalg.norm(cam - true_cam) < 0.001  # where the camera is: what brick positions need
    sd = np.sqrt(np.diag(c.covariance))
    assert np.all(sd < 0.005) and np.all(sd > 0)
    assert c.offset == pytest.approx(bias, abs=0.002)  # it measured the bias


def test_without_a_rim_in_view_or_without_depth_nothing_is_corrected():
    depth, true = _upper_depth((3.0, 2.0, 0.3))  # an area far from the baskets
    est = (true[0] + 0.01, true[1], true[2])
    for image in (depth, np.zeros_like(depth)):  # the floor only; a frame lost by the camera
        c = relocalize_from_boxes(image, UPPER, T_BASE_UPPER, est, LANDMARKS)
        assert not c.found and c.reason == "no landmark's rim in view"
        assert c.corrected_pose == est and np.all(np.isinf(c.covariance))


def test_a_rim_seen_along_one_wall_only_is_refused():
    # The camera's view centre 0.35 m beside the basket's centre: one wall and the ends of two.
    x, y, yaw = _parked(BASKETS[1], math.pi / 2, 0.85)
    depth, true = _upper_depth((x + 0.35, y, yaw))
    c = relocalize_from_boxes(depth, UPPER, T_BASE_UPPER, true, LANDMARKS)
    assert not c.found and c.reason == "landmark's rim seen along one wall only" and c.points > 0


def _square_points(box, n_per_wall=400, rng=None):
    """Points spread over the walls' top faces of a box (world frame)."""
    rng = rng or np.random.default_rng(0)
    a, t = box.wall_centre_half_m, box.wall_thickness_m
    along = rng.uniform(-a - t / 2, a + t / 2, size=(4, n_per_wall))
    across = rng.uniform(-t / 2, t / 2, size=(4, n_per_wall))
    walls = [
        np.stack([a + across[0], along[0]], 1),
        np.stack([-a + across[1], along[1]], 1),
        np.stack([along[2], a + across[2]], 1),
        np.stack([along[3], -a + across[3]], 1),
    ]
    return np.concatenate(walls) + np.asarray(box.centre_xy_m)


def test_the_fit_recovers_a_known_correction_despite_a_brick_at_rim_height():
    box = LANDMARKS[1]
    true_pts = _square_points(box)
    clutter = np.random.default_rng(1).uniform(-0.02, 0.02, size=(300, 2)) + np.array([0.08, -2.05])
    # The robot's estimated frame is off: points appear at R(-a) (p - c) - d + c.
    a, d = 0.018, np.array([0.012, -0.009])
    c = np.asarray(box.centre_xy_m)
    R = np.array([[math.cos(a), math.sin(a)], [-math.sin(a), math.cos(a)]])
    seen = (np.concatenate([true_pts, clutter]) - c) @ R.T - d + c
    dx, dy, dyaw, _, rms = _fit(seen, box, LandmarkSettings())
    assert dyaw == pytest.approx(a, abs=6e-4)  # of 18 mrad; Huber alone: 6.6 mrad off
    # The correction maps seen points back: c + R(dyaw)(p - c) + (dx, dy).
    back = (seen[:5] - c) @ np.array([[math.cos(dyaw), -math.sin(dyaw)], [math.sin(dyaw), math.cos(dyaw)]]).T
    assert np.allclose(back + c + (dx, dy), true_pts[:5], atol=5e-4)
    assert rms < 0.004


def test_reproject_moves_a_point_with_the_base_frame():
    est, true = (1.0, 2.0, 0.5), (1.01, 1.99, 0.52)
    p_base = np.array([0.9, 0.1])
    c, s = math.cos(est[2]), math.sin(est[2])
    seen = (est[0] + c * p_base[0] - s * p_base[1], est[1] + s * p_base[0] + c * p_base[1])
    c, s = math.cos(true[2]), math.sin(true[2])
    really = (true[0] + c * p_base[0] - s * p_base[1], true[1] + s * p_base[0] + c * p_base[1])
    assert reproject_xy(seen, est, true) == pytest.approx(really, abs=1e-12)
    assert reproject_xy(seen, est, est) == pytest.approx(seen, abs=1e-12)


def test_the_bias_filter_fuses_looks_refuses_an_outlier_and_corrects_anywhere():
    rng = np.random.default_rng(3)
    bias = np.array([0.012, -0.007, 0.015])
    f = PoseBiasFilter()
    sd = np.array([0.001, 0.001, 0.001])
    for k in range(6):
        true = np.array([rng.uniform(-4, 4), rng.uniform(-3, 3), rng.uniform(-3, 3)])
        measured = true + rng.normal(size=3) * sd
        assert f.update(tuple(true + bias), tuple(measured), np.diag(sd**2), time_s=10.0 * k)
    assert np.allclose(f.bias, bias, atol=0.0015) and max(f.sigma) < 0.001
    assert not f.update((0.0, 0.0, 0.0), (0.05, 0.0, 0.0), np.diag(sd**2))  # 5 cm off: another landmark
    assert f.refused == 1 and f.accepted == 6
    raw = (2.0 + bias[0], 1.0 + bias[1], 0.3 + bias[2])
    assert f.correct(raw) == pytest.approx((2.0, 1.0, 0.3), abs=0.0015)
    assert PoseBiasFilter().correct((1.0, 2.0, 3.0)) == (1.0, 2.0, 3.0)


def test_the_bias_filter_takes_off_only_a_significant_bias():
    rng = np.random.default_rng(4)
    sd = np.array([0.003, 0.003, 0.003])
    unbiased = PoseBiasFilter()
    for _ in range(8):  # looks at an unbiased sensor, as noisy as the filter is told
        true = rng.uniform(-3, 3, size=3)
        assert unbiased.update(tuple(true + rng.normal(size=3) * sd), tuple(true), np.diag(sd**2))
    assert not unbiased.significant and unbiased.correct((1.0, 2.0, 3.0)) == (1.0, 2.0, 3.0)
    biased = PoseBiasFilter()
    biased.update((0.01, 0.0, 0.01), (0.0, 0.0, 0.0), np.diag(sd**2))
    assert biased.significant and biased.applied == pytest.approx((0.01, 0.0, 0.01), abs=1e-4)
