"""Steady phases of a motion take longer physics steps; the clock still counts fixed steps."""

from __future__ import annotations

import dataclasses

import numpy as np
import pybullet as pb

from legocli.config import Config
from legocli.control.estimator import PoseEstimate
from legocli.kinematics.names import CARRY_Q_RAD
from legocli.mission.clock import ControlLoop
from legocli.mission.drive import BaseDriver, _steady_window
from legocli.sim.scene import Scene
from legocli.sim.sensors import PoseSensor


def _rig(stride: int):
    cfg = Config()
    cfg = cfg.replace(sim=dataclasses.replace(cfg.sim, steady_stride=stride))
    scene = Scene(cfg, [])
    robot = scene.add_robot(0.0, 0.0, 0.0)
    robot.reset_arm(CARRY_Q_RAD, 0.085)
    scene.step(60)
    sensor = PoseSensor(robot, np.random.default_rng(0), 0.0, 0.0)
    return cfg, scene, ControlLoop(cfg, scene, sensor, PoseEstimate(0.0, 0.0, 0.0))


def test_a_strided_step_advances_the_clock_by_the_same_fixed_steps():
    cfg, scene, loop = _rig(2)
    with scene:
        calls = []
        original = pb.stepSimulation
        pb.stepSimulation = lambda **kw: calls.append(1) or original(**kw)
        try:
            loop.step(0.0, 0.0, steady=True)
            assert (scene.steps, len(calls)) == (60 + 2, 1)
            loop.step(0.0, 0.0)
            assert (scene.steps, len(calls)) == (60 + 4, 3)
        finally:
            pb.stepSimulation = original
        assert pb.getPhysicsEngineParameters(physicsClientId=scene.client)["fixedTimeStep"] == cfg.sim.physics_dt_s


def test_a_drive_with_steady_steps_ends_where_one_with_every_step_does():
    ends = []
    for stride in (1, 2):
        _, scene, loop = _rig(stride)
        with scene:
            driver = BaseDriver(loop, loop.cfg.base)
            driver.move_to(1.5, 0.5, 0.3)
            ends.append(loop.robot.true_base_pose())
    (x1, y1, yaw1), (x2, y2, yaw2) = ends
    assert abs(x1 - x2) < 0.005 and abs(y1 - y2) < 0.005 and abs(yaw1 - yaw2) < 0.005


def test_the_steady_window_leaves_out_the_ramps():
    assert _steady_window(100, 0.25, 1 / 60, ramps_down=True) == (15, 85)
    assert _steady_window(100, 0.25, 1 / 60, ramps_down=False) == (15, 100)
    first, last = _steady_window(10, 0.25, 1 / 60, ramps_down=True)
    assert first >= last  # too short to have a steady part


def _turn_rig(turn_stride: int):
    cfg, scene, loop = _rig(2)
    cfg = cfg.replace(sim=dataclasses.replace(cfg.sim, turn_stride=turn_stride))
    loop.cfg = cfg
    return cfg, scene, ControlLoop(cfg, scene, loop.sensor, PoseEstimate(0.0, 0.0, 0.0))


def test_a_steady_turn_step_spans_two_periods_in_one_long_physics_step():
    cfg, scene, loop = _turn_rig(4)
    with scene:
        calls = []
        original = pb.stepSimulation
        pb.stepSimulation = lambda **kw: calls.append(1) or original(**kw)
        try:
            assert loop.turn_step(0.0, steady_ahead=5) == 2
            assert (scene.steps, len(calls)) == (60 + 4, 1)
            assert loop.turn_step(0.0, steady_ahead=1) == 1  # one period left: not two
            assert (scene.steps, len(calls)) == (60 + 6, 2)
            assert loop.turn_step(0.0, steady_ahead=0) == 1  # a ramp: every physics step
            assert (scene.steps, len(calls)) == (60 + 8, 4)
        finally:
            pb.stepSimulation = original


def test_a_turn_at_30_hz_ends_near_where_one_at_60_hz_does():
    # The velocity motors fall a little further short of their target speed at longer physics
    # steps (a 2 rad turn ends 20 mrad short at 60 Hz, 45 mrad at 30 Hz): the arrival check's
    # heading correction takes that up in a mission.
    ends = []
    for turn_stride in (2, 4):
        _, scene, loop = _turn_rig(turn_stride)
        with scene:
            BaseDriver(loop, loop.cfg.base).turn_to(2.0, loop.cfg.base.turn_rate_first_radps)
            ends.append(loop.robot.true_base_pose())
    (x1, y1, yaw1), (x2, y2, yaw2) = ends
    assert abs(x1 - x2) < 0.005 and abs(y1 - y2) < 0.005 and abs(yaw1 - yaw2) < 0.04


def test_the_base_pose_is_read_once_per_physics_step_and_again_after_a_reset():
    cfg, scene, loop = _rig(1)
    with scene:
        robot = scene.robot
        calls = []
        original = pb.getBasePositionAndOrientation
        pb.getBasePositionAndOrientation = lambda *a, **kw: calls.append(1) or original(*a, **kw)
        try:
            first = robot.base_com_pose()
            assert robot.base_com_pose() == first and robot.true_base_pose() and len(calls) == 1
            scene.step(1)
            robot.true_base_pose()
            assert robot.base_com_pose() == original(robot.body, physicsClientId=scene.client)
            assert len(calls) == 2
            pos, orn = first
            pb.resetBasePositionAndOrientation(
                robot.body, (pos[0] + 1.0, pos[1], pos[2]), orn, physicsClientId=scene.client
            )
            robot.moved_by_hand()
            assert robot.base_com_pose()[0][0] == pos[0] + 1.0 and len(calls) == 3
        finally:
            pb.getBasePositionAndOrientation = original


def test_a_relocalization_averages_one_reading_per_period_and_stands_settled_two_periods_a_step():
    cfg, scene, loop = _rig(2)
    with scene:
        noisy = PoseSensor(loop.robot, np.random.default_rng(1), 0.01, 0.01)
        loop.sensor = noisy
        readings = []
        original_read = noisy.read
        noisy.read = lambda: readings.append(original_read()) or readings[-1]
        steps = []
        loop.on_step.append(lambda lp: steps.append(lp.scene.steps))
        duration_s = 0.55  # 33 periods: 15 settling, 18 steady (9 steps of two)
        est = loop.relocalize(duration_s)
        periods = round(duration_s / cfg.sim.control_dt_s)
        assert len(readings) == periods  # every period read, none twice
        assert scene.steps == 60 + periods * cfg.sim.steps_per_control
        # Settling: one period a step; then steps of sim.steady_periods periods.
        per_step = np.diff([60, *steps]) // cfg.sim.steps_per_control
        settle = round(0.25 / cfg.sim.control_dt_s)
        assert per_step.tolist() == [1] * settle + [cfg.sim.steady_periods] * ((periods - settle) // 2)
        mean = np.mean(np.array(readings), axis=0)
        assert np.allclose((est.x_m, est.y_m), mean[:2], atol=1e-12)
