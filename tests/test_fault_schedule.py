"""FaultScheduler (sim/fault_schedule.py): faults on the simulated clock, anywhere, seeded and recorded."""

import math
import re
from dataclasses import replace

import numpy as np
import pybullet as pb
import pytest
from grasp_helpers import WHITE, grasp_rig

from legocli.config import FAULT_PROFILES, Config, FaultConfig
from legocli.formats.world import BrickPlacement
from legocli.kinematics.names import CARRY_Q_RAD
from legocli.sim.fault_schedule import FaultScheduler
from legocli.sim.faults import FaultInjector
from legocli.sim.scene import Scene

DT = 1 / 60


def _scene(bricks_xy, baskets_xy=(), robot_xy=(0.0, 0.0)):
    placements = [BrickPlacement(2, 1, (x, y, 0.0), (0, 0, 0, 1), "standing", WHITE) for x, y in bricks_xy]
    scene = Scene(Config(), placements)
    if baskets_xy:
        scene.add_baskets(baskets_xy)
    robot = scene.add_robot(*robot_xy, 0.0)
    robot.reset_arm(CARRY_Q_RAD, 0.085)
    scene.step(60)
    return scene, robot


def _xy(scene, body):
    return np.array(pb.getBasePositionAndOrientation(body, physicsClientId=scene.client)[0][:2])


class _FakeGrasp:
    """Holds a body until dropped; remembers the pushes. No physics."""

    def __init__(self, held=None):
        self.held, self.pushes = held, []

    def drop(self, push_mps=None):
        body, self.held = self.held, None
        self.pushes.append(push_mps)
        return body


def _run(scheduler, seconds, t0=0.0, every_step=None):
    steps = round(seconds / DT)
    for k in range(1, steps + 1):
        scheduler.scene.step(2)
        scheduler.on_control_step(t0 + k * DT)
        if every_step is not None:
            every_step()
    return t0 + steps * DT


def test_nudges_come_at_random_times_to_any_loose_brick_even_far_from_the_robot():
    bricks = [(3.0 + 0.3 * i, 2.0 + 0.25 * (i % 2)) for i in range(6)]
    scene, robot = _scene(bricks)
    with scene:
        sched = FaultScheduler(
            scene, robot, FaultConfig(nudge_per_s=0.5, nudge_distance_m=0.03), np.random.default_rng(3)
        )
        start = {b: _xy(scene, b) for b in scene.brick_bodies}
        _run(sched, 20.0)
        nudges = [r for r in sched.records if r.kind == "brick_nudge"]
        assert 4 <= len(nudges) <= 20  # about 10 in 20 s
        times = [r.time_s for r in nudges]
        assert times == sorted(times) and len(set(np.round(np.diff(times), 3))) > 3  # irregular
        assert all("by a passer-by" in r.detail for r in nudges)  # the robot is 3 m away
        moved = [b for b in scene.brick_bodies if np.linalg.norm(_xy(scene, b) - start[b]) > 0.005]
        assert len(moved) >= 3
        for b in scene.brick_bodies:  # nothing was pushed into anything
            others = [o for o in scene.brick_bodies if o != b]
            assert not any(pb.getClosestPoints(b, o, -0.001, physicsClientId=scene.client) for o in others)


def test_a_nudge_pushes_the_bricks_in_its_way_along():
    scene, robot = _scene([(3.0, 2.0), (3.0, 2.0 + 0.0315 * 2 + 0.001)])  # side by side along y, 1 mm apart
    with scene:
        sched = FaultScheduler(scene, robot, FaultConfig(nudge_distance_m=0.02), np.random.default_rng(0))
        a, b = scene.brick_bodies
        before = _xy(scene, a), _xy(scene, b)
        heading, others = sched._push(a, math.pi / 2, 0.02, 0.0)
        assert heading == pytest.approx(math.pi / 2) and others == [b]
        assert _xy(scene, a) - before[0] == pytest.approx([0.0, 0.02], abs=1e-6)
        assert _xy(scene, b) - before[1] == pytest.approx([0.0, 0.02], abs=1e-6)


def test_a_brick_beside_the_base_is_bumped_away_from_it():
    scene, robot = _scene([(0.0, 0.29 + 0.05)])  # 5 cm off the base's left side
    with scene:
        faults = FaultConfig(nudge_per_s=2.0, nudge_distance_m=0.03)
        sched = FaultScheduler(scene, robot, faults, np.random.default_rng(1))
        y0 = _xy(scene, scene.brick_bodies[0])[1]
        _run(sched, 1.5)
        nudges = [r for r in sched.records if r.kind == "brick_nudge"]
        assert nudges and all("by the base" in r.detail for r in nudges)
        assert _xy(scene, scene.brick_bodies[0])[1] > y0 + 0.005


def test_fault_times_depend_on_the_clock_not_on_what_the_robot_does():
    bricks = [(3.0, 2.0), (3.5, 2.0)]
    faults = FaultConfig(nudge_per_s=0.3, nudge_distance_m=0.02, camera_dropout_per_s=0.2, camera_dropout_s=1.0)
    logs = []
    for drive in (False, True):
        scene, robot = _scene(bricks)
        with scene:
            sched = FaultScheduler(scene, robot, faults, np.random.default_rng(7))
            if drive:
                robot.set_wheel_speeds(4.0, 2.0)
            frames = []
            _run(sched, 20.0, every_step=(lambda s=sched, f=frames: f.append(s.camera_available())) if drive else None)
            logs.append([(r.time_s, r.kind) for r in sched.records])
    assert logs[0] == logs[1] and {k for _, k in logs[0]} == {"brick_nudge", "camera_dropout"}


