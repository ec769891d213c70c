"""A brick released above a basket lands on its floor: it must not fall through it (physics)."""

from __future__ import annotations

import math

import pybullet as pb
import pytest

from legocli.catalog import NUM_CLASSES
from legocli.config import Config
from legocli.formats.world import BrickPlacement
from legocli.geometry.transforms import matrix_to_quat, rot_x, rot_y, rot_z
from legocli.sim.scene import Scene

RELEASE_HEIGHT_M = 0.77
"""Height of the brick's origin when the gripper opens over a basket in an episode (carry pose)."""
CONTACT_SLACK_M = 0.004
"""How far into the ground a resting brick may reach (contact slop); one that fell through the
floor would reach far further."""


def _height_above_ground_m(scene: Scene, body: int) -> float:
    """Signed distance from the brick's collision shape to the ground plane (negative: inside it)."""
    points = pb.getClosestPoints(body, scene.ground, 0.05, physicsClientId=scene.client)
    return min((p[8] for p in points), default=0.05)


@pytest.mark.parametrize("tilt", [(0.0, 0.0), (math.pi / 2, 0.3), (0.4, math.pi / 2), (math.pi, 1.1), (1.0, 2.0)])
def test_a_brick_dropped_from_the_carry_height_stays_on_the_basket_floor(tilt):
    cfg = Config()
    rotation = rot_z(0.7) @ rot_x(tilt[0]) @ rot_y(tilt[1])
    quat = tuple(matrix_to_quat(rotation))
    placements = [
        BrickPlacement(c, 1, (2.0 * c, 0.0, RELEASE_HEIGHT_M), quat, "standing", (1, 0, 0, 1))
        for c in range(NUM_CLASSES)
    ]
    with Scene(cfg, placements) as scene:
        scene.add_baskets([(2.0 * c, 0.0) for c in range(NUM_CLASSES)])
        scene.step(round(2.0 / cfg.sim.physics_dt_s))
        for state in scene.brick_states():
            c = state.brick_class
            assert abs(state.position_m[0] - 2.0 * c) < cfg.baskets.inner_size_m / 2, f"class {c} left its basket"
            height = _height_above_ground_m(scene, state.body)
            # The basket's floor is the ground (see legocli.sim.baskets).
            assert height > -CONTACT_SLACK_M, f"class {c} sank to {height * 1000:.1f} mm"
