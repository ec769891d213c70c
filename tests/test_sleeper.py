"""The scene's sleeper (sim/sleeper.py): resting bricks sleep, and whatever touches them wakes them."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pybullet as pb

from legocli.config import Config, FaultConfig
from legocli.formats.world import BrickPlacement
from legocli.kinematics.names import CARRY_Q_RAD
from legocli.sim.fault_schedule import FaultScheduler
from legocli.sim.scene import Scene

STRIDE = 2


def _scene(bricks_xyz, robot_xy=None) -> Scene:
    cfg = Config()
    cfg = cfg.replace(sim=dataclasses.replace(cfg.sim, steady_stride=STRIDE))
    colour = (1.0, 1.0, 1.0, 1.0)
    scene = Scene(cfg, [BrickPlacement(3, 1, xyz, (0, 0, 0, 1), "standing", colour) for xyz in bricks_xyz])
    if robot_xy is not None:
        scene.add_robot(*robot_xy, 0.0).reset_arm(CARRY_Q_RAD, 0.085)
    return scene


def _steady(scene: Scene, seconds: float) -> None:
    for _ in range(round(seconds * 60)):
        scene.step(2, STRIDE)


def _pose(scene: Scene, body: int):
    return pb.getBasePositionAndOrientation(body, physicsClientId=scene.client)


def _integrated(scene: Scene, body: int) -> bool:
    """Whether physics integrates ``body`` (a sleeping body's pose does not change to the bit)."""
    before = _pose(scene, body)
    scene.step(2, 1)
    return _pose(scene, body) != before


def test_resting_bricks_fall_asleep_and_only_then_does_the_scene_take_long_steps():
    with _scene([(0.0, 0.0, 0.0), (0.2, 0.0, 0.0)]) as scene:
        scene.step(2, STRIDE)
        assert scene._stride == 1 and not scene.sleeper.all_asleep  # just loaded: not known to rest
        _steady(scene, 1.5)
        assert scene.sleeper.all_asleep and scene._stride == STRIDE
        assert not any(_integrated(scene, b) for b in scene.brick_bodies)


def test_no_sleeper_at_stride_1_so_that_every_step_is_what_it_was():
    cfg = Config()
    with Scene(cfg.replace(sim=dataclasses.replace(cfg.sim, steady_stride=1, turn_stride=1)), []) as scene:
        assert scene.sleeper is None
    with Scene(cfg.replace(sim=dataclasses.replace(cfg.sim, steady_stride=1)), []) as scene:
        assert scene.sleeper is not None  # turns still take long steps


def test_the_robot_driving_into_a_sleeping_brick_wakes_and_pushes_it():
    with _scene([(1.0, 0.0, 0.0)], robot_xy=(0.0, 0.0)) as scene:
        brick = scene.brick_bodies[0]
        _steady(scene, 1.5)
        assert scene.sleeper.is_asleep(brick)
        start = np.array(_pose(scene, brick)[0])
        for _ in range(180):  # 3 s at 0.25 m/s: the base's front (0.45 m ahead) reaches it after 0.55 m
            scene.robot.set_wheel_speeds(4.0, 4.0)
            scene.step(2, STRIDE)
        assert np.linalg.norm(np.array(_pose(scene, brick)[0]) - start) > 0.05
        assert scene.sleeper.wakes >= 1


def test_a_brick_dropped_on_a_sleeping_brick_wakes_it():
    with _scene([(0.0, 0.0, 0.0), (2.0, 0.0, 0.0)]) as scene:
        bottom, top = scene.brick_bodies
        _steady(scene, 1.5)
        assert scene.sleeper.all_asleep and not _integrated(scene, bottom)
        pb.resetBasePositionAndOrientation(top, (0.0, 0.0, 0.12), (0, 0, 0, 1), physicsClientId=scene.client)
        scene.wake(top)
        before = _pose(scene, bottom)
        _steady(scene, 0.5)
        assert scene._stride == 1  # short steps while the top brick falls and settles
        assert _pose(scene, bottom) != before  # woken by the touch
        _steady(scene, 3.5)  # the top one leans on the bottom one, creeping a little at first
        assert scene.sleeper.all_asleep and scene.sleeper.wakes >= 2  # both at rest again, asleep


def test_a_teleported_brick_floats_unless_woken_which_a_nudge_does():
    with _scene([(0.0, 0.0, 0.0)]) as scene:
        brick = scene.brick_bodies[0]
        _steady(scene, 1.5)
        (x, y, z), q = _pose(scene, brick)
        pb.resetBasePositionAndOrientation(brick, (x, y, z + 0.05), q, physicsClientId=scene.client)
        _steady(scene, 0.5)
        assert _pose(scene, brick)[0][2] > z + 0.04  # asleep: not integrated, so it does not fall
    with _scene([(3.0, 2.0, 0.0)], robot_xy=(0.0, 0.0)) as scene:
        brick = scene.brick_bodies[0]
        _steady(scene, 1.5)
        assert scene.sleeper.is_asleep(brick) and not _integrated(scene, brick)
        sched = FaultScheduler(scene, scene.robot, FaultConfig(nudge_distance_m=0.02), np.random.default_rng(0))
        assert sched._push(brick, math.pi / 2, 0.02, 0.0) is not None
        assert _integrated(scene, brick)  # the nudge woke it
        scene.step(2, STRIDE)
        assert not scene.sleeper.is_asleep(brick) and scene._stride == 1


def test_long_steps_go_on_while_the_gripper_carries_a_brick_and_every_other_sleeps():
    with _scene([(0.0, 0.0, 0.0), (0.3, 0.0, 0.0)]) as scene:
        other, carried = scene.brick_bodies
        _steady(scene, 1.5)
        scene.wake(carried)  # picked up, say
        scene.step(2, STRIDE)
        assert scene._stride == 1  # an awake brick: short steps

        class Grip:
            held = carried

        scene.track_grip(Grip)
        scene.step(2, STRIDE)
        assert scene._stride == STRIDE and not scene.sleeper.is_asleep(carried)
        scene.wake(other)
        scene.step(2, STRIDE)
        assert scene._stride == 1  # another brick awake: short steps again


def test_the_sleeping_bricks_in_reach_are_those_an_exact_look_at_all_of_them_finds():
    """The kept candidates near the robot (REACH_SLACK_M) give the same bricks, in the same order, as
    looking at every sleeping brick, however the robot moves and whatever falls asleep or wakes."""
    from legocli.sim.sleeper import ROBOT_REACH_M, BrickSleeper

    rng = np.random.default_rng(3)
    bodies = list(range(40))
    sleeper = BrickSleeper(client=0, bodies=bodies, dt_s=1 / 120)
    robot = [0.0, 0.0]
    sleeper.robot_body, sleeper.robot_pose = 99, lambda: ((robot[0], robot[1], 0.1), (0.0, 0.0, 0.0, 1.0))
    spots = {
        b: ((float(x), float(y), 0.01), (0.0, 0.0, 0.0, 1.0)) for b, (x, y) in enumerate(rng.uniform(-4, 4, (40, 2)))
    }
    sleeper._asleep.update((b, spots[b]) for b in bodies[:30])
    seen = set()
    for k in range(3000):
        robot[0] += float(rng.normal(0.0, 0.02))
        robot[1] += float(rng.normal(0.0, 0.02))
        if k % 97 == 0:  # one wakes, another falls asleep
            sleeper._woken(next(iter(sleeper._asleep)), spots[0])
            sleeper._asleep[int(rng.choice([b for b in bodies if b not in sleeper._asleep]))] = None
            sleeper._asleep = {b: spots[b] for b in sleeper._asleep}
            sleeper._changes += 1
        exact = [
            b
            for b, ((x, y, _), _) in sleeper._asleep.items()
            if abs(x - robot[0]) < ROBOT_REACH_M and abs(y - robot[1]) < ROBOT_REACH_M
        ]
        assert sleeper._within_reach() == exact
        seen.update(exact)
    assert len(seen) > 10  # the robot wandered past many bricks
