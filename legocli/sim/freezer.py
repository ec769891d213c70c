"""Bricks asleep in a basket made static: stored for good, they leave the physics' work.

A sleeping body is not integrated, but Bullet still keeps its pairs: measured with callgrind
(``benchmarks/bench_step_instructions.py --variants robot baskets stored``), the default world's 12
bricks asleep in their baskets added about a fifth to every step of the robot driving while the
ground and the baskets were awake (every brick tested against them), and 3.7 % since they sleep too
(:func:`legocli.sim.sleeper.sleep_static`; the sleeping bricks' pairs among themselves), none once
they are static (mass 0: the pairs of two static bodies are not even listed).
Nothing of the mission ever touches a stored brick again (no pick reaches into a basket, and the
faults nudge only bricks outside them), so a brick that has come to rest inside a basket's walls is
made static as it falls asleep; a brick dropped later lands on it as on one asleep, which the
landing does not move (it rests on the floor between the walls). :meth:`BasketFreezer.thaw` gives a
stored brick its mass and inertia back, to the bit, should something move it by hand.

Like :mod:`legocli.sim.sleeper`, this is the simulator's engine management, never the robot's
knowledge: it reads true poses only to decide what the physics may skip.
"""

from __future__ import annotations

from collections.abc import Sequence

import pybullet as pb


class BasketFreezer:
    """Makes bricks that fall asleep inside a basket static, and gives them their mass back on demand.

    Args:
        client: the PyBullet client.
        baskets_xy: the baskets' centres on the ground, metres (world frame).
        inner_half_m: half the inner size of a basket (its walls' inner faces), metres.
        wall_height_m: height of the walls, metres: a brick whose centre of mass is higher (resting
            on a rim, say) is not inside.
    """

    def __init__(self, client: int, baskets_xy: Sequence[Sequence[float]], inner_half_m: float, wall_height_m: float):
        self.client = client
        self.baskets_xy = [(float(x), float(y)) for x, y in baskets_xy]
        self.inner_half_m = float(inner_half_m)
        self.wall_height_m = float(wall_height_m)
        self._dynamics: dict[int, tuple[float, tuple[float, float, float]]] = {}  # body -> (mass, inertia)

    @property
    def frozen(self) -> frozenset[int]:
        """The bodies made static so far and not thawed."""
        return frozenset(self._dynamics)

    def inside(self, position_m: Sequence[float]) -> bool:
        """Whether a centre of mass lies between a basket's walls, below their top."""
        x, y, z = position_m
        half = self.inner_half_m
        if z > self.wall_height_m:
            return False
        return any(abs(x - bx) < half and abs(y - by) < half for bx, by in self.baskets_xy)

    def settled(self, body: int, pose) -> None:
        """A brick has just fallen asleep at ``pose`` (centre of mass position, xyzw): made static
        when that is inside a basket."""
        if body in self._dynamics or not self.inside(pose[0]):
            return
        info = pb.getDynamicsInfo(body, -1, physicsClientId=self.client)
        self._dynamics[body] = (info[0], tuple(info[2]))
        pb.changeDynamics(body, -1, mass=0.0, physicsClientId=self.client)

    def thaw(self, body: int) -> None:
        """Give a stored brick its mass and inertia back (a body not made static is left alone)."""
        dynamics = self._dynamics.pop(body, None)
        if dynamics is None:
            return
        mass, inertia = dynamics
        # Setting the mass recomputes the inertia from the collision shape: the URDF's is set after it.
        pb.changeDynamics(body, -1, mass=mass, physicsClientId=self.client)
        pb.changeDynamics(body, -1, localInertiaDiagonal=list(inertia), physicsClientId=self.client)
