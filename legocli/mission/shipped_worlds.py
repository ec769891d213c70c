"""The example worlds shipped in ``worlds/``: the original project's scenes and one generated world each.

``original-assignment<N>``: the bricks the original project (ROS + Gazebo) actually spawned, from
its spawner's ground-truth files (positions and classes, ``shared/reference/original-implementation.md``,
"Worlds the original actually ran"). Those files did not record yaw, nor whether a brick stood or
lay, so they are chosen here by a draw from a fixed seed: yaw uniform; assignments 1-2 standing (as
the course spawns them), assignment 3 standing, lying or upside down as legocli's own sampler draws
them (:mod:`legocli.mission.sampling`: classes 0, 1 and 7 always stand). A draw is kept only when
the brick's footprint, centred on the recorded position, lies inside its area (up to
:data:`RIM_OVERHANG_M` beyond the rim, where the original put some) and clear of its neighbours; then
physics settles the bricks (:func:`legocli.mission.worldgen.settle`). Each file's
``note`` says so.

``seed<S>-assignment<N>``: the world ``legocli world --assignment N --seed S`` generates.

``python -m legocli.mission.shipped_worlds`` rewrites them all (a test checks the shipped files
are what this module makes).
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from pathlib import Path

import numpy as np

from legocli.catalog import BRIGHT_COLOURS
from legocli.formats.mapfile import load_map
from legocli.formats.world import POSES, BrickPlacement, WorldSpec, save_world
from legocli.geometry.polygons import polygon_gap, polygon_inside_circle
from legocli.geometry.transforms import matrix_to_quat, rot_z
from legocli.mission.runner import default_map, load_inputs, make_config
from legocli.mission.sampling import (
    CLEARANCE_M,
    MIN_GAP_M,
    STANDING_ONLY_CLASSES,
    footprint_polygon,
    lift_to_clearance,
    pose_rotation,
)
from legocli.mission.worldgen import settle
from legocli.resources import WORLDS_DIR, map_label

ORIGINAL_SPAWNS: dict[int, tuple[tuple[int, float, float, int], ...]] = {
    1: ((1, -3.0657, 2.8435, 9), (2, -0.9503, 2.8627, 0), (3, 1.0435, 2.9615, 7), (4, 2.9916, 2.9576, 2)),
    2: ((1, -3.0089, 2.9081, 5), (2, -0.9418, 2.9044, 5), (3, 1.0186, 2.9378, 9), (4, 2.9518, 2.9341, 0)),
    3: (
        (1, 1.946, 1.886, 0),
        (1, 1.916, 2.086, 8),
        (1, 2.118, 2.038, 9),
        (2, 3.12, 4.0, 7),
        (2, 2.88, 4.0, 9),
        (3, -0.054, -2.114, 4),
        (3, -0.084, -1.914, 2),
        (3, 0.118, -1.962, 10),
        (4, -1.88, 1.0, 9),
        (4, -2.12, 1.0, 5),
    ),
}
"""Per assignment, the original's spawned bricks: (area 1-4, x metres, y metres, class 0-10)."""
ORIGINAL_ANY_POSE = {1: False, 2: False, 3: True}
"""Per assignment, whether the original spawned its bricks in any pose (else all standing)."""
CHOICE_SEED = 2024
"""Seed of the draw of the yaws, poses and colours the original did not record."""
GENERATED_SEED = 7
"""Seed of the shipped generated worlds."""
MAX_DRAWS = 1000
"""Draws of pose and yaw tried for one brick."""
RIM_OVERHANG_M = 0.02
"""How far a footprint may reach beyond its area's rim, metres: the original spawned some bricks so
close to the rim (a 2 x 2 brick 0.124 m from the centre of a 0.15 m area) that no yaw keeps them inside."""


def original_name(assignment: int) -> str:
    """File name (without ``.json``) of the original's world of an assignment."""
    return f"original-assignment{assignment}"


def generated_name(assignment: int, seed: int = GENERATED_SEED) -> str:
    """File name (without ``.json``) of the shipped generated world of an assignment."""
    return f"seed{seed}-assignment{assignment}"


