"""The grasp: attach a brick held by both fingers with a fixed constraint ("dynamic linking", report §3.2).

The simulator plays the role of physics here, not of the robot's mind: it attaches whatever body
both finger pads touch, exactly as a real gripper would hold whatever it closed on. The parent
frame of a PyBullet constraint is the link's centre-of-mass frame, so the relative pose is taken
from ``getLinkState(...)[0:2]``; gripper-brick collisions are disabled while attached, or contact
forces would make the brick drift by millimetres inside the fingers.
"""

from __future__ import annotations

import pybullet as pb

from legocli.sim.robot import SimRobot


class Grasp:
    """Attach and release bricks for one robot."""

    def __init__(self, robot: SimRobot, candidate_bodies: list[int]) -> None:
        self.robot = robot
        self.client = robot.client
        self.candidates = candidate_bodies
        self.held: int | None = None
        self._constraint: int | None = None
        self._falling: int | None = None
        self._palm_link = robot.link_index[robot_palm_body(robot)]

    def touching_both_fingers(self) -> int | None:
        """The body that both finger links touch, if any."""
        robot, c = self.robot, self.client
        left, right = robot.fingers
        for body in self.candidates:
            touch_l = pb.getContactPoints(robot.body, body, linkIndexA=left, physicsClientId=c)
            if not touch_l:
                continue
            if pb.getContactPoints(robot.body, body, linkIndexA=right, physicsClientId=c):
                return body
        return None

    def attach(self) -> bool:
        """Fix the brick both fingers touch to the wrist; returns whether something was attached."""
        self.update()
        body = self.touching_both_fingers()
        if body is None:
            return False
        c, robot = self.client, self.robot
        link_state = pb.getLinkState(robot.body, self._palm_link, physicsClientId=c)
        com_pos, com_orn = link_state[0], link_state[1]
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
        self._gripper_collisions(body, False)
        pb.changeDynamics(body, -1, activationState=pb.ACTIVATION_STATE_WAKE_UP, physicsClientId=c)
        self.held = body
        return True

    def release(self) -> int | None:
        """Remove the constraint and let the brick go; returns the released body."""
        body = self.held
        if body is None:
            return None
        if self._constraint is not None:
            pb.removeConstraint(self._constraint, physicsClientId=self.client)
            self._gripper_collisions(body, True)
        self.held = None
        self._constraint = None
        return body

    def slipped(self) -> bool:
        """Whether a held brick was lost (the constraint broke, see :meth:`drop`)."""
        return self.held is not None and self._constraint is None

    def drop(self) -> int | None:
        """Lose the held brick as a slipping grasp does: the constraint breaks and the brick falls.

        :attr:`held` keeps the body, so :meth:`slipped` tells the mission what happened;
        :meth:`release` clears it. The gripper cannot touch the brick until it has fallen clear of
        the fingers (see :meth:`update`): the fingers closed into it while it was attached, and
        touching again at once they would pinch it and hold it by friction.

        Returns:
            The dropped body; None when nothing was held or it had slipped already.
        """
        if self.held is None or self._constraint is None:
            return None
        pb.removeConstraint(self._constraint, physicsClientId=self.client)
        self._constraint = None
        self._falling = self.held
        pb.changeDynamics(self.held, -1, activationState=pb.ACTIVATION_STATE_WAKE_UP, physicsClientId=self.client)
        return self.held

    def update(self) -> None:
        """Give a dropped brick its collisions with the gripper back once it is clear of it (call every step)."""
        body = self._falling
        if body is None or self._near_gripper(body, margin_m=0.005):
            return
        self._gripper_collisions(body, True)
        self._falling = None

    def _near_gripper(self, body: int, margin_m: float) -> bool:
        c, robot = self.client, self.robot
        lo_b, hi_b = pb.getAABB(body, -1, physicsClientId=c)
        for link in (self._palm_link, *robot.fingers):
            lo, hi = pb.getAABB(robot.body, link, physicsClientId=c)
            if all(lo[k] - margin_m <= hi_b[k] and lo_b[k] <= hi[k] + margin_m for k in range(3)):
                return True
        return False

    def _gripper_collisions(self, body: int, enabled: bool) -> None:
        for link in (self._palm_link, *self.robot.fingers):
            pb.setCollisionFilterPair(self.robot.body, body, link, -1, int(enabled), physicsClientId=self.client)


def robot_palm_body(robot: SimRobot) -> str:
    """The simulated link that carries the palm (the palm is merged into the wrist's body)."""
    from legocli.formats.urdf_frames import rigid_ancestor

    return rigid_ancestor(robot.urdf_path, "gripper_palm_link")
