"""The rig: everything one run drives, built in one place from config, map, world and seed.

:func:`build_rig` makes the scene (with the baskets when the mission needs them), the robot at
the start, its pose sensor, the control loop, the base driver, the eyes, the arm and the grasp,
and wires them together. Faults and the trace are objects in every run: when off, a null object
that leaves everything as it is (:class:`NoFaults`, :class:`NoTrace`), so the mission never asks
whether they are there. Everything the rig holds exists once it is returned.

The construction order is the behaviour's: the robot rests on its wheels before the clock starts,
the faults wrap the sensor before the loop reads it; in every control step the simulator's grip
runs first (it attaches what the fingers squeeze, lets go what they opened from), then the fault
schedule, then the trace's hook.

The mission decides from the gripper's signals only (:class:`~legocli.sim.gripper.GripperSensor`:
finger positions and motor efforts); the simulator's grip (:class:`~legocli.sim.gripper.FrictionGrasp`)
is wired into the loop here; the rig holds it for tests and the world's faults, and the mission's
modules never read it (tests/test_no_oracles.py).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np

from legocli.config import Config
from legocli.control.estimator import PoseEstimate
from legocli.control.pose_bias import BiasCorrectedSensor, PoseBiasFilter
from legocli.formats.mapfile import MapSpec
from legocli.formats.world import WorldSpec
from legocli.kinematics.names import CARRY_Q_RAD
from legocli.mission.arm import ArmDriver
from legocli.mission.clock import ControlLoop
from legocli.mission.drive import BaseDriver
from legocli.mission.look import Eyes
from legocli.mission.seeds import EPISODE_STREAM, FAULT_STREAM, child_rng
from legocli.sim.fault_schedule import FaultScheduler
from legocli.sim.gripper import FrictionGrasp, GripperSensor
from legocli.sim.robot import SimRobot
from legocli.sim.scene import Scene
from legocli.sim.sensors import PoseSensor


@dataclass(frozen=True)
class RigNeeds:
    """What a mission needs of the rig.

    Attributes:
        arm: the mission picks bricks: the simulator's grip runs in the loop, the gripper's
            object-lost signal stops the base, grasp faults act on the grip. The arm itself is
            built in any case.
        baskets: the scene holds the baskets (open boxes at the map's basket positions).
    """

    arm: bool
    baskets: bool


class NoFaults:
    """The fault injector of a run without faults: every hook leaves things as they are."""

    def wrap_pose_sensor(self, sensor):
        """The sensor itself."""
        return sensor

    def on_control_step(self, time_s: float) -> None:
        """Nothing to advance."""

    def perturb_image(self, rgb: np.ndarray, depth_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The images as rendered."""
        return rgb, depth_m

    def summary(self) -> list[dict]:
        """No fault was injected."""
        return []


class NoTrace:
    """The observer of a run without a trace or live view: it hears everything and keeps nothing
    (nor is it called at every control step)."""

    def on_event(self, event) -> None:
        """Nothing written."""

    def on_look(self, time_s: float, area: int, look, cameras) -> None:
        """Nothing written."""

    def on_plan(self, time_s: float, waypoints_xy) -> None:
        """Nothing written."""


RecorderFactory = Callable[[Scene], object]
"""``factory(scene) -> recorder`` with ``on_control_step``, ``on_event``, ``on_look`` and ``on_plan``
(:class:`legocli.trace.recorder.Recorder` or its process proxy)."""


@dataclass(frozen=True)
class Rig:
    """Everything one run drives.

    Attributes:
        cfg: the run's configuration.
        map: the map.
        world: the world as simulated (bricks with their settled poses).
        rng: the episode's random stream (pose noise, IK restarts).
        scene: the PyBullet scene.
        robot: the robot in it.
        sensor: the pose sensor the loop reads (with the faults' noise and bias, if any).
        loop: the control loop, which owns time.
        driver: the base driver.
        eyes: the cameras and the perception pipeline.
        arm: the arm and gripper driver.
        gripper: the gripper's own sensing of its grasp (held, width, lost).
        grip: the simulator's grip (ground truth of what is held): never for the mission's decisions.
        faults: the fault schedule, or :class:`NoFaults`; the mission only reads sensors through
            it (pose sensor, images) and its summary.
        trace: the observer (the trace's recorder, a live view), or :class:`NoTrace`; it only reads
            what the loop hands it.
        pose_bias: the estimate of the pose sensor's bias taken off its readings, which looks at
            the baskets update (:mod:`legocli.mission.relocalize`); None without baskets or with
            ``base.landmark_relocalization`` off.
    """

    cfg: Config
    map: MapSpec
    world: WorldSpec
    rng: np.random.Generator
    scene: Scene
    robot: SimRobot
    sensor: object
    loop: ControlLoop
    driver: BaseDriver
    eyes: Eyes
    arm: ArmDriver
    gripper: GripperSensor
    grip: FrictionGrasp
    faults: FaultScheduler | NoFaults
    trace: object
    pose_bias: PoseBiasFilter | None = None

    def estimated_pose(self) -> tuple[float, float, float]:
        """The base's estimated pose (x m, y m, yaw rad), never ground truth."""
        p = self.loop.pose
        return (p.x_m, p.y_m, p.yaw_rad)


@contextlib.contextmanager
def build_rig(
    cfg: Config,
    map_spec: MapSpec,
    world: WorldSpec,
    seed: int,
    needs: RigNeeds,
    recorder_factory: RecorderFactory | None = None,
    gui: bool = False,
) -> Iterator[Rig]:
    """Build the rig of a run; the scene is closed when the ``with`` block ends.

    Args:
        cfg: configuration.
        map_spec: the map (start, areas, baskets).
        world: the settled world.
        seed: the run's seed; the episode and fault streams are derived from it.
        needs: what the mission needs (see :class:`RigNeeds`).
        recorder_factory: makes the observer (the trace's recorder, a live view) from the scene;
            None for none.
        gui: simulate in PyBullet's window (see :mod:`legocli.sim.gui`).
    """
    rng = child_rng(seed, EPISODE_STREAM)
    with Scene(cfg, world.bricks, gui=gui) as scene:
        if needs.baskets:
            scene.add_baskets(map_spec.baskets_xy)
        sx, sy = map_spec.start_xy
        robot = scene.add_robot(sx, sy, cfg.base.start_yaw_rad)
        robot.reset_arm(CARRY_Q_RAD, cfg.arm.start_gripper_opening_m)
        # Let the robot come to rest on its wheels before the clock starts.
        scene.step(round(cfg.mission.start_settle_time_s / cfg.sim.physics_dt_s))
        sensor = PoseSensor(robot, rng, cfg.base.pose_noise_xy_m, cfg.base.pose_noise_yaw_rad)
        faults = NoFaults()
        grasp = FrictionGrasp(robot, list(scene.brick_bodies), cfg.sim.solver_iterations)
        if cfg.faults.enabled:
            faults = FaultScheduler(scene, robot, cfg.faults, child_rng(seed, FAULT_STREAM))
        sensor = faults.wrap_pose_sensor(sensor)
        pose_bias = None
        if needs.baskets and cfg.base.landmark_relocalization:
            pose_bias = PoseBiasFilter()
            sensor = BiasCorrectedSensor(sensor, pose_bias)
        loop = ControlLoop(cfg, scene, sensor, PoseEstimate(sx, sy, cfg.base.start_yaw_rad))
        gripper = GripperSensor(robot)
        driver = BaseDriver(loop, cfg.base)
        if needs.arm:
            loop.on_step.append(lambda loop: grasp.update())
            # Squeezing fingers on a brick do not hold it steadily at long physics steps.
            loop.stride_allowed = lambda: not grasp.squeezing
            scene.track_grip(grasp)  # the carried brick moves with the arm: no reason for short steps
            if cfg.faults.enabled:
                faults.grasp = grasp
            # The gripper's object-lost signal (the fingers closing past what they held) stops the base.
            driver.should_stop = gripper.object_lost
        if cfg.faults.enabled:  # the null injector has nothing to advance: no call at every step
            loop.on_step.append(lambda loop: faults.on_control_step(loop.mission_time_s))
        eyes = Eyes(cfg)
        arm = ArmDriver(loop, cfg.arm, rng)
        trace = NoTrace()
        if recorder_factory is not None:
            # The trace samples the state from the loop's hooks; it never steers the robot.
            trace = recorder_factory(scene)
            loop.on_step.append(trace.on_control_step)
            trace.on_control_step(loop)
        parts = (
            cfg,
            map_spec,
            world,
            rng,
            scene,
            robot,
            sensor,
            loop,
            driver,
            eyes,
            arm,
            gripper,
            grasp,
            faults,
            trace,
        )
        yield Rig(*parts, pose_bias)
