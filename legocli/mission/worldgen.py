"""Randomised worlds: sample bricks in the areas, then let physics settle them.

The sampling uses the run's world stream only; settling is a short PyBullet simulation of the
bricks alone, so the same seed always gives the same settled world.
"""

from __future__ import annotations

import numpy as np

from legocli.config import Config
from legocli.formats.mapfile import MapSpec
from legocli.formats.world import BrickPlacement, WorldSpec
from legocli.geometry.transforms import quat_to_matrix
from legocli.mission.missions import get_mission
from legocli.mission.seeds import WORLD_STREAM, child_rng


def settle(bricks: list[BrickPlacement], cfg: Config) -> list[BrickPlacement]:
    """Drop the bricks on the ground and let physics settle them; return their resting poses."""
    from legocli.sim.scene import Scene  # physics only when settling

    steps = max(1, round(cfg.world.settle_time_s / cfg.sim.physics_dt_s))
    with Scene(cfg, bricks) as scene:
        scene.step(steps)
        states = scene.brick_states()
    return [
        BrickPlacement(
            brick_class=b.brick_class,
            area=b.area,
            position_m=tuple(round(v, 9) for v in s.position_m),
            orientation_xyzw=_normalised(s.orientation_xyzw),
            pose=pose_label(s.orientation_xyzw),
            colour_rgba=b.colour_rgba,
        )
        for b, s in zip(bricks, states, strict=True)
    ]


def pose_label(orientation_xyzw) -> str:
    """How a brick rests, from where its z axis points: up standing, down upside down, else lying.

    Recomputed after settling, because physics may tip a brick out of the pose it was dropped in.
    """
    z_up = quat_to_matrix(orientation_xyzw)[2, 2]
    if z_up > 0.7:
        return "standing"
    if z_up < -0.7:
        return "upside_down"
    return "lying"


def _normalised(q) -> tuple[float, float, float, float]:
    v = np.asarray(q, dtype=float)
    v = v / np.linalg.norm(v)
    if v[3] < 0:
        v = -v
    return tuple(round(float(x), 12) for x in v)


def generate_world(assignment: int, seed: int, map_spec: MapSpec, map_text: str, cfg: Config) -> WorldSpec:
    """The settled world of an assignment for a seed (its mission samples the bricks).

    Args:
        assignment: the assignment's number.
        seed: the run's seed (the world stream of it is used).
        map_spec: the parsed map (areas give where bricks go).
        map_text: the map file's text, recorded in the world so it can be rebuilt anywhere.
        cfg: configuration (area radius, drop height, physics settings for settling).
    """
    bricks = get_mission(assignment).sample_bricks(map_spec, cfg, child_rng(seed, WORLD_STREAM))
    return WorldSpec(
        assignment=assignment,
        seed=seed,
        map_path=str(map_spec.path),
        map_text=map_text,
        area_radius_m=cfg.world.area_radius_m,
        settled=True,
        bricks=tuple(settle(bricks, cfg)),
    )
