"""The gripper senses its grasp from its finger motors alone (sim/gripper.py), in real PyBullet grasps."""

import math

import pybullet as pb
import pytest
from grasp_helpers import SQUEEZE_M, grasp_rig

from legocli.kinematics.names import CARRY_Q_RAD
from legocli.sim.gripper import GripperSensor


@pytest.mark.parametrize(
    ("brick_class", "pose", "yaw"), [(2, "standing", 0.3), (9, "standing", 0.0), (5, "lying", 0.0)]
)
def test_a_grasp_is_sensed_held_carried_and_its_slip_sensed_lost(brick_class, pose, yaw):
    rig = grasp_rig(brick_class, pose, yaw)
    with rig.scene:
        reading = rig.close()
        assert reading.holding and not reading.lost
        # Detected while the motors pushed at their limit; since then the stand-in stops hold them.
        assert max(r.effort_n for r in rig.readings) >= 0.8 * rig.robot.finger_force_n
        assert rig.grasp.fingers_stopped
        assert reading.width_m == pytest.approx(rig.width_m, abs=0.0015)
        assert reading.opening_m > reading.target_m + 0.015  # stalled well short of the command
        assert rig.grasp.held == rig.body
        z_ground = rig.brick_z_m()
        rig.move(CARRY_Q_RAD)
        rig.robot.set_wheel_speeds(6.0, 6.0)  # drive off with it: jolts must not read as a loss
        rig.hold(60)
        rig.robot.set_wheel_speeds(-3.0, 3.0)
        rig.hold(60)
        assert not any(r.lost for r in rig.readings)
        assert rig.brick_z_m() > z_ground + 0.5  # really carried
        rig.robot.brake()
        n_before = len(rig.readings)
        assert rig.grasp.drop() == rig.body
        rig.hold(3)
        after = rig.readings[n_before:]
        assert after[0].lost and not after[0].holding and math.isnan(after[0].width_m)
        assert all(r.lost for r in after)  # sticky while the fingers squeeze on
        rig.hold(90)
        assert rig.brick_z_m() < z_ground + 0.05  # it fell to the floor


def test_closing_on_nothing_is_not_held_and_not_lost():
    rig = grasp_rig(2, brick_xy=(0.8, 0.0))
    with rig.scene:
        pb.resetBasePositionAndOrientation(rig.body, [2.0, 1.0, 0.01], [0, 0, 0, 1], physicsClientId=rig.scene.client)
        reading = rig.close()
        assert not any(r.holding or r.lost for r in rig.readings)
        assert reading.opening_m == pytest.approx(rig.width_m - SQUEEZE_M, abs=0.0005)
        assert math.isnan(reading.width_m) and rig.grasp.held is None


def test_opening_the_fingers_releases_the_brick_and_is_not_a_loss():
    rig = grasp_rig(2)
    with rig.scene:
        assert rig.close().holding
        for _ in range(30):
            reading = rig.step(rig.q_grasp, 0.085)
        assert not reading.holding and not reading.lost and math.isnan(reading.width_m)
        assert rig.grasp.held is None
        assert not any(r.lost for r in rig.readings)


def test_the_sensor_reads_only_the_finger_motors(monkeypatch):
    rig = grasp_rig(2)
    with rig.scene:
        assert rig.close().holding
        sensor = rig.sensor

        def refuse(*args, **kwargs):
            raise AssertionError("the gripper sensor asked the simulator about bodies")

        # Any query about bodies (contacts, poses, overlaps, constraints) would now fail.
        for name in ("getContactPoints", "getClosestPoints", "getBasePositionAndOrientation", "getAABB"):
            monkeypatch.setattr(pb, name, refuse)
        monkeypatch.setattr(pb, "getConstraintInfo", refuse)
        for _ in range(3):
            reading = sensor.reading()
        assert reading.holding and reading.width_m == pytest.approx(rig.width_m, abs=0.0015)


def test_the_grip_raises_the_solver_iterations_only_while_the_fingers_squeeze_by_contact():
    rig = grasp_rig(2)
    with rig.scene:
        c = rig.scene.client
        normal = rig.scene.cfg.sim.solver_iterations
        seen = []

        def record():
            stopped = rig.grasp.fingers_stopped
            seen.append((stopped, pb.getPhysicsEngineParameters(physicsClientId=c)["numSolverIterations"]))

        assert pb.getPhysicsEngineParameters(physicsClientId=c)["numSolverIterations"] == normal
        rig.close(on_step=record)
        assert any(n > normal for stopped, n in seen if not stopped)  # closing and settling: contacts
        assert seen[-1] == (True, normal)  # carried on the stand-in stops: the usual iterations
        for _ in range(30):
            rig.step(rig.q_grasp, 0.085)
        assert not rig.grasp.fingers_stopped
        assert pb.getPhysicsEngineParameters(physicsClientId=c)["numSolverIterations"] == normal


class _FakeFingers:
    """Finger motors at a given opening and effort (no physics): for the sensor's bookkeeping."""

    finger_force_n = 20.0

    def __init__(self):
        self.opening, self.effort = 0.085, 0.0
        self.finger_target_opening_m = self.finger_widest_target_m = 0.085

    def command(self, target_m):
        self.finger_target_opening_m = target_m
        self.finger_widest_target_m = max(self.finger_widest_target_m, target_m)

    def finger_joint_states(self):
        h = self.opening / 2
        return (h, h), (0.0, 0.0), (-self.effort, -self.effort)


def test_an_opening_between_two_readings_clears_the_lost_flag():
    robot = _FakeFingers()
    sensor = GripperSensor(robot)
    robot.command(0.011)
    robot.opening, robot.effort = 0.031, 20.0  # stalled on a 31 mm brick
    assert sensor.reading().holding
    robot.opening = 0.011  # the brick slipped out: the fingers closed on their target
    assert sensor.reading().lost
    robot.command(0.085)  # opened and closed again on the next brick, nobody reading meanwhile
    robot.command(0.037)
    robot.opening = 0.057
    reading = sensor.reading()
    assert reading.holding and not reading.lost and reading.width_m == pytest.approx(0.057)
    robot.opening = 0.030  # lost again; opened to less than the width it held, then closed again
    assert sensor.reading().lost
    robot.command(0.045)
    robot.command(0.011)
    robot.opening = 0.011
    assert not sensor.reading().lost
