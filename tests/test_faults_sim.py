"""FaultInjector (sim/faults.py) in PyBullet: wheel, pose and camera faults, their records, their determinism.

The faults at random times (nudges, slips, early releases, outages) are tested in test_fault_schedule.py.
"""

import math

import numpy as np
import pybullet as pb
import pytest

from legocli.config import FAULT_PROFILES, Config, FaultConfig
from legocli.formats.world import BrickPlacement
from legocli.kinematics.names import CARRY_Q_RAD
from legocli.sim.faults import FAULT_KINDS, FaultInjector
from legocli.sim.scene import Scene

WHITE = (1.0, 1.0, 1.0, 1.0)
DEFAULT = FAULT_PROFILES["default"]


def _scene(bricks_xy=((2.0, 0.0), (2.06, 0.12))):
    placements = [
        BrickPlacement(k % 11, 1, (x, y, 0.0), (0, 0, 0, 1), "standing", WHITE) for k, (x, y) in enumerate(bricks_xy)
    ]
    scene = Scene(Config(), placements)
    robot = scene.add_robot(0.0, 0.0, 0.0)
    robot.reset_arm(CARRY_Q_RAD, 0.085)
    scene.step(30)
    return scene, robot


def _injector(faults, seed=0, bricks_xy=((2.0, 0.0), (2.06, 0.12))):
    scene, robot = _scene(bricks_xy)
    return FaultInjector(scene, robot, faults, np.random.default_rng(seed)), scene, robot


def test_no_faults_changes_nothing_and_records_nothing():
    inj, scene, robot = _injector(FaultConfig())
    with scene:
        for k in range(600):
            inj.on_control_step(k / 60)
        assert inj.perturb_pose_reading(1.0, 2.0, 0.5) == (1.0, 2.0, 0.5)
        rgb, depth = np.zeros((8, 8, 3), np.uint8), np.ones((8, 8), np.float32)
        out_rgb, out_depth = inj.perturb_image(rgb, depth)
        assert out_rgb is rgb and out_depth is depth
        assert inj.records == [] and inj.counts() == dict.fromkeys(FAULT_KINDS, 0)


def test_wheel_friction_changes_at_random_times_within_its_range():
    faults = FaultConfig(
        wheel_friction_scale_min=0.3, wheel_friction_scale_max=0.6, wheel_friction_change_interval_s=2.0
    )
    inj, scene, robot = _injector(faults, seed=4)
    with scene:
        nominal = [pb.getDynamicsInfo(robot.body, j, physicsClientId=scene.client)[1] for j in robot.wheels]
        for k in range(60 * 60):
            inj.on_control_step(k / 60)
        changes = [r for r in inj.records if r.kind == "wheel_friction"]
        assert 15 <= len(changes) <= 50  # about 60 s / 2 s
        times = [r.time_s for r in changes]
        assert times == sorted(times) and len(set(times)) > 10
        now = [pb.getDynamicsInfo(robot.body, j, physicsClientId=scene.client)[1] for j in robot.wheels]
        for f, f0 in zip(now, nominal, strict=True):
            assert 0.3 * f0 - 1e-9 <= f <= 0.6 * f0 + 1e-9


def test_pose_bias_is_constant_and_noise_has_its_sigma():
    faults = FaultConfig(pose_bias_xy_m=0.02, pose_bias_yaw_rad=0.01, pose_noise_xy_m=0.005, pose_noise_yaw_rad=0.002)
    inj, scene, _ = _injector(faults, seed=2)
    with scene:
        readings = np.array([inj.perturb_pose_reading(1.0, -1.0, 0.3) for _ in range(20000)])
        bias = readings.mean(axis=0) - (1.0, -1.0, 0.3)
        assert math.hypot(bias[0], bias[1]) == pytest.approx(0.02, abs=2e-4)
        assert abs(bias[2]) == pytest.approx(0.01, abs=1e-4)
        assert readings.std(axis=0) == pytest.approx([0.005, 0.005, 0.002], rel=0.05)
        assert [r.kind for r in inj.records] == ["pose_bias"] and inj.records[0].time_s == 0.0


def test_wrapped_pose_sensor_adds_the_bias():
    class Exact:
        def read(self):
            return (0.0, 0.0, 0.0)

    inj, scene, _ = _injector(FaultConfig(pose_bias_xy_m=0.01), seed=1)
    with scene:
        x, y, yaw = inj.wrap_pose_sensor(Exact()).read()
        assert math.hypot(x, y) == pytest.approx(0.01) and yaw == 0.0


def test_camera_faults_degrade_images_deterministically():
    rgb = np.zeros((64, 64, 3), np.uint8)
    rgb[20:40, 20:40] = 180
    depth = np.full((64, 64), 3.0, np.float32)
    outs = []
    for _ in range(2):
        inj, scene, _ = _injector(DEFAULT, seed=7)
        with scene:
            inj.on_control_step(1.5)
            outs.append((*inj.perturb_image(rgb, depth), inj.records[-1]))
    (rgb_a, depth_a, rec_a), (rgb_b, depth_b, rec_b) = outs
    assert np.array_equal(rgb_a, rgb_b) and np.array_equal(depth_a, depth_b) and rec_a == rec_b
    assert rgb_a.dtype == np.uint8 and rgb_a.shape == rgb.shape and depth_a.dtype == np.float32
    assert not np.array_equal(rgb_a, rgb) and rgb[0, 0, 0] == 0  # the input is left alone
    assert rec_a.kind == "camera" and rec_a.time_s == 1.5 and f"blur {DEFAULT.blur_kernel_px} px" in rec_a.detail
    assert float((depth_a - depth).std()) == pytest.approx(DEFAULT.depth_noise_m, rel=0.1)