def test_camera_outages_lose_every_frame_while_they_last():
    scene, robot = _scene([(3.0, 2.0)])
    with scene:
        faults = FaultConfig(camera_dropout_per_s=0.25, camera_dropout_s=1.0, camera_noise_sigma=2.0)
        sched = FaultScheduler(scene, robot, faults, np.random.default_rng(2))
        rgb = np.full((4, 4, 3), 100, np.uint8)
        depth = np.full((4, 4), 3.0, np.float32)
        lost, t = [], 0.0
        for _ in range(60 * 40):
            t += DT
            sched.on_control_step(t)
            out_rgb, out_depth = sched.perturb_image(rgb, depth)
            lost.append(not sched.camera_available())
            if lost[-1]:
                assert not out_rgb.any() and not out_depth.any()
            else:
                assert out_depth.min() > 2.9 and out_rgb.mean() > 80
        outages = [r for r in sched.records if r.kind == "camera_dropout"]
        assert 3 <= len(outages) <= 20
        lengths = [float(re.search(r"for ([0-9.]+) s", r.detail).group(1)) for r in outages]
        assert all(0.5 - 1e-9 <= x <= 1.5 + 1e-9 for x in lengths)
        assert sum(lost) * DT == pytest.approx(sum(lengths), abs=len(lengths) * DT + 1e-6)


def test_a_real_carried_brick_slips_at_a_random_point_and_the_gripper_senses_it():
    rig = grasp_rig(2)
    with rig.scene:
        sched = FaultScheduler(rig.scene, rig.robot, FaultConfig(grasp_slip_per_s=0.3), np.random.default_rng(4))
        sched.grasp = rig.grasp
        clock = [0.0]

        def tick():
            clock[0] += DT
            sched.on_control_step(clock[0])

        assert rig.close(on_step=tick).holding
        rig.move(CARRY_Q_RAD, on_step=tick)
        for _ in range(60 * 30):
            if sched.records:
                break
            rig.hold(1, on_step=tick)
        slip = [r for r in sched.records if r.kind == "grasp_slip"]
        assert len(slip) == 1 and "brick 0" in slip[0].detail
        n = len(rig.readings)
        rig.hold(2, on_step=tick)
        assert rig.readings[n - 1].lost  # the very control step of the slip
        rig.hold(90, on_step=tick)
        assert rig.brick_z_m() < 0.05 and rig.grasp.held is None


def test_slips_come_at_any_point_of_a_carry_with_their_rate():
    scene, robot = _scene([(3.0, 2.0)])
    with scene:
        fake = _FakeGrasp()
        sched = FaultScheduler(scene, robot, FaultConfig(grasp_slip_per_s=0.5), np.random.default_rng(5), fake)
        t, times = 0.0, []
        for _ in range(300):
            fake.held = scene.brick_bodies[0]  # a new carry
            t += DT
            sched.on_control_step(t)
            start = t
            while fake.held is not None:
                t += DT
                sched.on_control_step(t)
            times.append(t - start)
        assert np.mean(times) == pytest.approx(1 / math.log(2), rel=0.15)
        assert np.mean(np.array(times) <= 1.0 + 1e-9) == pytest.approx(0.5, abs=0.08)


def test_early_releases_happen_near_baskets_only_and_push_in_any_direction():
    scene, robot = _scene([(3.0, 2.0)], baskets_xy=[(3.0, -2.0)])
    with scene:
        body = scene.brick_bodies[0]
        faults = FaultConfig(early_release_per_s=2.0, early_release_zone_m=0.5, early_release_push_mps=1.0)
        fake = _FakeGrasp()
        sched = FaultScheduler(scene, robot, faults, np.random.default_rng(6), fake)
        c, t = scene.client, 0.0
        fake.held = body
        for _ in range(600):  # 10 s carried far from any basket: never
            t += DT
            sched.on_control_step(t)
        assert fake.held == body and not sched.records
        for _ in range(200):
            pb.resetBasePositionAndOrientation(body, [3.2, -2.1, 0.4], [0, 0, 0, 1], physicsClientId=c)
            fake.held = body
            while fake.held is not None:
                t += DT
                sched.on_control_step(t)
        pushes = np.array([p[:2] for p in fake.pushes])
        speeds, headings = np.hypot(*pushes.T), np.arctan2(pushes[:, 1], pushes[:, 0])
        assert speeds.max() <= 1.0 + 1e-9 and speeds.mean() == pytest.approx(0.5, abs=0.08)
        assert np.histogram(headings, bins=4, range=(-math.pi, math.pi))[0].min() >= 30  # every quadrant
        assert sched.counts()["early_release"] == 200


def test_the_same_seed_gives_the_same_faults_and_the_old_streams_are_kept():
    faults = replace(FAULT_PROFILES["harsh"], nudge_per_s=0.3, camera_dropout_per_s=0.1)
    runs = []
    for _ in range(2):
        scene, robot = _scene([(3.0, 2.0), (3.2, 2.1), (2.8, 1.8)], baskets_xy=[(3.0, -2.0)])
        with scene:
            sched = FaultScheduler(scene, robot, faults, np.random.default_rng(11), _FakeGrasp())
            _run(sched, 30.0)
            runs.append(sched.summary())
            alone = FaultInjector(scene, robot, faults, np.random.default_rng(11))
            assert alone._pose_bias == sched.injector._pose_bias
    assert runs[0] == runs[1] and {r["kind"] for r in runs[0]} >= {
        "pose_bias",
        "wheel_friction",
        "brick_nudge",
        "camera_dropout",
    }