def _placed_at(cls: int, area: int, xy, pose: str, side: int, yaw: float, colour) -> tuple[BrickPlacement, np.ndarray]:
    """A brick whose footprint is centred on ``xy``, and that footprint."""
    q = tuple(float(v) for v in matrix_to_quat(rot_z(yaw) @ pose_rotation(pose, side)))
    at_origin = footprint_polygon(cls, (0.0, 0.0, 0.0), q)
    centre = (at_origin.min(axis=0) + at_origin.max(axis=0)) / 2.0
    origin = (float(xy[0] - centre[0]), float(xy[1] - centre[1]), 0.0)
    return BrickPlacement(cls, area, origin, q, pose, colour), at_origin - centre + np.asarray(xy, dtype=float)


def original_bricks(assignment: int, area_radius_m: float) -> list[BrickPlacement]:
    """The original's bricks of an assignment with the chosen yaw, pose and colour, before settling.

    Raises:
        ValueError: when no draw fits a brick in its area (not the case for the recorded spawns).
    """
    rng = np.random.default_rng([CHOICE_SEED, assignment])
    centres = load_map(default_map(assignment)).areas_xy
    placed: list[tuple[BrickPlacement, np.ndarray]] = []
    for area, x, y, cls in ORIGINAL_SPAWNS[assignment]:
        colour = BRIGHT_COLOURS[int(rng.integers(len(BRIGHT_COLOURS)))]
        for _ in range(MAX_DRAWS):
            free = ORIGINAL_ANY_POSE[assignment] and cls not in STANDING_ONLY_CLASSES
            pose = POSES[int(rng.integers(len(POSES)))] if free else "standing"
            side = 1 if rng.random() < 0.5 else -1
            yaw = float(rng.uniform(-math.pi, math.pi))
            brick, poly = _placed_at(cls, area, (x, y), pose, side, yaw, colour)
            inside = polygon_inside_circle(poly, centres[area - 1], area_radius_m + RIM_OVERHANG_M)
            if inside and all(polygon_gap(poly, other) >= MIN_GAP_M for _, other in placed):
                placed.append((brick, poly))
                break
        else:
            raise ValueError(f"assignment {assignment}: no pose and yaw fit the class {cls} brick at ({x}, {y})")
    return [lift_to_clearance(b, CLEARANCE_M) for b, _ in placed]


def original_world(assignment: int) -> WorldSpec:
    """The original's world of an assignment, settled by physics."""
    cfg = make_config(assignment)
    path = default_map(assignment)
    bricks = settle(original_bricks(assignment, cfg.world.area_radius_m), cfg)
    note = (
        f"The bricks the original project spawned for assignment {assignment} (positions and classes from its "
        "spawner's ground-truth files). Yaw, pose and colour were not recorded: drawn from a fixed seed so that each "
        "brick fits its area (at most 2 cm over the rim) clear of the others, then settled by physics "
        "(legocli/mission/shipped_worlds.py)."
    )
    text = path.read_text(encoding="utf-8")
    return WorldSpec(assignment, None, map_label(path), text, cfg.world.area_radius_m, True, tuple(bricks), note)


def generated_world(assignment: int, seed: int = GENERATED_SEED) -> WorldSpec:
    """The world ``legocli world --assignment N --seed S`` writes, with a note saying so."""
    world = load_inputs(make_config(assignment), seed).world
    note = f"Generated by `legocli world --assignment {assignment} --seed {seed}`: the world of `--seed {seed}`."
    return dataclasses.replace(world, note=note)


def shipped_worlds() -> dict[str, WorldSpec]:
    """Every shipped world by name, as this module makes them."""
    out = {}
    for assignment in sorted(ORIGINAL_SPAWNS):
        out[original_name(assignment)] = original_world(assignment)
        out[generated_name(assignment)] = generated_world(assignment)
    return out


def main(argv: list[str] | None = None) -> None:
    """Write the shipped worlds (``python -m legocli.mission.shipped_worlds``)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=WORLDS_DIR, help=f"output folder (default {WORLDS_DIR})")
    args = parser.parse_args(argv)
    for name, world in shipped_worlds().items():
        save_world(args.out / f"{name}.json", world)
        print(f"wrote {args.out / f'{name}.json'} ({len(world.bricks)} bricks)")


if __name__ == "__main__":
    main()
