"""The ground and the baskets sleep (sim/sleeper.py sleep_static): bricks still land on them, the
robot drives on them exactly as on awake ones."""

from __future__ import annotations

import pybullet as pb

from legocli.config import Config
from legocli.formats.world import BrickPlacement
from legocli.kinematics.names import CARRY_Q_RAD
from legocli.sim.scene import Scene

BASKET_XY = (1.0, 0.0)


def _brick(xyz) -> BrickPlacement:
    return BrickPlacement(3, 1, xyz, (0, 0, 0, 1), "standing", (1.0, 1.0, 1.0, 1.0))


def test_bricks_dropped_onto_the_sleeping_ground_and_into_a_sleeping_basket_come_to_rest_on_them():
    with Scene(Config(), [_brick((0.0, 0.0, 0.05)), _brick((BASKET_XY[0], BASKET_XY[1], 0.05))]) as scene:
        scene.add_baskets([BASKET_XY])
        for _ in range(240):
            scene.step()
        for body in scene.brick_bodies:
            (x, y, z), _ = pb.getBasePositionAndOrientation(body, physicsClientId=scene.client)
            vz = pb.getBaseVelocity(body, physicsClientId=scene.client)[0][2]
            assert 0.0 < z < 0.03 and abs(vz) < 0.01  # resting on the floor, not falling through it


def _drive(wake_statics: bool) -> tuple:
    with Scene(Config(), []) as scene:
        scene.add_baskets([BASKET_XY])
        c = scene.client
        if wake_statics:  # as before sleep_static: the static bodies awake for good
            for body in (scene.ground, *scene.baskets):
                pb.changeDynamics(body, -1, activationState=pb.ACTIVATION_STATE_DISABLE_SLEEPING, physicsClientId=c)
                pb.changeDynamics(body, -1, activationState=pb.ACTIVATION_STATE_WAKE_UP, physicsClientId=c)
        robot = scene.add_robot(-1.0, 0.0, 0.0)
        robot.reset_arm(CARRY_Q_RAD, 0.085)
        robot.set_wheel_speeds(4.0, 3.5)
        for _ in range(300):
            scene.step()
        return pb.getBasePositionAndOrientation(robot.body, physicsClientId=c)


def test_the_robot_drives_on_sleeping_static_bodies_exactly_as_on_awake_ones():
    moved = _drive(wake_statics=False)
    assert moved[0][0] > -0.9  # it did drive
    assert moved == _drive(wake_statics=True)
