"""Randomised worlds: sample bricks in the areas, then let physics settle them.

The sampling uses the run's world stream only; settling is a short PyBullet simulation of the
bricks alone, so the same seed always gives the same settled world.
"""

from __future__ import annotations

import math

import numpy as np

from legocli.catalog import NUM_CLASSES
from legocli.config import Config
from legocli.formats.mapfile import MapSpec
from legocli.formats.world import BrickPlacement, WorldSpec
from legocli.geometry.transforms import quat_from_yaw, quat_to_matrix
from legocli.mission.seeds import WORLD_STREAM, child_rng

BRIGHT_COLOURS = (
    (0.90, 0.10, 0.10, 1.0),
    (0.95, 0.75, 0.05, 1.0),
    (0.10, 0.45, 0.90, 1.0),
    (0.15, 0.75, 0.25, 1.0),
    (0.95, 0.95, 0.95, 1.0),
    (0.95, 0.45, 0.05, 1.0),
)
"""Brick colours; all far above the localization threshold on the black floor."""


def sample_assignment1(map_spec: MapSpec, cfg: Config, rng: np.random.Generator) -> list[BrickPlacement]:
    """One standing brick per area: random class, yaw, and centre uniform in the area's disc."""
    out = []
    radius = cfg.world.area_radius_m
    for area, (cx, cy) in enumerate(map_spec.areas_xy, start=1):
        cls = int(rng.integers(NUM_CLASSES))
        r = radius * math.sqrt(float(rng.random()))
        a = 2.0 * math.pi * float(rng.random())
        yaw = float(rng.uniform(-math.pi, math.pi))
        colour = BRIGHT_COLOURS[int(rng.integers(len(BRIGHT_COLOURS)))]
        out.append(
            BrickPlacement(
                brick_class=cls,
                area=area,
                position_m=(cx + r * math.cos(a), cy + r * math.sin(a), cfg.world.drop_height_m),
                orientation_xyzw=quat_from_yaw(yaw),
                pose="standing",
                colour_rgba=colour,
            )
        )
    return out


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
    """The settled world of an assignment for a seed.

    Args:
        assignment: 1, 2 or 3.
        seed: the run's seed (the world stream of it is used).
        map_spec: the parsed map (areas give where bricks go).
        map_text: the map file's text, recorded in the world so it can be rebuilt anywhere.
        cfg: configuration (area radius, drop height, physics settings for settling).
    """
    rng = child_rng(seed, WORLD_STREAM)
    if assignment in (1, 2):
        bricks = sample_assignment1(map_spec, cfg, rng)
    else:
        from legocli.mission.sampling import sample_assignment3

        bricks = sample_assignment3(map_spec, cfg.world.area_radius_m, rng)
    return WorldSpec(
        assignment=assignment,
        seed=seed,
        map_path=str(map_spec.path),
        map_text=map_text,
        area_radius_m=cfg.world.area_radius_m,
        settled=True,
        bricks=tuple(settle(bricks, cfg)),
    )
