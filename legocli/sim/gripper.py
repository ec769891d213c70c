"""A parallel gripper that senses its grasp, and the simulator's model of the grip it makes.

Two parts, kept apart on purpose:

* :class:`GripperSensor` is the robot's side: what a real parallel gripper (a Robotiq 2F-85,
  say) reports from its own motor, and nothing else. It reads the finger joints' positions and
  velocities, the force the finger motors applied (PyBullet's applied joint motor torque), and the
  opening it was commanded to. From those alone it tells whether an object is held (the fingers
  stalled short of the commanded opening after pushing at their force limit, Robotiq's "object
  detected", which stays set while they stay stalled), how wide it is (the opening where they
  stalled), and whether it was lost (the fingers, still closing, went past the width they held).
  It never asks the simulator what the fingers touch.
* :class:`FrictionGrasp` is the world's side: the simulator's stand-in for friction between finger
  pads and a brick. When both fingers squeeze one brick and have come to rest on it, it fixes the
  brick to the palm with a constraint, as legocli's grasp always has ("dynamic linking", report
  §3.2); when the fingers are commanded open past it, it lets go; :meth:`FrictionGrasp.drop` makes a grip fail (a slip,
  an early release). Once the pads have settled, the brick stops the fingers as joint limits
  instead of by contact (the same rigid stop, at a third of the solver's cost); the motors keep
  closing against it, so when it leaves, the sensor sees them close.

Call :meth:`FrictionGrasp.update` every control step (the rig hangs it on the control loop); it
also raises the physics solver's iterations while the fingers squeeze something by contact (see
:data:`GRIP_SOLVER_ITERATIONS`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pybullet as pb

from legocli.formats.urdf_frames import rigid_ancestor
from legocli.sim.robot import SimRobot

GRIP_SOLVER_ITERATIONS = 60
"""Solver iterations while the fingers squeeze. At the scene's usual 10, the light fingers (50 g) on
the heavy arm chain do not converge against a 100 g brick: measured on a standing 1x2 brick
(31 mm) squeezed at 20 N, the pads sank 12-15 mm into it, tipped it by up to 45 degrees and the
motors reported 7-14 N instead of their 20 N limit. At 30 the opening is the brick's width to
0.2 mm, the force sits at the limit and the brick stays level (20 iterations: 0.7 mm, 17 N)."""
STOPS_AFTER_STEPS = 10
"""Control steps after attaching a brick (its pads settled and the pick has confirmed its hold) from
which the brick stops the fingers as a joint limit instead of by contact (see
:meth:`FrictionGrasp._set_finger_stops`)."""
SQUEEZE_LAG_M = 0.0002
"""The fingers count as closing (and the solver gets its grip iterations) when commanded this much
narrower than they are; fingers at rest settle within 0.01 mm of their command."""
ATTACH_AFTER_STEPS = 3
"""Control steps the fingers must stay stalled on a brick before the simulator fixes it to the palm:
at the first touch they are still pushing it into the middle, and fixed then it would stay askew."""


@dataclass(frozen=True)
class GripperSettings:
    """Thresholds of :class:`GripperSensor`.

    Attributes:
        stall_speed_mps: the fingers count as stalled when the opening changes slower than this, m/s.
        stall_gap_m: stalled at least this far short of the commanded opening: something is between
            them (Robotiq's "object detected"); nearer, they reached the command.
        effort_fraction: ... while each finger motor pushes with at least this fraction of its limit.
        lost_tolerance_m: a held object is lost when the fingers close this far past its width.
        release_margin_m: commanding the fingers this far wider than the held width releases it.
    """

    stall_speed_mps: float = 0.01
    stall_gap_m: float = 0.003
    effort_fraction: float = 0.8
    lost_tolerance_m: float = 0.005
    release_margin_m: float = 0.001


@dataclass(frozen=True)
class GripperReading:
    """One reading of the gripper.

    Attributes:
        opening_m: measured distance between the finger pads, m.
        target_m: the commanded opening, m.
        effort_n: closing force of the finger motors (mean of the two; positive squeezes), N.
        speed_mps: rate of change of the opening, m/s (negative closing).
        holding: the fingers are stalled on an object, squeezing at their force limit.
        width_m: the held object's width (the opening it stalled at), m; NaN when nothing is held.
        lost: an object that was held has left the grip (sticky until the fingers are opened).
    """

    opening_m: float
    target_m: float
    effort_n: float
    speed_mps: float
    holding: bool
    width_m: float
    lost: bool


class GripperSensor:
    """The gripper's own view of its grasp (see the module docstring).

    It keeps one piece of state, the width of the object it last held, so that it can tell a lost
    object from one never held; ask for a reading at least every control step while squeezing.

    Args:
        robot: the robot whose finger motors it reads.
        settings: detection thresholds.
    """

    def __init__(self, robot: SimRobot, settings: GripperSettings | None = None) -> None:
        self.robot = robot
        self.settings = settings or GripperSettings()
        self._width_m = math.nan
        self._lost = False
        self._lost_at_m = math.inf
        self._detected = False

    def reading(self) -> GripperReading:
        """Read the finger motors now and update the held width and the lost flag."""
        opening, target, effort, speed, holding = self._sense()
        return GripperReading(
            opening_m=opening,
            target_m=target,
            effort_n=effort,
            speed_mps=speed,
            holding=holding and not self._lost,
            width_m=self._width_m if not self._lost else math.nan,
            lost=self._lost,
        )

    def object_lost(self) -> bool:
        """Read the finger motors now, as :meth:`reading` does, and say only whether the held object
        was lost (its ``lost``): the drive asks at every control step and needs nothing else, so no
        reading is built for it."""
        self._sense()
        return self._lost

    def _sense(self) -> tuple[float, float, float, float, bool]:
        """Read the finger motors and update the detection, the held width and the lost flag;
        returns the opening, the commanded opening, the closing effort, the opening's speed and
        whether the fingers are stalled on something."""
        s, robot = self.settings, self.robot
        (q_l, q_r), (v_l, v_r), (f_l, f_r) = robot.finger_joint_states()
        opening, speed = q_l + q_r, v_l + v_r
        target = robot.finger_target_opening_m
        widest, robot.finger_widest_target_m = robot.finger_widest_target_m, target
        squeeze_l, squeeze_r = -f_l, -f_r  # positive joint values open: a squeezing motor pushes negative
        at_limit = min(squeeze_l, squeeze_r) >= s.effort_fraction * robot.finger_force_n
        # Stalled short of the command: something is between the fingers. Like Robotiq's "object
        # detected" status, it is set when they stall at their force limit and stays while they
        # stay stalled there, whatever the motors' effort reads meanwhile.
        blocked = abs(speed) <= s.stall_speed_mps and opening >= target + s.stall_gap_m
        self._detected = blocked and (at_limit or self._detected)
        holding = self._detected
        # Commanded open past the object (now or since the last reading): released, not lost; once
        # lost, any opening from where the fingers closed to clears it (a new grasp begins).
        if math.isfinite(self._width_m) and widest >= min(self._width_m, self._lost_at_m) + s.release_margin_m:
            self.forget()
        if holding and not self._lost:
            self._width_m = opening  # follows the pads settling into the object
        elif math.isfinite(self._width_m) and opening < self._width_m - s.lost_tolerance_m:
            self._lost = True
            self._lost_at_m = min(self._lost_at_m, opening)
        return opening, target, (squeeze_l + squeeze_r) / 2.0, speed, holding

    def forget(self) -> None:
        """Clear the held width and the lost flag (done by itself when the fingers are opened)."""
        self._width_m = math.nan
        self._lost = False
        self._lost_at_m = math.inf


class FrictionGrasp:
    """The simulator's model of a brick held by friction between squeezing fingers.

    Args:
        robot: the robot.
        candidate_bodies: bodies that can be held (the bricks).
        solver_iterations: the scene's usual physics solver iterations.
        grip_solver_iterations: iterations while the fingers squeeze (see :data:`GRIP_SOLVER_ITERATIONS`).
        settings: the same thresholds the sensor uses for "stalled" and "opened past it".
    """

    def __init__(
        self,
        robot: SimRobot,
        candidate_bodies: list[int],
        solver_iterations: int,
        grip_solver_iterations: int = GRIP_SOLVER_ITERATIONS,
        settings: GripperSettings | None = None,
    ) -> None:
        self.robot = robot
        self.client = robot.client
        self.candidates = list(candidate_bodies)
        self.settings = settings or GripperSettings()
        self.held: int | None = None
        """The body attached to the palm (ground truth: the world's, for faults and scoring)."""
        self._held_opening_m = math.nan
        self._constraint: int | None = None
        self._clearing: dict[int, tuple[int, ...]] = {}  # body -> links whose collisions are off
        self._palm_link = robot.link_index[robot_palm_body(robot)]
        self._iterations = (solver_iterations, grip_solver_iterations)
        self._squeezing = False
        self._stalled_steps = 0
        self._held_steps = 0
        self._stopped = False  # the held brick stops the fingers as joint limits
        self._finger_limits = [
            tuple(pb.getJointInfo(robot.body, j, physicsClientId=self.client)[8:10]) for j in robot.fingers
        ]

    # --- every control step ------------------------------------------------------------------
    def update(self) -> None:
        """Attach what the fingers have closed on, release what they opened from, restore collisions."""
        robot, s = self.robot, self.settings
        (q_l, q_r), (v_l, v_r), (f_l, f_r) = robot.finger_joint_states()
        opening, speed = q_l + q_r, v_l + v_r
        target = robot.finger_target_opening_m
        if self._clearing:  # usually empty: no list to build
            for body in [b for b in self._clearing if not self._near_gripper(b, margin_m=0.005)]:
                self._collisions(body, self._clearing.pop(body), True)
        if self.held is not None and target >= self._held_opening_m + s.release_margin_m:
            self._let_go(push_mps=None)
        elif self.held is None:
            at_limit = min(-f_l, -f_r) >= s.effort_fraction * robot.finger_force_n
            stalled = at_limit and abs(speed) <= s.stall_speed_mps and opening >= target + s.stall_gap_m
            self._stalled_steps = self._stalled_steps + 1 if stalled else 0
            body = self._squeezed_body() if self._stalled_steps >= ATTACH_AFTER_STEPS else None
            if body is not None:
                self._attach(body, opening)
        if self.held is not None and not self._stopped:
            self._held_steps += 1
            if self._held_steps >= STOPS_AFTER_STEPS:
                self._set_finger_stops(q_l, q_r)
        # Closing on or squeezing a brick the fingers touch: they are commanded narrower than they are.
        squeezing = target < opening - SQUEEZE_LAG_M and not self._stopped
        if squeezing != self._squeezing:
            self._squeezing = squeezing
            pb.setPhysicsEngineParameter(
                numSolverIterations=self._iterations[int(squeezing)], physicsClientId=self.client
            )

    @property
    def fingers_stopped(self) -> bool:
        """Whether the held brick now stops the fingers as joint limits (see :meth:`_set_finger_stops`)."""
        return self._stopped

    @property
    def squeezing(self) -> bool:
        """Whether the fingers are commanded narrower than they are (closing on or squeezing something)."""
        return self._squeezing

    def drop(self, push_mps: tuple[float, float, float] | None = None) -> int | None:
        """The grip fails: the held brick leaves the fingers (a slip, an early release).

        The fingers pass through it until it has fallen clear (touching, they would pinch it again
        and hold it by friction), so they close on nothing, which the sensor reports as lost.

        Args:
            push_mps: a velocity added to the brick's as it goes (world frame), or None.

        Returns:
            The dropped body; None when nothing was held.
        """
        return self._let_go(push_mps=push_mps, fingers_too=True)

    # --- the simulator's side ----------------------------------------------------------------------
    def _squeezed_body(self) -> int | None:
        robot, c = self.robot, self.client
        left, right = robot.fingers
        for body in self.candidates:
            if body in self._clearing:
                continue
            if pb.getContactPoints(robot.body, body, linkIndexA=left, physicsClientId=c) and pb.getContactPoints(
                robot.body, body, linkIndexA=right, physicsClientId=c
            ):
                return body
        return None

    def _attach(self, body: int, opening_m: float) -> None:
        c, robot = self.client, self.robot
        com_pos, com_orn = pb.getLinkState(robot.body, self._palm_link, physicsClientId=c)[0:2]
        b_pos, b_orn = pb.getBasePositionAndOrientation(body, physicsClientId=c)
        inv_pos, inv_orn = pb.invertTransform(com_pos, com_orn)
        rel_pos, rel_orn = pb.multiplyTransforms(inv_pos, inv_orn, b_pos, b_orn)
        self._constraint = pb.createConstraint(
            robot.body,
            self._palm_link,
            body,
            -1,
            pb.JOINT_FIXED,
            [0, 0, 0],
            rel_pos,
            [0, 0, 0],
            parentFrameOrientation=rel_orn,
            physicsClientId=c,
        )
        pb.changeConstraint(self._constraint, maxForce=500, physicsClientId=c)
        # The palm would push a brick held near it; the fingers keep touching it, so they squeeze.
        self._collisions(body, (self._palm_link,), False)
        self.held, self._held_opening_m = body, opening_m

    def _set_finger_stops(self, q_left_m: float, q_right_m: float) -> None:
        """Let the held brick stop the fingers as joint limits, in place of their contacts with it.

        A brick fixed to the palm between two squeezing fingers closes a loop through the arm's
        chain that the solver only resolves at :data:`GRIP_SOLVER_ITERATIONS` (three times the cost
        of a step). Once the pads have settled, the same physics, a rigid object the fingers cannot
        close past, is a lower limit on each finger joint at its settled position, which the usual
        iterations hold to 0.01 mm. The fingers' contacts with the brick are switched off meanwhile.
        PyBullet clamps a motor's target into its limits, so the finger motors then aim at the stop
        and their effort reads near zero; the sensor's detection is latched for that reason.
        """
        c, robot = self.client, self.robot
        for j, q, (_, upper) in zip(robot.fingers, (q_left_m, q_right_m), self._finger_limits, strict=True):
            pb.changeDynamics(robot.body, j, jointLowerLimit=q, jointUpperLimit=upper, physicsClientId=c)
        self._collisions(self.held, robot.fingers, False)
        self._stopped = True
        robot.resend_finger_command()

    def _clear_finger_stops(self) -> None:
        """Give the fingers their own limits back, and the motors the target the robot commanded."""
        c, robot = self.client, self.robot
        for j, (lower, upper) in zip(robot.fingers, self._finger_limits, strict=True):
            pb.changeDynamics(robot.body, j, jointLowerLimit=lower, jointUpperLimit=upper, physicsClientId=c)
        self._stopped, self._held_steps = False, 0
        robot.resend_finger_command()

    def _let_go(self, push_mps, fingers_too: bool = False) -> int | None:
        body = self.held
        if body is None:
            return None
        c = self.client
        pb.removeConstraint(self._constraint, physicsClientId=c)
        self._constraint, self.held, self._held_opening_m = None, None, math.nan
        if self._stopped:
            self._clear_finger_stops()
            fingers_too = True  # stopped by the stand-in, they never touched it: they pass it as they open
        links = (self._palm_link, *self.robot.fingers) if fingers_too else (self._palm_link,)
        self._collisions(body, links, False)
        self._clearing[body] = links
        pb.changeDynamics(body, -1, activationState=pb.ACTIVATION_STATE_WAKE_UP, physicsClientId=c)
        if push_mps is not None:
            v, w = pb.getBaseVelocity(body, physicsClientId=c)
            pb.resetBaseVelocity(body, [a + b for a, b in zip(v, push_mps, strict=True)], w, physicsClientId=c)
        return body

    def _near_gripper(self, body: int, margin_m: float) -> bool:
        c, robot = self.client, self.robot
        lo_b, hi_b = pb.getAABB(body, -1, physicsClientId=c)
        for link in (self._palm_link, *robot.fingers):
            lo, hi = pb.getAABB(robot.body, link, physicsClientId=c)
            if all(lo[k] - margin_m <= hi_b[k] and lo_b[k] <= hi[k] + margin_m for k in range(3)):
                return True
        return False

    def _collisions(self, body: int, links, enabled: bool) -> None:
        for link in links:
            pb.setCollisionFilterPair(self.robot.body, body, link, -1, int(enabled), physicsClientId=self.client)


def robot_palm_body(robot: SimRobot) -> str:
    """The simulated link that carries the palm (the palm is merged into the wrist's body)."""
    return rigid_ancestor(robot.urdf_path, "gripper_palm_link")
