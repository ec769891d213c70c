"""Bricks asleep in a basket are made static (sim/freezer.py); the others stay as they were."""

from __future__ import annotations

import dataclasses

import pybullet as pb

from legocli.config import Config
from legocli.formats.world import BrickPlacement
from legocli.sim.freezer import BasketFreezer
from legocli.sim.scene import Scene

STRIDE = 2
BASKET_XY = (1.0, 0.0)


def _scene(bricks_xyz) -> Scene:
    cfg = Config()
    cfg = cfg.replace(sim=dataclasses.replace(cfg.sim, steady_stride=STRIDE))
    colour = (1.0, 1.0, 1.0, 1.0)
    scene = Scene(cfg, [BrickPlacement(3, 1, xyz, (0, 0, 0, 1), "standing", colour) for xyz in bricks_xyz])
    scene.add_baskets([BASKET_XY])
    return scene


def _steady(scene: Scene, seconds: float) -> None:
    for _ in range(round(seconds * 60)):
        scene.step(2, STRIDE)


def _mass(scene: Scene, body: int) -> float:
    return pb.getDynamicsInfo(body, -1, physicsClientId=scene.client)[0]


def test_a_brick_dropped_into_a_basket_is_made_static_once_asleep_and_one_outside_is_not():
    with _scene([(BASKET_XY[0], BASKET_XY[1], 0.05), (0.0, 0.0, 0.0)]) as scene:
        stored, outside = scene.brick_bodies
        mass = _mass(scene, stored)
        scene.step(2, STRIDE)
        assert scene.sleeper.freezer.frozen == frozenset()  # falling: awake
        _steady(scene, 2.0)
        assert scene.sleeper.all_asleep
        assert scene.sleeper.freezer.frozen == {stored}
        assert _mass(scene, stored) == 0.0 and _mass(scene, outside) == mass > 0.0


def test_a_brick_dropped_onto_a_stored_one_lands_on_it_and_leaves_it_where_it_was():
    with _scene([(BASKET_XY[0], BASKET_XY[1], 0.05)]) as scene:
        _steady(scene, 2.0)
        (stored,) = scene.brick_bodies
        assert stored in scene.sleeper.freezer.frozen
        before = pb.getBasePositionAndOrientation(stored, physicsClientId=scene.client)
        top = scene.add_brick(BrickPlacement(3, 1, (BASKET_XY[0], BASKET_XY[1], 0.12), (0, 0, 0, 1), "x", (1, 1, 1, 1)))
        touched, deepest_m = False, 0.0
        for _ in range(120):  # 2 s
            scene.step(2, STRIDE)
            contacts = pb.getContactPoints(top, stored, physicsClientId=scene.client)
            touched = touched or bool(contacts)
            deepest_m = min([deepest_m, *(p[8] for p in contacts)])
        assert touched and deepest_m > -0.002  # it landed on the stored brick, not through it
        assert pb.getBasePositionAndOrientation(stored, physicsClientId=scene.client) == before
        assert scene.sleeper.is_asleep(top) and top in scene.sleeper.freezer.frozen


def test_waking_a_stored_brick_gives_it_its_mass_and_inertia_back_to_the_bit():
    with _scene([(BASKET_XY[0], BASKET_XY[1], 0.05)]) as scene:
        (body,) = scene.brick_bodies
        c = scene.client
        mass, _, inertia = pb.getDynamicsInfo(body, -1, physicsClientId=c)[:3]
        _steady(scene, 2.0)
        assert _mass(scene, body) == 0.0
        scene.wake(body)
        assert pb.getDynamicsInfo(body, -1, physicsClientId=c)[:3][0] == mass
        assert pb.getDynamicsInfo(body, -1, physicsClientId=c)[2] == inertia
        assert body not in scene.sleeper.freezer.frozen and not scene.sleeper.is_asleep(body)


def test_inside_means_between_the_walls_and_below_their_top():
    freezer = BasketFreezer(0, [(1.0, 2.0)], inner_half_m=0.15, wall_height_m=0.1)
    assert freezer.inside((1.1, 1.9, 0.01))
    assert not freezer.inside((1.16, 2.0, 0.01))  # beyond a wall's inner face
    assert not freezer.inside((1.0, 2.0, 0.11))  # resting on something above the rims
    assert not freezer.inside((0.0, 0.0, 0.01))
