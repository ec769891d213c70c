"""The mission's landmark re-localization (mission/relocalize.py): bias updates, the loop's estimate, reports.

A stand-in rig holds what :class:`Relocalizer` reads (config, map, upper camera, control loop, bias
filter); the depth images are rendered in a real scene with the baskets, from a known true pose.
"""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from legocli.config import ROBOT_URDF, Config
from legocli.control.estimator import PoseEstimate
from legocli.control.pose_bias import BiasCorrectedSensor, PoseBiasFilter
from legocli.formats.urdf_frames import fixed_transform
from legocli.kinematics.names import CARRY_Q_RAD
from legocli.mission.relocalize import Relocalizer
from legocli.mission.results import BrickReport
from legocli.mission.task import BrickTask
from legocli.perception.camera import CameraModel
from legocli.perception.landmarks import reproject_xy
from legocli.sim.camera import render
from legocli.sim.scene import Scene

CFG = Config()
BASKETS = [(-1.0, -2.0), (0.0, -2.0), (1.0, -2.0)]
BIAS = (0.007, -0.007, 0.01)  # the default profile's size: 1 cm and 10 mrad


class _Log:
    def __init__(self):
        self.events = []

    def event(self, kind, message, area=None):
        self.events.append((kind, message))


class _Estimator:
    def __init__(self, pose):
        self.pose = PoseEstimate(*pose)

    def reset(self, x, y, yaw):
        self.pose = PoseEstimate(x, y, yaw)


class _Loop:
    control_dt_s = CFG.sim.control_dt_s
    mission_time_s = 12.0

    def __init__(self, pose):
        self.estimator = _Estimator(pose)

    @property
    def pose(self):
        return self.estimator.pose


def _rig(est_pose, pose_bias):
    eyes = SimpleNamespace(
        upper_model=CameraModel.from_config(CFG.cameras.upper),
        T_base_upper=fixed_transform(ROBOT_URDF, "base_link", "upper_camera_link"),
    )
    loop = _Loop(est_pose)
    rig = SimpleNamespace(cfg=CFG, map=SimpleNamespace(baskets_xy=BASKETS), eyes=eyes, loop=loop, pose_bias=pose_bias)
    rig.estimated_pose = lambda: (loop.pose.x_m, loop.pose.y_m, loop.pose.yaw_rad)
    return rig


@pytest.fixture(scope="module")
def basket_view():
    """The upper camera's depth from 0.85 m in front of the middle basket, and the true base pose."""
    with Scene(CFG, []) as scene:
        scene.add_baskets(BASKETS)
        robot = scene.add_robot(0.02, -2.0 + 0.85, -math.pi / 2 + 0.01)
        robot.reset_arm(CARRY_Q_RAD, 0.085)
        scene.step(60)
        _, depth = render(scene.client, robot.T_world_link("upper_camera_link"), CFG.cameras.upper)
        return depth, robot.true_base_pose()


def _biased(pose, bias=BIAS):
    return tuple(p + b for p, b in zip(pose, bias, strict=True))


def _report(xy):
    return BrickReport(
        area=1, estimated_class=0, class_confidence=1.0, estimated_xy_m=xy, estimated_yaw_rad=0.3, seen_at_s=1.0
    )


def test_a_basket_rim_corrects_the_estimate_the_loop_and_the_reports_made_before(basket_view):
    depth, true = basket_view
    est = _biased(true)  # the sensor's bias, nothing taken off yet
    rig, log = _rig(est, PoseBiasFilter()), _Log()
    relocalizer = Relocalizer(rig, log)
    # A brick reported earlier, elsewhere: seen 0.9 m ahead of a pose estimated with the same bias.
    look_true = (2.0, 1.0, -2.7)  # a heading where the yaw's shift adds to the offset's
    brick_true = reproject_xy((0.9, 0.05), (0.0, 0.0, 0.0), look_true)
    look_est = _biased(look_true)
    brick_seen = reproject_xy(brick_true, look_true, look_est)  # where the biased estimate put it
    assert math.dist(brick_seen, brick_true) > 0.012
    task = BrickTask(_report(brick_seen))
    relocalizer.track(task, relocalizer.frame(look_est))
    assert task.report.estimated_xy_m == pytest.approx(brick_seen)  # nothing known yet: unchanged

    corrected = relocalizer.observe(depth, est, CFG.base.arrival_check_time_s)
    assert math.dist(corrected[:2], true[:2]) < 0.002 and abs(corrected[2] - true[2]) < 0.002
    assert rig.estimated_pose() == pytest.approx(corrected)  # the loop's estimate moved alike
    assert np.allclose(rig.pose_bias.bias, BIAS, atol=0.002)
    assert math.dist(task.report.estimated_xy_m, brick_true) < 0.003
    assert task.report.estimated_yaw_rad == pytest.approx(0.3 - BIAS[2], abs=0.002)
    assert [kind for kind, _ in log.events] == ["relocalized"]
    # A sensor corrected by the filter now reads about the truth.
    sensor = BiasCorrectedSensor(SimpleNamespace(read=lambda: _biased(true)), rig.pose_bias)
    assert math.dist(sensor.read()[:2], true[:2]) < 0.002


def test_a_measurement_far_from_a_confident_bias_estimate_is_refused(basket_view):
    depth, true = basket_view
    confident = PoseBiasFilter(prior_sigma=(0.001, 0.001, 0.001))
    confident.bias = -np.array(BIAS)  # sure of the opposite bias, which it takes off the readings
    rig, log = _rig(_biased(true, tuple(2 * b for b in BIAS)), confident), _Log()
    est = rig.estimated_pose()
    assert Relocalizer(rig, log).observe(depth, est, CFG.base.arrival_check_time_s) == est
    assert rig.estimated_pose() == est and np.array_equal(confident.bias, -np.array(BIAS)) and confident.refused == 1
    assert [kind for kind, _ in log.events] == ["landmark_refused"]


def test_without_a_bias_filter_nothing_is_corrected_or_moved(basket_view):
    depth, true = basket_view
    rig, log = _rig(_biased(true), None), _Log()
    relocalizer = Relocalizer(rig, log)
    task = BrickTask(_report((1.0, 2.0)))
    relocalizer.track(task, None)
    est = rig.estimated_pose()
    assert not relocalizer.active and relocalizer.observe(depth, est, 0.5) == est
    assert task.report.estimated_xy_m == (1.0, 2.0) and not log.events


def test_a_view_without_a_rim_changes_nothing(basket_view):
    depth, true = basket_view
    rig, log = _rig(_biased(true), PoseBiasFilter()), _Log()
    est = rig.estimated_pose()
    assert Relocalizer(rig, log).observe(np.zeros_like(depth), est, 0.5) == est  # a frame lost by the camera
    assert not rig.pose_bias.bias.any() and not log.events


def test_an_unbiased_sensor_is_left_alone(basket_view):
    # The look measures a bias of about nothing: the estimate is kept, not taken off the readings,
    # so the pose and the reports gain no noise of its own.
    depth, true = basket_view
    rig, log = _rig(true, PoseBiasFilter()), _Log()
    relocalizer = Relocalizer(rig, log)
    task = BrickTask(_report((1.0, 2.0)))
    relocalizer.track(task, None)
    assert relocalizer.observe(depth, true, CFG.base.arrival_check_time_s) == true
    assert rig.pose_bias.accepted == 1 and not rig.pose_bias.significant
    assert rig.pose_bias.applied == (0.0, 0.0, 0.0) and task.report.estimated_xy_m == (1.0, 2.0)
    assert [kind for kind, _ in log.events] == ["relocalized"] and "not significant" in log.events[0][1]
