"""Putting bricks at rest to sleep, so that physics may take long steps (``sim.steady_stride``).

A brick that rests upside down on its studs, settled at the 120 Hz step, is kicked out of its contact
equilibrium by the first 1/60 s steps: on seed 2118's world two such bricks slid 82 mm and turned by
tens of degrees within 3 s before coming to rest (tests/test_resting_bricks.py). A sleeping body is
not integrated at all, so it cannot creep at any step. PyBullet wakes a sleeping body when an awake
one (the robot, a falling brick) touches it, and ``changeDynamics(activationState=WAKE_UP)`` does on
demand: the grip letting go, and a fault's nudge through :meth:`legocli.sim.scene.Scene.wake` (a
sleeping brick moved by hand would float where it was put). Bullet's own sleeping (after 2 s below
0.05 m^2/s^2) comes too late: the damage is done in the first half second (6-34 mm).

:class:`BrickSleeper` is the simulator's engine management, never the robot's knowledge: every
control step it reads the poses of the bricks that matter (see :meth:`BrickSleeper.update`) and

* puts a brick to sleep once it has stayed within :data:`REST_SHIFT_M` and :data:`REST_TURN_RAD`
  of one pose for :data:`REST_TIME_S` without touching the robot;
* notices a sleeping brick has been woken when its pose changes at all (a sleeping body's pose is
  not integrated, so it stays the same to the bit);
* says whether every brick but the carried one sleeps (:meth:`BrickSleeper.ready_for_long_steps`):
  only then does the scene take long steps, so that a brick that moves or settles on its own is
  always integrated at the short step (the carried one rides on the arm).

Why poses and not velocities: the instantaneous velocity of a brick resting on the floor at the
120 Hz step jitters (measured up to 58 mm/s and 1.7 rad/s on seed 2118's bricks at rest) while its
pose moves less than 0.3 mm and 0.3 degrees per 0.25 s; a falling, sliding or carried brick moves
its pose by far more than a millimetre in half a second. Staying within 1 mm and 1 degree for 0.5 s
is a mean speed below 2 mm/s and 0.035 rad/s.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import pybullet as pb

from legocli.sim.freezer import BasketFreezer

REST_SHIFT_M = 0.001
"""A brick at rest stays this near the pose it came to rest at (centre of mass), m."""
REST_TURN_RAD = math.radians(1.0)
"""... and turns by less than this from it."""
REST_TIME_S = 0.5
"""... for this long before it is put to sleep."""
ROBOT_REACH_M = 1.5
"""While long steps are taken, only sleeping bricks this near the robot's centre of mass (in x and in y) are
read: the gripper reaches 0.95 m ahead of ``base_link`` (plus the fingers and a brick), the base's
corners 0.54 m from it."""
REACH_SLACK_M = 0.25
"""The sleeping bricks within :data:`ROBOT_REACH_M` plus this of where the robot was are kept as the
candidates to read while it stays within this of there: sleeping bricks do not move, so the exact
ones in reach are found among a few, not among every brick, each control step."""


def sleep_static(client: int, body: int) -> None:
    """Put a static body (the ground, a basket) to sleep for good, so that Bullet stops testing its
    contacts with sleeping bricks.

    Bullet skips the narrow phase of a pair only when neither body is active, and a static multibody
    counts as active unless it sleeps: every brick asleep on the ground or in a basket was tested
    against it every step (callgrind, ``benchmarks/bench_step_instructions.py``: the default world's
    12 bricks asleep on the floor added 13.5 % to a step of the robot driving, 3.9 % once the ground
    and the baskets sleep). A static body never moves, so nothing is lost: a pair with an awake body
    (the robot, a falling brick) is tested as before, and nothing wakes a static body again.
    """
    # Sleeping needs to be allowed first: Bullet wakes a body that may not sleep at its next step.
    pb.changeDynamics(body, -1, activationState=pb.ACTIVATION_STATE_ENABLE_SLEEPING, physicsClientId=client)
    pb.changeDynamics(body, -1, activationState=pb.ACTIVATION_STATE_SLEEP, physicsClientId=client)


class BrickSleeper:
    """Puts resting bricks to sleep and tracks which still sleep (see the module docstring).

    Args:
        client: the PyBullet client.
        bodies: the brick bodies (the scene's list: bricks added later are tracked too).
        dt_s: the physics time step, seconds.
    """

    def __init__(self, client: int, bodies: list[int], dt_s: float) -> None:
        self.client = client
        self.bodies = bodies
        self.dt_s = dt_s
        self.robot_body: int | None = None
        """Bricks touching this body (the robot) are left awake: held, pushed or being picked."""
        self.robot_pose: Callable[[], tuple] | None = None
        """The robot base's ``(position, xyzw)`` now (``SimRobot.base_com_pose``), when set."""
        self._anchor: dict[int, tuple] = {}  # body -> pose it has rested at
        self._rest_s: dict[int, float] = {}
        self._asleep: dict[int, tuple] = {}  # body -> the pose it sleeps at
        self._dozing: dict[int, tuple] = {}  # body -> (its pose when last looked at, just sent to sleep)
        self._skipped_steps = 0  # short steps not looked at (see skip)
        self._long_steps = False  # every brick but the carried one slept at the last update
        # Kept between updates while the sleeping set stays as it is (counted in _changes):
        self._changes = 0  # how many times a brick fell asleep or woke
        self._awake_at: tuple[int, int] | None = None  # (changes, bricks) _awake was listed at
        self._awake: list[int] = []  # the bodies not asleep, in the order of ``bodies``
        self._near_at: tuple[int, float, float] | None = None  # (changes, x, y) _near_asleep was listed at
        self._near_asleep: list[tuple[int, float, float]] = []  # (body, x, y): asleep near there
        self.held: Callable[[], int | None] | None = None
        """The brick the gripper carries, if any (the simulator's grip): long steps are taken while
        it is awake, every other brick asleep."""
        self.freezer: BasketFreezer | None = None
        """Makes the bricks that fall asleep in a basket static (:mod:`legocli.sim.freezer`), when set."""
        self.sleeps = 0
        """How many times a brick was sent to sleep."""
        self.wakes = 0
        """How many times a sleeping brick was found woken."""

    @property
    def all_asleep(self) -> bool:
        """Whether every brick sleeps (as of the last :meth:`update`)."""
        return len(self._asleep) == len(self.bodies)

    def is_asleep(self, body: int) -> bool:
        """Whether ``body`` sleeps (as of the last :meth:`update`)."""
        return body in self._asleep

    def skip(self, steps: int) -> None:
        """Note ``steps`` short physics steps taken without a look: the caller asked for no long
        steps (a ramp, a grasp), so nothing needs deciding now; :meth:`ready_for_long_steps`
        catches up when it does."""
        self._skipped_steps += steps

    def ready_for_long_steps(self) -> bool:
        """Whether every brick but the carried one sleeps now (after catching up with skipped steps)."""
        if self._skipped_steps:
            self.update(0)
        return self._others_asleep()

    def _others_asleep(self) -> bool:
        asleep, missing = self._asleep, len(self.bodies) - len(self._asleep)
        if missing == 0:
            return True
        if missing > 1 or self.held is None:
            return False
        held = self.held()
        return held is not None and held not in asleep

    def update(self, steps: int) -> None:
        """Account for ``steps`` physics steps just taken (and any skipped): wake, rest and sleep
        the bricks.

        Only what matters is read: after skipped steps, every brick; else the awake ones and, while
        long steps are taken (every brick but the carried one sleeps), the sleeping ones within the
        robot's reach (never one the freezer made static, see :meth:`_may_move`): nothing else can
        wake one then but :meth:`wake` (a sleeping brick is woken by an awake body touching it). A
        sleeping brick woken while others were awake (short steps) is caught when the last of them
        falls asleep, before the next long step.
        """
        asleep = self._asleep
        steps, swept = steps + self._skipped_steps, self._skipped_steps > 0
        self._skipped_steps = 0
        woken = self._check_sleeping(self._may_move()) if swept else []
        c = self.client
        awake = self._awake_bodies()
        if woken:
            awake = [b for b in awake if b not in woken]
        for body in awake:
            pose = pb.getBasePositionAndOrientation(body, physicsClientId=c)
            dozing = self._dozing.pop(body, None)
            if dozing is not None and pose == dozing[0]:
                asleep[body] = pose  # not integrated since the last update: asleep
                self._changes += 1
                if self.freezer is not None:
                    self.freezer.settled(body, pose)
                continue
            if dozing is not None and dozing[1] and _near(pose, self._anchor[body]):
                # Integrated once more after it was sent to sleep (see _sleep): sending it again would
                # have it integrated once more again, so watch whether it keeps still from here.
                self._dozing[body] = (pose, False)
                continue
            anchor = self._anchor.get(body)
            if anchor is None or not _near(pose, anchor):
                self._anchor[body], self._rest_s[body] = pose, 0.0
                continue
            self._rest_s[body] += steps * self.dt_s
            if self._rest_s[body] >= REST_TIME_S - 1e-9 and not self._touches_robot(body):
                self._sleep(body, pose)
        long_steps = self._others_asleep()
        if (
            long_steps
            and not swept
            and self._check_sleeping(self._within_reach() if self._long_steps else self._may_move())
        ):
            long_steps = self._others_asleep()
        self._long_steps = long_steps

    def _awake_bodies(self) -> list[int]:
        """The bodies not asleep, in the order of :attr:`bodies` (listed again only when that changed)."""
        at = (self._changes, len(self.bodies))
        if at != self._awake_at:
            asleep = self._asleep
            self._awake, self._awake_at = [b for b in self.bodies if b not in asleep], at
        return self._awake

    def _may_move(self) -> list[int]:
        """The sleeping bricks whose pose can change: not those the freezer made static.

        A static body is never moved by the physics, awake or not, and nothing else moves a stored
        brick without :meth:`wake` (which thaws it first and marks it awake): so its pose is the one
        it fell asleep at, and reading it (a PyBullet call each) could never find it woken.
        """
        frozen = self._frozen()
        return [b for b in self._asleep if b not in frozen]

    def _frozen(self) -> frozenset[int]:
        return self.freezer.frozen if self.freezer is not None else frozenset()

    def _within_reach(self) -> list[int]:
        asleep = self._asleep
        if self.robot_body is None:
            return self._may_move()
        if self.robot_pose is not None:  # the robot's own per-step read, shared with its sensors
            rx, ry, _ = self.robot_pose()[0]
        else:
            rx, ry, _ = pb.getBasePositionAndOrientation(self.robot_body, physicsClientId=self.client)[0]
        at = self._near_at
        if at is None or at[0] != self._changes or abs(rx - at[1]) > REACH_SLACK_M or abs(ry - at[2]) > REACH_SLACK_M:
            wide = ROBOT_REACH_M + 2.0 * REACH_SLACK_M  # a margin over the slack for rounding
            frozen = self._frozen()  # see _may_move: the bricks stored in baskets are often the nearest
            self._near_asleep = [
                (b, x, y)
                for b, ((x, y, _), _) in asleep.items()
                if b not in frozen and abs(x - rx) < wide and abs(y - ry) < wide
            ]
            self._near_at = (self._changes, rx, ry)
        reach = ROBOT_REACH_M
        return [b for b, x, y in self._near_asleep if abs(x - rx) < reach and abs(y - ry) < reach]

    def _check_sleeping(self, bodies: list[int]) -> list[int]:
        """Mark awake the sleeping ``bodies`` whose pose has changed (a sleeping pose does not);
        returns them."""
        c, asleep, woken = self.client, self._asleep, []
        for body in bodies:
            pose = pb.getBasePositionAndOrientation(body, physicsClientId=c)
            if pose != asleep[body]:
                self._woken(body, pose)
                woken.append(body)
        return woken

    def wake(self, body: int) -> None:
        """Wake ``body`` (moved by hand: a fault's nudge); an awake body is left as it is."""
        if self.freezer is not None:
            self.freezer.thaw(body)
        pb.changeDynamics(body, -1, activationState=pb.ACTIVATION_STATE_WAKE_UP, physicsClientId=self.client)
        if body in self._asleep:
            self._woken(body, pb.getBasePositionAndOrientation(body, physicsClientId=self.client))

    def _woken(self, body: int, pose) -> None:
        del self._asleep[body]  # touched, nudged or let go
        self._changes += 1
        self.wakes += 1
        self._anchor[body], self._rest_s[body] = pose, 0.0

    def _sleep(self, body: int, pose) -> None:
        # Bullet integrates a body once more in the step after it is sent to sleep, and wakes it if
        # its velocities then say it moves (above 0.05 m^2/s^2 in all, which the jitter of a brick
        # at rest can reach): so it is asleep only once its pose has stopped changing. The first
        # look after sending it allows for that one integration (sending it again then would only
        # cause another, its velocities zeroed by hand each time); it is sent again (from rest) if it
        # moved after that too.
        c = self.client
        pb.resetBaseVelocity(body, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), physicsClientId=c)
        pb.changeDynamics(body, -1, activationState=pb.ACTIVATION_STATE_SLEEP, physicsClientId=c)
        self._dozing[body] = (pose, True)
        self.sleeps += 1

    def _touches_robot(self, body: int) -> bool:
        if self.robot_body is None:
            return False
        return bool(pb.getContactPoints(body, self.robot_body, physicsClientId=self.client))


def _near(pose, anchor) -> bool:
    (p, q), (p0, q0) = pose, anchor
    if math.dist(p, p0) > REST_SHIFT_M:
        return False
    dot = min(1.0, abs(sum(a * b for a, b in zip(q, q0, strict=True))))
    return 2.0 * math.acos(dot) <= REST_TURN_RAD
