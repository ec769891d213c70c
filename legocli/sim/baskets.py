"""Baskets: real open boxes at the map's basket positions, so a released brick falls in under physics."""

from __future__ import annotations

import pybullet as pb

from legocli.config import BasketConfig

BASKET_RGBA = (0.35, 0.35, 0.40, 1.0)
FLOOR_COLLISION_DEPTH_M = 0.10
"""How far the floor plate's collision box reaches below its top. A brick released from the carry
pose falls ~0.7 m and meets the floor at ~3.7 m/s, about 3 cm per physics step at 120 Hz: through
a plate 1 cm thick it ends a step below it, where the contact pushes it further down (measured:
bricks resting 1-6 cm under the ground). A box that deep is never crossed in one step, so the
contact always pushes up. It reaches under the ground plane, where nothing else is; the visual
plate stays as thin as the walls."""


def add_basket(client: int, x_m: float, y_m: float, cfg: BasketConfig) -> int:
    """Create one static open box (a floor plate and four walls) centred at (x, y) on the ground."""
    h, t, half = cfg.wall_height_m, cfg.wall_thickness_m, cfg.inner_size_m / 2.0
    outer = cfg.outer_half_size_m
    # (half extents, centre offset) of floor and walls
    walls = [
        ((t / 2.0, outer, h / 2.0), (half + t / 2.0, 0.0, h / 2.0)),
        ((t / 2.0, outer, h / 2.0), (-half - t / 2.0, 0.0, h / 2.0)),
        ((half, t / 2.0, h / 2.0), (0.0, half + t / 2.0, h / 2.0)),
        ((half, t / 2.0, h / 2.0), (0.0, -half - t / 2.0, h / 2.0)),
    ]
    floor_depth = FLOOR_COLLISION_DEPTH_M
    collision = [((outer, outer, floor_depth / 2.0), (0.0, 0.0, t - floor_depth / 2.0)), *walls]
    visual = [((outer, outer, t / 2.0), (0.0, 0.0, t / 2.0)), *walls]
    col = pb.createCollisionShapeArray(
        [pb.GEOM_BOX] * len(collision),
        halfExtents=[list(e) for e, _ in collision],
        collisionFramePositions=[list(o) for _, o in collision],
        physicsClientId=client,
    )
    vis = pb.createVisualShapeArray(
        [pb.GEOM_BOX] * len(visual),
        halfExtents=[list(e) for e, _ in visual],
        visualFramePositions=[list(o) for _, o in visual],
        rgbaColors=[list(BASKET_RGBA)] * len(visual),
        physicsClientId=client,
    )
    return pb.createMultiBody(0, col, vis, basePosition=[x_m, y_m, 0.0], physicsClientId=client)
