"""Faults at random times and places: the world misbehaving on its own clock.

:class:`FaultScheduler` is the run's faults: nothing of it is placed where the robot looks (there
are no hooks in the mission's steps); the rig calls :meth:`FaultScheduler.on_control_step` with the
mission time, and the mission reads its sensors through :meth:`FaultScheduler.wrap_pose_sensor` and
:meth:`FaultScheduler.perturb_image`. Which brick the robot carries it sees itself, in the
simulator's grip (:attr:`legocli.sim.gripper.FrictionGrasp.held`): it is the world, so it may read
ground truth; the robot only ever sees the consequences.

The faults, each a Poisson process on the simulated clock (exponential waiting times):

* ``brick_nudge``: any loose brick (on the floor, at rest, not held, not in a basket) is pushed by
  up to ``nudge_distance_m`` and turned by up to ``nudge_yaw_rad``, at any time, also while the
  robot is far away. A brick within 0.15 m of the base is pushed away from it (a bump by the base);
  the bricks it runs into are pushed along by as much (one level: those it touches at its new
  place); a push that would still overlap a brick, a basket or the robot is tried in other
  directions, 45 degrees apart, or not made.
* ``grasp_slip``: a carried brick slips out at any point of a carry, ``grasp_slip_per_s`` being the
  probability per second of carrying (see :mod:`legocli.sim.faults` for the rate).
* ``early_release``: the gripper lets go while the carried brick is near a basket (within
  ``early_release_zone_m`` of its centre, on its way over it), the brick getting a horizontal push
  of up to ``early_release_push_mps`` in any direction: it may land in the basket, beside it, or
  out of the upper camera's view.
* ``camera_dropout`` (the new kind): the cameras deliver no image for a while, as a depth camera on
  a USB or Ethernet link does when the link resets or frames are dropped under load; a real cell
  sees it every few minutes. A frame requested during an outage comes back black with zero depth,
  the "no data" value of depth cameras, and a robot that took it for an empty floor would give up
  bricks that are there: the mission must check a frame before believing it is empty.

Wheel friction changes, pose-sensor bias and noise and image degradation stay with the
:class:`~legocli.sim.faults.FaultInjector` it owns; its six random streams are spawned first from
the fault generator, exactly as when the injector is used alone, and this class's four after them,
so the streams of the old kinds do not move. Every kind draws only from its own stream, a fixed
number of values per event, so the same seed and profile give the same faults whatever the robot
does, and turning one kind up or down moves no other.
"""

from __future__ import annotations

import math

import numpy as np
import pybullet as pb

from legocli.config import FaultConfig
from legocli.geometry.transforms import quat_from_yaw
from legocli.sim.faults import NUDGE_DIRECTIONS, FaultInjector, FaultyPoseSensor, InjectedFault
from legocli.sim.robot import SimRobot
from legocli.sim.scene import Scene

BASE_HALF_SIZE_M = (0.45, 0.29)
"""Half length and half width of the base's body (0.90 x 0.58 m), for bumps by the base."""
BASE_BUMP_DISTANCE_M = 0.15
"""A brick this near the base's body is nudged away from it."""
AT_REST_SPEED_MPS = 0.05
"""A brick moving faster than this is not loose (it is falling or sliding) and is not nudged."""


def _exponential(rng: np.random.Generator, rate_per_s: float) -> float:
    """Waiting time of a Poisson process, s (infinite for rate 0); always one draw."""
    u = float(rng.random())
    return -math.log1p(-u) / rate_per_s if rate_per_s > 0 else math.inf


