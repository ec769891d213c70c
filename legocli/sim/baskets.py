"""Baskets: real open boxes at the map's basket positions, so a released brick falls in under physics."""

from __future__ import annotations

import pybullet as pb

from legocli.config import BasketConfig

BASKET_RGBA = (0.35, 0.35, 0.40, 1.0)
FLOOR_VISUAL_THICKNESS_M = 0.0005
"""The basket's floor is the ground itself, painted: a visual plate this thin (above the black
ground's visual, which ends at z = 0) and no collision shape of its own. A floor with a collision
box cost ~3.5 us per physics step for every brick resting on it (box-hull contacts are tested
every step, asleep or not; a brick on the ground plane costs ~0.7 us), which made the physics
step ~30 % dearer by the end of assignment 3. The ground plane also cannot be fallen through, which
a plate 1 cm thick could be (a brick released from the carry pose meets the floor at ~3.7 m/s,
~3 cm per physics step at 120 Hz; the plate's collision box had to reach 10 cm down for it). A
resting brick sinks 0.5 mm into the painted plate, less than a pixel of the cameras."""


def add_basket(client: int, x_m: float, y_m: float, cfg: BasketConfig) -> int:
    """Create one static open box (four walls on a painted floor) centred at (x, y) on the ground."""
    h, t, half = cfg.wall_height_m, cfg.wall_thickness_m, cfg.inner_size_m / 2.0
    outer = cfg.outer_half_size_m
    # (half extents, centre offset) of floor and walls
    walls = [
        ((t / 2.0, outer, h / 2.0), (half + t / 2.0, 0.0, h / 2.0)),
        ((t / 2.0, outer, h / 2.0), (-half - t / 2.0, 0.0, h / 2.0)),
        ((half, t / 2.0, h / 2.0), (0.0, half + t / 2.0, h / 2.0)),
        ((half, t / 2.0, h / 2.0), (0.0, -half - t / 2.0, h / 2.0)),
    ]
    collision = walls
    floor = FLOOR_VISUAL_THICKNESS_M
    visual = [((outer, outer, floor / 2.0), (0.0, 0.0, floor / 2.0)), *walls]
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
