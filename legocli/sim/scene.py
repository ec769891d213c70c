"""The simulated world: ground, bricks, the robot, and the one physics stepping function.

Scene design follows the measurements in performance-facts: resting bricks are allowed to sleep
(solver time goes to the moving robot), the robot's collision shapes are primitives, and solver
iterations come from config.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from legocli.catalog import brick
from legocli.config import BRICK_URDF_DIR, ROBOT_URDF, CameraConfig, Config
from legocli.sim.bodies import T_world_frame, com_to_link, frame_pose
from legocli.sim.camera import render
from legocli.sim.freezer import BasketFreezer
from legocli.sim.robot import SimRobot
from legocli.sim.sleeper import BrickSleeper, sleep_static

GROUND_RGBA = (0.0, 0.0, 0.0, 1.0)
"""The floor is black so bricks stand out (report ch. 5.1)."""


@dataclass(frozen=True)
class BrickState:
    """Ground-truth pose of one brick (for world.json and scoring only)."""

    body: int
    brick_class: int
    position_m: tuple[float, float, float]
    orientation_xyzw: tuple[float, float, float, float]


class Scene:
    """One PyBullet client holding the ground and the bricks, and optionally the robot.

    Args:
        cfg: run configuration (physics time step, solver iterations, sleeping).
        bricks: placements with ``brick_class``, ``position_m``, ``orientation_xyzw`` and
            ``colour_rgba`` attributes (see ``formats.world.BrickPlacement``).
        gui: show the scene in PyBullet's window (``pybullet.GUI``, see :mod:`legocli.sim.gui`)
            instead of simulating it without one (``DIRECT``); the physics is the same.
    """

    def __init__(self, cfg: Config, bricks: Sequence, gui: bool = False) -> None:
        self.cfg = cfg
        if gui:
            from legocli.sim.gui import connect

            self.client = connect()
        else:
            self.client = pb.connect(pb.DIRECT)
        c = self.client
        pb.setGravity(0, 0, -9.81, physicsClientId=c)
        pb.setPhysicsEngineParameter(
            fixedTimeStep=cfg.sim.physics_dt_s,
            numSolverIterations=cfg.sim.solver_iterations,
            deterministicOverlappingPairs=1,
            # Pyramid friction and an early exit once the solver has converged: ~20 % less time per
            # step with the robot driving, no measurable change in stop, grasp or localization errors.
            enableConeFriction=0,
            solverResidualThreshold=1e-4,
            physicsClientId=c,
        )
        plane_col = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=c)
        plane_vis = pb.createVisualShape(
            pb.GEOM_BOX,
            halfExtents=[50, 50, 0.0005],
            visualFramePosition=[0, 0, -0.0005],
            rgbaColor=GROUND_RGBA,
            physicsClientId=c,
        )
        self.ground = pb.createMultiBody(0, plane_col, plane_vis, physicsClientId=c)
        pb.changeDynamics(self.ground, -1, lateralFriction=1.0, physicsClientId=c)
        sleep_static(c, self.ground)
        self.brick_bodies: list[int] = []
        self._brick_T_com_link: list[np.ndarray] = []
        self.brick_classes: list[int] = []
        for placement in bricks:
            self.add_brick(placement)
        self.robot: SimRobot | None = None
        self.steps = 0
        self._stride = 1
        self.sleeper: BrickSleeper | None = None
        """Puts resting bricks to sleep, so that long steps cannot make them creep; only with
        ``sim.steady_stride`` or ``sim.turn_stride`` > 1 (at 1 every step is short, and the physics
        stays what it was)."""
        if max(cfg.sim.steady_stride, cfg.sim.turn_stride) > 1 and cfg.sim.brick_sleeping:
            self.sleeper = BrickSleeper(c, self.brick_bodies, cfg.sim.physics_dt_s)

    def add_brick(self, placement) -> int:
        """Load one brick URDF at its placement; it may sleep while nothing touches it."""
        c = self.client
        name = brick(placement.brick_class).name
        body = pb.loadURDF(
            str(BRICK_URDF_DIR / f"{name}.urdf"),
            basePosition=list(placement.position_m),
            baseOrientation=list(placement.orientation_xyzw),
            flags=pb.URDF_USE_INERTIA_FROM_FILE,
            physicsClientId=c,
        )
        pb.changeVisualShape(body, -1, rgbaColor=list(placement.colour_rgba), physicsClientId=c)
        if self.cfg.sim.brick_sleeping:
            pb.changeDynamics(body, -1, activationState=pb.ACTIVATION_STATE_ENABLE_SLEEPING, physicsClientId=c)
        self.brick_bodies.append(body)
        self.brick_classes.append(placement.brick_class)
        self._brick_T_com_link.append(com_to_link(c, body))
        return body

    def add_baskets(self, baskets_xy) -> list[int]:
        """Static open boxes at the basket positions (index = brick class)."""
        from legocli.sim.baskets import add_basket

        b = self.cfg.baskets
        self.baskets = [add_basket(self.client, x, y, b) for x, y in baskets_xy]
        for basket in self.baskets:
            sleep_static(self.client, basket)
        if self.sleeper is not None:
            self.sleeper.freezer = BasketFreezer(self.client, baskets_xy, b.inner_size_m / 2.0, b.wall_height_m)
        return self.baskets

    def add_robot(self, x_m: float, y_m: float, yaw_rad: float) -> SimRobot:
        """Load the robot URDF with ``base_link`` at the given planar pose."""
        self.robot = SimRobot(self.client, str(ROBOT_URDF), x_m, y_m, yaw_rad, self.cfg.base, cache_reads=True)
        if self.sleeper is not None:
            self.sleeper.robot_body = self.robot.body
            self.sleeper.robot_pose = self.robot.base_com_pose
        return self.robot

    def step(self, n: int = 1, stride: int = 1) -> None:
        """Advance physics by ``n`` fixed time steps; the only place physics time advances.

        With ``stride`` > 1 (a divisor of ``n``), every ``stride`` steps are integrated as one step of
        ``stride`` times the time step: for steady motion, where the dynamics allow it. Time is still
        counted in fixed steps, so the clock reads the same either way. With a :attr:`sleeper`, long
        steps are taken only while every brick but a carried one sleeps: a brick that moves or settles is integrated
        at the short step (see :mod:`legocli.sim.sleeper`).
        """
        sleeper, long_asked = self.sleeper, stride > 1
        if long_asked and sleeper is not None and not sleeper.ready_for_long_steps():
            stride = 1
        if stride != self._stride:
            pb.setPhysicsEngineParameter(fixedTimeStep=stride * self.cfg.sim.physics_dt_s, physicsClientId=self.client)
            self._stride = stride
        for _ in range(n // stride):
            pb.stepSimulation(physicsClientId=self.client)
        self.steps += n
        if self.robot is not None:
            self.robot.physics_stepped()  # before the sleeper reads the robot's pose
        if sleeper is not None:
            if long_asked:
                sleeper.update(n)
            else:  # short steps asked for: nothing to decide until long ones are
                sleeper.skip(n)

    def render_camera(self, link_name: str, camera: CameraConfig) -> tuple[np.ndarray, np.ndarray]:
        """RGB and metric depth of one of the robot's camera links (``sim.camera.render``), the ground
        drawn as its plane rather than rasterised."""
        return render(self.client, self.robot.T_world_link(link_name), camera, ground=self.ground)

    def track_grip(self, grasp) -> None:
        """Let long steps be taken while ``grasp`` (the simulator's grip, with ``held``) carries a
        brick, every other brick asleep: the carried one rides on the arm (see ``sim.steady_stride``)."""
        if self.sleeper is not None:
            self.sleeper.held = lambda: grasp.held

    def wake(self, body: int) -> None:
        """Wake a body moved by hand (a fault's nudge), and tell the sleeper it is awake."""
        if self.sleeper is not None:
            self.sleeper.wake(body)
        else:
            pb.changeDynamics(body, -1, activationState=pb.ACTIVATION_STATE_WAKE_UP, physicsClientId=self.client)

    @property
    def time_s(self) -> float:
        """Simulated time since the scene was built, seconds (integer steps times dt)."""
        return self.steps * self.cfg.sim.physics_dt_s

    def brick_states(self) -> list[BrickState]:
        """Ground-truth brick poses (world.json and scoring only)."""
        out = []
        for body, cls, T_cl in zip(self.brick_bodies, self.brick_classes, self._brick_T_com_link, strict=True):
            pos, orn = frame_pose(self.client, body, T_cl)
            out.append(BrickState(body, cls, pos, orn))
        return out

    def T_world_brick(self, index: int) -> np.ndarray:
        """Ground-truth pose of brick ``index`` (its URDF frame: centre of the bottom face)."""
        return T_world_frame(self.client, self.brick_bodies[index], self._brick_T_com_link[index])

    def close(self) -> None:
        """Disconnect the PyBullet client."""
        if pb.isConnected(self.client):
            pb.disconnect(self.client)

    def __enter__(self) -> Scene:
        return self

    def __exit__(self, *exc) -> None:
        self.close()
