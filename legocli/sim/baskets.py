"""Baskets: real open boxes at the map's basket positions, so a released brick falls in under physics."""

from __future__ import annotations

import pybullet as pb

from legocli.config import BasketConfig

BASKET_RGBA = (0.35, 0.35, 0.40, 1.0)


def add_basket(client: int, x_m: float, y_m: float, cfg: BasketConfig) -> int:
    """Create one static open box (a floor plate and four walls) centred at (x, y) on the ground."""
    h, t, half = cfg.wall_height_m, cfg.wall_thickness_m, cfg.inner_size_m / 2.0
    outer = half + t
    # (half extents, centre offset) of floor and walls
    parts = [
        ((outer, outer, t / 2.0), (0.0, 0.0, t / 2.0)),
        ((t / 2.0, outer, h / 2.0), (half + t / 2.0, 0.0, h / 2.0)),
        ((t / 2.0, outer, h / 2.0), (-half - t / 2.0, 0.0, h / 2.0)),
        ((half, t / 2.0, h / 2.0), (0.0, half + t / 2.0, h / 2.0)),
        ((half, t / 2.0, h / 2.0), (0.0, -half - t / 2.0, h / 2.0)),
    ]
    extents = [list(p[0]) for p in parts]
    offsets = [list(p[1]) for p in parts]
    col = pb.createCollisionShapeArray(
        [pb.GEOM_BOX] * len(parts), halfExtents=extents, collisionFramePositions=offsets, physicsClientId=client
    )
    vis = pb.createVisualShapeArray(
        [pb.GEOM_BOX] * len(parts),
        halfExtents=extents,
        visualFramePositions=offsets,
        rgbaColors=[list(BASKET_RGBA)] * len(parts),
        physicsClientId=client,
    )
    return pb.createMultiBody(0, col, vis, basePosition=[x_m, y_m, 0.0], physicsClientId=client)