class FaultScheduler:
    """The faults of one run, on the simulated clock.

    Args:
        scene: the scene (bricks, and baskets when there are some).
        robot: the robot.
        faults: the profile.
        rng: the run's fault generator; only this scheduler should draw from it.
        grasp: the simulator's grip (anything with ``held`` and ``drop(push_mps)``); may be set later.
    """

    def __init__(self, scene: Scene, robot: SimRobot, faults: FaultConfig, rng: np.random.Generator, grasp=None):
        self.scene = scene
        self.robot = robot
        self.faults = faults
        self.grasp = grasp
        self.injector = FaultInjector(scene, robot, faults, rng)
        self.records: list[InjectedFault] = self.injector.records
        self.time_s = 0.0
        self._nudge_rng, self._slip_rng, self._release_rng, self._camera_rng = rng.spawn(4)
        f = faults
        self._next_nudge_s = _exponential(self._nudge_rng, f.nudge_per_s)
        self._next_dropout_s = _exponential(self._camera_rng, f.camera_dropout_per_s)
        self._dropout_until_s = -math.inf
        self._carried: int | None = None
        self._carried_s = self._near_basket_s = 0.0
        self._slip_after_s = self._release_after_s = math.inf
        self._release_push = (0.0, 0.0)
        self._baskets_xy: list[tuple[float, float]] | None = None
        p = f.grasp_slip_per_s
        self._slip_rate_per_s = -math.log1p(-p) if p > 0 else 0.0

    # --- records ------------------------------------------------------------------------------
    def _record(self, kind: str, detail: str) -> None:
        self.records.append(InjectedFault(round(self.time_s, 6), kind, detail))

    def summary(self) -> list[dict]:
        """Every fault, JSON-ready, in the order they happened."""
        return self.injector.summary()

    def counts(self) -> dict[str, int]:
        """How many faults of each kind happened (every kind listed, zeros included)."""
        return self.injector.counts()

    # --- sensors --------------------------------------------------------------------------------
    def wrap_pose_sensor(self, sensor) -> FaultyPoseSensor:
        """``sensor`` with the profile's pose bias and noise (see :meth:`FaultInjector.wrap_pose_sensor`)."""
        return self.injector.wrap_pose_sensor(sensor)

    def camera_available(self) -> bool:
        """Whether the cameras deliver images now (False during an outage)."""
        return self.time_s >= self._dropout_until_s

    def perturb_image(self, rgb: np.ndarray, depth_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A camera frame as the faulty camera delivers it: lost during an outage, else degraded.

        Returns:
            ``(rgb, depth_m)``; during an outage a black image and zero depth ("no data").
        """
        if not self.camera_available():
            return np.zeros_like(rgb), np.zeros_like(depth_m)
        return self.injector.perturb_image(rgb, depth_m)

    # --- every control step --------------------------------------------------------------------
    def on_control_step(self, time_s: float) -> None:
        """Advance the world's faults to mission time ``time_s`` (call once per control step)."""
        dt_s = max(0.0, time_s - self.time_s)
        self.time_s = time_s
        self.injector.on_control_step(time_s)
        while time_s >= self._next_dropout_s:
            self._camera_dropout()
        while time_s >= self._next_nudge_s:
            self._nudge()
            self._next_nudge_s += _exponential(self._nudge_rng, self.faults.nudge_per_s)
        self._carry_step(dt_s)

    def _camera_dropout(self) -> None:
        start = self._next_dropout_s
        length = self.faults.camera_dropout_s * float(self._camera_rng.uniform(0.5, 1.5))
        self._dropout_until_s = start + length
        self._next_dropout_s = self._dropout_until_s + _exponential(self._camera_rng, self.faults.camera_dropout_per_s)
        self._record("camera_dropout", f"cameras deliver no image for {length:.2f} s")

    # --- carrying --------------------------------------------------------------------------------
    def _carry_step(self, dt_s: float) -> None:
        held = self.grasp.held if self.grasp is not None else None
        if held != self._carried:
            self._carried, self._carried_s, self._near_basket_s = held, 0.0, 0.0
            if held is not None:  # a new carry: when it will slip, when it will be let go near a basket
                self._slip_after_s = _exponential(self._slip_rng, self._slip_rate_per_s)
                self._release_after_s = _exponential(self._release_rng, self.faults.early_release_per_s)
                self._release_push = self._release_rng.uniform(0.0, 1.0), self._release_rng.uniform(-math.pi, math.pi)
            return
        if held is None:
            return
        self._carried_s += dt_s
        if self._near_basket(held):
            self._near_basket_s += dt_s
        if self._carried_s >= self._slip_after_s:
            self._carried = None
            self.grasp.drop()
            self._record("grasp_slip", f"{self._name(held)} slipped out after {self._carried_s:.2f} s of carrying")
        elif self._near_basket_s >= self._release_after_s:
            speed = self.faults.early_release_push_mps * float(self._release_push[0])
            heading = float(self._release_push[1])
            x, y = self._xy(held)
            self._carried = None
            self.grasp.drop((speed * math.cos(heading), speed * math.sin(heading), 0.0))
            self._record(
                "early_release",
                f"gripper let {self._name(held)} go at ({x:.3f}, {y:.3f}) near a basket, pushed "
                f"{speed:.2f} m/s towards {heading:+.2f} rad (world)",
            )

    def _near_basket(self, body: int) -> bool:
        if self._baskets_xy is None:  # baskets are static: read once
            self._baskets_xy = [self._xy(b) for b in getattr(self.scene, "baskets", [])]
        zone = self.faults.early_release_zone_m
        return any(math.dist(self._xy(body), b) <= zone for b in self._baskets_xy)

    # --- nudges -----------------------------------------------------------------------------------
    def _nudge(self) -> None:
        f, rng = self.faults, self._nudge_rng
        pick, heading = float(rng.random()), float(rng.uniform(-math.pi, math.pi))
        distance = f.nudge_distance_m * float(rng.uniform(0.25, 1.0))
        turn = float(rng.uniform(-f.nudge_yaw_rad, f.nudge_yaw_rad))
        loose = self._loose_bricks()
        if not loose or (distance <= 0 and turn == 0):
            return
        body = loose[min(len(loose) - 1, int(pick * len(loose)))]
        cause = "a passer-by"
        away = self._away_from_base(body)
        if away is not None:
            cause, heading = "the base", away
        moved = self._push(body, heading, distance, turn)
        if moved is None:
            return
        heading, others = moved
        along = "".join(f"; pushed {self._name(o)} along" for o in others)
        self._record(
            "brick_nudge",
            f"{self._name(body)} pushed {distance:.3f} m towards {heading:+.2f} rad (world), turned "
            f"{turn:+.3f} rad, by {cause}{along}",
        )

    def _loose_bricks(self) -> list[int]:
        scene, c = self.scene, self.scene.client
        held = self.grasp.held if self.grasp is not None else None
        b = scene.cfg.baskets
        half = b.inner_size_m / 2.0 + b.wall_thickness_m
        baskets = [self._xy(k) for k in getattr(scene, "baskets", [])]
        out = []
        for body in scene.brick_bodies:
            if body == held or math.hypot(*pb.getBaseVelocity(body, physicsClientId=c)[0]) > AT_REST_SPEED_MPS:
                continue
            x, y = self._xy(body)
            if any(abs(x - bx) <= half and abs(y - by) <= half for bx, by in baskets):
                continue
            out.append(body)
        return out

    def _away_from_base(self, body: int) -> float | None:
        """Direction (world) from the base's body to a brick near it, or None when it is not near."""
        bx, by, yaw = self.robot.true_base_pose()
        x, y = self._xy(body)
        c, s = math.cos(yaw), math.sin(yaw)
        fx, fy = c * (x - bx) + s * (y - by), -s * (x - bx) + c * (y - by)  # base frame
        hx, hy = BASE_HALF_SIZE_M
        nx, ny = min(hx, max(-hx, fx)), min(hy, max(-hy, fy))  # nearest point of the body
        if math.hypot(fx - nx, fy - ny) > BASE_BUMP_DISTANCE_M:
            return None
        dx, dy = (fx - nx, fy - ny) if (fx, fy) != (nx, ny) else (fx, fy)
        return math.atan2(s * dx + c * dy, c * dx - s * dy)

    def _push(self, body: int, heading: float, distance: float, turn: float):
        """Move a brick (and the bricks it runs into) without overlapping anything else.

        Returns:
            ``(heading, other bodies moved)`` of the push made, or None when every direction overlaps.
        """
        c = self.scene.client
        start = {b: pb.getBasePositionAndOrientation(b, physicsClientId=c) for b in self.scene.brick_bodies}
        pos, orn = start[body]
        new_orn = pb.multiplyTransforms([0, 0, 0], quat_from_yaw(turn), [0, 0, 0], orn)[1]
        for k in range(NUDGE_DIRECTIONS):
            h = heading + k * 2.0 * math.pi / NUDGE_DIRECTIONS
            dx, dy = distance * math.cos(h), distance * math.sin(h)
            pb.resetBasePositionAndOrientation(body, (pos[0] + dx, pos[1] + dy, pos[2]), new_orn, physicsClientId=c)
            others = [o for o in self._loose_bricks() if o != body and self._touch(body, o)]
            for o in others:
                (ox, oy, oz), o_orn = start[o]
                pb.resetBasePositionAndOrientation(o, (ox + dx, oy + dy, oz), o_orn, physicsClientId=c)
            moved = [body, *others]
            if not any(self._overlaps(m, exclude=moved) for m in moved):
                for m in moved:  # teleported: a sleeping brick would float where it was put
                    self.scene.wake(m)
                return h, others
            for m in moved:
                pb.resetBasePositionAndOrientation(m, *start[m], physicsClientId=c)
        return None

    def _touch(self, a: int, b: int) -> bool:
        return bool(pb.getClosestPoints(a, b, 0.0, physicsClientId=self.scene.client))

    def _overlaps(self, body: int, exclude: list[int]) -> bool:
        """Whether ``body`` penetrates a brick not in ``exclude``, a basket or the robot."""
        scene = self.scene
        others = [b for b in scene.brick_bodies if b not in exclude] + list(getattr(scene, "baskets", []))
        return any(self._touch(body, o) for o in [*others, self.robot.body])

    # --- ground truth helpers ----------------------------------------------------------------------
    def _xy(self, body: int) -> tuple[float, float]:
        x, y, _ = pb.getBasePositionAndOrientation(body, physicsClientId=self.scene.client)[0]
        return x, y

    def _name(self, body: int) -> str:
        return self.injector.brick_name(body)
