"""FaultInjector (sim/faults.py) and Grasp.drop in PyBullet: each fault, its record, its determinism."""

import math
from dataclasses import replace

import numpy as np
import pybullet as pb
import pytest

from legocli.config import FAULT_PROFILES, Config, FaultConfig
from legocli.formats.world import BrickPlacement
from legocli.kinematics.names import CARRY_Q_RAD
from legocli.sim.faults import FAULT_KINDS, FaultInjector
from legocli.sim.grasp import Grasp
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


def _injector(faults, seed=0, grasp=None, bricks_xy=((2.0, 0.0), (2.06, 0.12))):
    scene, robot = _scene(bricks_xy)
    return FaultInjector(scene, robot, faults, np.random.default_rng(seed), grasp), scene, robot


def _pose(scene, body):
    pos, orn = pb.getBasePositionAndOrientation(body, physicsClientId=scene.client)
    return np.array(pos), np.array(orn)


def test_no_faults_changes_nothing_and_records_nothing():
    inj, scene, robot = _injector(FaultConfig())
    with scene:
        for k in range(600):
            inj.on_control_step(k / 60)
        assert inj.perturb_pose_reading(1.0, 2.0, 0.5) == (1.0, 2.0, 0.5)
        rgb, depth = np.zeros((8, 8, 3), np.uint8), np.ones((8, 8), np.float32)
        out_rgb, out_depth = inj.perturb_image(rgb, depth)
        assert out_rgb is rgb and out_depth is depth
        before = _pose(scene, scene.brick_bodies[0])
        assert not inj.nudge_brick(scene.brick_bodies[0])
        assert np.array_equal(_pose(scene, scene.brick_bodies[0])[0], before[0])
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


def test_nudge_moves_the_brick_by_its_distance_and_overlaps_nothing():
    faults = FaultConfig(nudge_probability=0.999, nudge_distance_m=0.04, nudge_yaw_rad=0.3)
    inj, scene, _ = _injector(faults, seed=3)
    with scene:
        body = inj.nearest_brick((2.01, 0.0))
        assert body == scene.brick_bodies[0]
        before, orn0 = _pose(scene, body)
        assert inj.nudge_brick_near((2.01, 0.0))
        after, orn1 = _pose(scene, body)
        assert math.hypot(*(after - before)[:2]) == pytest.approx(0.04, abs=1e-9)
        assert after[2] == pytest.approx(before[2])
        turn = abs(2 * math.atan2(orn1[2], orn1[3]) - 2 * math.atan2(orn0[2], orn0[3]))
        assert turn <= 0.3 + 1e-6
        assert not pb.getClosestPoints(body, scene.brick_bodies[1], 0.0, physicsClientId=scene.client)
        assert inj.records[-1].kind == "brick_nudge" and "brick 0 (class 0)" in inj.records[-1].detail


def test_nudge_happens_with_its_probability_and_never_into_a_neighbour():
    faults = FaultConfig(nudge_probability=0.3, nudge_distance_m=0.05)
    # Two bricks 6 cm apart: half the directions would push one into the other.
    inj, scene, _ = _injector(faults, seed=11, bricks_xy=((2.0, 0.0), (2.0, 0.06)))
    with scene:
        a, b = scene.brick_bodies
        moved = 0
        for _ in range(200):
            moved += inj.nudge_brick(a)
            assert not pb.getClosestPoints(a, b, 0.0, physicsClientId=scene.client)
        assert 40 <= moved <= 80


def test_nudge_is_deterministic():
    finals = []
    for _ in range(2):
        inj, scene, _ = _injector(DEFAULT, seed=5)
        with scene:
            for _ in range(20):
                inj.nudge_brick(scene.brick_bodies[0])
            finals.append((_pose(scene, scene.brick_bodies[0])[0].tolist(), [r.detail for r in inj.records]))
    assert finals[0] == finals[1]


def _held_brick(faults, seed):
    """An injector with a real grasp holding brick 0 at the carry pose (the attach contact is faked)."""
    scene, robot = _scene(((2.0, 0.0),))
    body = scene.brick_bodies[0]
    tcp = robot.T_world_link("tcp_link")[:3, 3]
    pb.resetBasePositionAndOrientation(body, tcp.tolist(), [0, 0, 0, 1], physicsClientId=scene.client)
    grasp = Grasp(robot, [body])
    grasp.touching_both_fingers = lambda: body
    assert grasp.attach()
    return FaultInjector(scene, robot, faults, np.random.default_rng(seed), grasp), scene, grasp, body


def test_grasp_slip_drops_the_brick_which_falls_and_collides_again():
    inj, scene, grasp, body = _held_brick(FaultConfig(grasp_slip_per_s=0.5), seed=0)
    with scene:
        z0 = _pose(scene, body)[0][2]
        for k in range(1, 20 * 60):
            scene.step(2)
            inj.on_control_step(k / 60)
            if grasp.slipped():
                break
        assert grasp.slipped() and grasp.held == body
        assert [r.kind for r in inj.records] == ["grasp_slip"] and "brick 0" in inj.records[0].detail
        for k in range(120):
            scene.step(2)
            inj.on_control_step(20 + k / 60)
        assert _pose(scene, body)[0][2] < z0 - 0.3  # it fell
        assert grasp._falling is None  # clear of the fingers: collisions are back
        assert grasp.release() == body and grasp.held is None and not grasp.slipped()
        assert grasp.drop() is None


class _FakeGrasp:
    """Holds a brick until dropped; picks it up again on ``regrip``. No physics."""

    def __init__(self):
        self.held, self.dropped = 1, False

    def slipped(self):
        return self.dropped

    def drop(self):
        self.dropped = True
        return self.held

    def update(self):
        pass

    def regrip(self, body):
        self.held, self.dropped = body, False


def test_grasp_slip_time_follows_its_rate():
    # p = 0.5 per second: the carrying time until a slip is exponential with mean 1 / ln 2 s.
    fake = _FakeGrasp()
    inj, scene, _ = _injector(FaultConfig(grasp_slip_per_s=0.5), seed=1, grasp=fake)
    with scene:
        times, t = [], 0.0
        for carry in range(400):
            fake.regrip(100 + carry)  # a new brick: a new carry
            inj.on_control_step(t)
            start = t
            while not fake.slipped():
                t += 1 / 60
                inj.on_control_step(t)
            times.append(t - start)
        assert np.mean(times) == pytest.approx(1 / math.log(2), rel=0.12)
        assert np.mean(np.array(times) <= 1.0 + 1e-9) == pytest.approx(0.5, abs=0.07)
        assert inj.counts()["grasp_slip"] == 400


def test_no_slip_without_the_fault_and_the_same_slip_twice_with_it():
    inj, scene, grasp, _ = _held_brick(FaultConfig(), seed=0)
    with scene:
        for k in range(1, 600):
            inj.on_control_step(k / 60)
        assert not grasp.slipped() and inj.records == []
    slips = []
    for _ in range(2):
        inj, scene, grasp, _ = _held_brick(replace(DEFAULT, grasp_slip_per_s=0.3), seed=9)
        with scene:
            for k in range(1, 60 * 60):
                inj.on_control_step(k / 60)
                if grasp.slipped():
                    break
            slips.append(inj.summary())
    assert slips[0] == slips[1] and slips[0][-1]["kind"] == "grasp_slip"
