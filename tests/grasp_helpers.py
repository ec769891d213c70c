"""A real top-down grasp in PyBullet for the gripper and fault tests, without the mission layer.

The arm is teleported above the brick (IK from the kinematics layer), then the fingers close over
the gripper time as the mission's arm driver closes them, and joint moves follow smooth ramps.
Ground truth is read here only to aim the grasp and to check outcomes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from legocli.catalog import brick
from legocli.config import Config
from legocli.formats.world import BrickPlacement
from legocli.kinematics.ik import solve_ik, top_down_rotation
from legocli.kinematics.model import ArmModel
from legocli.kinematics.names import CARRY_Q_RAD
from legocli.sim.gripper import FrictionGrasp, GripperReading, GripperSensor
from legocli.sim.scene import Scene

WHITE = (1.0, 1.0, 1.0, 1.0)
SQUEEZE_M = 0.020
"""How much narrower than the brick the fingers are commanded (the mission's grip squeeze)."""
_MODEL: list[ArmModel] = []


def arm_model() -> ArmModel:
    """The Pinocchio arm, loaded once per test process."""
    if not _MODEL:
        _MODEL.append(ArmModel.from_urdf())
    return _MODEL[0]


@dataclass
class GraspRig:
    """A scene with the robot, one brick to grasp, the simulated grip and the gripper sensor."""

    scene: Scene
    robot: object
    grasp: FrictionGrasp
    sensor: GripperSensor
    q_grasp: np.ndarray
    width_m: float
    readings: list[GripperReading]

    @property
    def body(self) -> int:
        """The brick to grasp."""
        return self.scene.brick_bodies[0]

    def step(self, q, opening_m: float, on_step=None) -> GripperReading:
        """One control step: command, two physics steps, the grip's update, one sensor reading."""
        self.robot.command_arm(q, opening_m)
        self.scene.step(self.scene.cfg.sim.steps_per_control)
        self.grasp.update()
        if on_step is not None:
            on_step()
        reading = self.sensor.reading()
        self.readings.append(reading)
        return reading

    def close(self, steps: int = 36, on_step=None) -> GripperReading:
        """Close from the pre-grasp opening to the squeeze target over 21 steps (0.35 s), then hold."""
        start = self.robot.finger_target_opening_m
        target = self.width_m - SQUEEZE_M
        reading = None
        for k in range(steps):
            reading = self.step(self.q_grasp, start + (target - start) * min(1.0, (k + 1) / 21), on_step)
        return reading

    def move(self, q_goal, steps: int = 120, on_step=None) -> None:
        """Smooth joint move from the grasp configuration, fingers squeezing."""
        q0 = np.asarray(self.q_grasp, dtype=float)
        for k in range(steps):
            a = (k + 1) / steps
            a = 3 * a * a - 2 * a * a * a
            self.step(q0 + a * (np.asarray(q_goal) - q0), self.robot.finger_target_opening_m, on_step)

    def hold(self, steps: int, on_step=None) -> None:
        """Keep the carry pose and the finger command for some control steps."""
        for _ in range(steps):
            self.step(CARRY_Q_RAD, self.robot.finger_target_opening_m, on_step)

    def brick_z_m(self) -> float:
        """Height of the brick's centre of mass (ground truth, for checks)."""
        return pb.getBasePositionAndOrientation(self.body, physicsClientId=self.scene.client)[0][2]


def grasp_rig(
    brick_class: int = 2, pose: str = "standing", yaw_rad: float = 0.0, brick_xy=(0.8, 0.0), others=()
) -> GraspRig:
    """Build the scene with the arm open above one brick, ready to close.

    Args:
        brick_class: the brick's class.
        pose: ``standing`` or ``lying`` (on a side, closed across its height).
        yaw_rad: the brick's yaw, world frame.
        brick_xy: where it lies (world, metres); the robot stands at the origin facing +x.
        others: placements of further bricks.
    """
    b = brick(brick_class)
    cfg = Config()
    if pose == "standing":
        orn, width, grasp_z, z0 = pb.getQuaternionFromEuler([0, 0, yaw_rad]), b.size_x_m, b.body_height_m / 2, 0.0
    else:
        orn = pb.getQuaternionFromEuler([0, math.pi / 2, yaw_rad])
        width, grasp_z, z0 = b.height_m, b.size_x_m / 2, b.size_x_m / 2
    placement = BrickPlacement(brick_class, 1, (brick_xy[0], brick_xy[1], z0 + 0.003), orn, pose, WHITE)
    scene = Scene(cfg, [placement, *others])
    robot = scene.add_robot(0.0, 0.0, 0.0)
    robot.reset_arm(CARRY_Q_RAD, 0.085)
    scene.step(120)
    x, y, _ = pb.getBasePositionAndOrientation(scene.brick_bodies[0], physicsClientId=scene.client)[0]
    T = np.eye(4)
    T[:3, :3] = top_down_rotation(math.pi / 2 + yaw_rad)
    T[:3, 3] = [x, y, max(cfg.arm.min_grasp_height_m, grasp_z)]
    ik = solve_ik(arm_model(), T, np.array(CARRY_Q_RAD), np.random.default_rng(0))
    assert ik.success
    robot.reset_arm(ik.q, min(0.085, width + 2 * cfg.arm.grip_margin_m))
    scene.step(60)
    grasp = FrictionGrasp(robot, list(scene.brick_bodies), cfg.sim.solver_iterations)
    return GraspRig(scene, robot, grasp, GripperSensor(robot), ik.q, width, [])
