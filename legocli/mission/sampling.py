"""Random bricks in the areas: one standing brick per area (assignments 1-2), or 0-3 per area, any
class, standing, lying or upside down (assignment 3).

In assignment 3 (:func:`sample_assignment3`) each brick's footprint (the ground projection of its
bounding box, a rotated rectangle) lies entirely inside its area, at least ``min_gap_m`` from
every other footprint. Poses:

* ``standing``: brick frame = world frame up to yaw (studs up);
* ``lying``: rotated +/-90 degrees about the brick's long axis y, so it rests on a long side face;
* ``upside_down``: rotated 180 degrees about x, studs on the ground.

Classes 0, 1 and 7 always stand, as in the original (a 1x1 brick on its side or a flat 1x2/1x4
upside down on its studs is not a pose the course asks for). Each brick is then placed so that its
lowest point is ``clearance_m`` above the ground; whether a pose is stable is for the physics to
settle (:func:`legocli.mission.worldgen.settle`).

Draws from the generator, in order, per area 1-4: the count; per brick its class, pose, side sign
and colour; then, per placement attempt of each brick, yaw and position (rejection sampling). The
same generator state always gives the same bricks.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from legocli.catalog import BRIGHT_COLOURS, NUM_CLASSES, brick
from legocli.config import Config
from legocli.formats.mapfile import MapSpec
from legocli.formats.world import POSES, BrickPlacement
from legocli.geometry.polygons import convex_hull, polygon_gap, polygon_inside_circle
from legocli.geometry.transforms import matrix_to_quat, quat_from_yaw, quat_to_matrix, rot_x, rot_y, rot_z

MAX_BRICKS_PER_AREA = 3
"""The report's maximum (section 2.0.3); the minimum is 0."""
STANDING_ONLY_CLASSES = frozenset({0, 1, 7})
"""Classes the original always spawned standing."""
MIN_GAP_M = 0.025
"""Least distance between two footprints, metres: room for an open finger (8 mm pad plus the 12 mm
grip margin) beside a brick without touching its neighbour."""
CLEARANCE_M = 0.003
"""Height of a brick's lowest point above the ground when dropped, metres."""
MAX_BRICK_ATTEMPTS = 200
"""Positions tried for one brick before the area is started again."""
MAX_AREA_ATTEMPTS = 200
"""Fresh starts of one area (same classes and poses) before giving up."""


def pose_rotation(pose: str, side_sign: int = 1) -> np.ndarray:
    """Rotation (3, 3) of the brick frame before yaw for a pose.

    Args:
        pose: one of :data:`~legocli.formats.world.POSES`.
        side_sign: +1 or -1, which long side face a lying brick rests on.
    """
    if pose == "standing":
        return np.eye(3)
    if pose == "lying":
        return rot_y(side_sign * math.pi / 2.0)
    if pose == "upside_down":
        return rot_x(math.pi)
    raise ValueError(f"pose must be one of {POSES}, got {pose!r}")


def _box_corners(brick_class: int) -> np.ndarray:
    b = brick(brick_class)
    hx, hy = b.size_x_m / 2.0, b.size_y_m / 2.0
    return np.array([[sx * hx, sy * hy, z] for sx in (-1, 1) for sy in (-1, 1) for z in (0.0, b.height_m)])


def footprint_polygon(brick_class: int, position_m, orientation_xyzw) -> np.ndarray:
    """Ground projection (n, 2) of a brick's bounding box in the world frame, counter-clockwise.

    Args:
        brick_class: class index 0-10.
        position_m: brick origin (centre of the bottom face) in the world, metres.
        orientation_xyzw: unit quaternion of the brick frame, xyzw.
    """
    corners = _box_corners(brick_class) @ quat_to_matrix(orientation_xyzw).T + np.asarray(position_m, dtype=float)
    return convex_hull(corners[:, :2])


def placement_footprint(placement: BrickPlacement) -> np.ndarray:
    """:func:`footprint_polygon` of a placement."""
    return footprint_polygon(placement.brick_class, placement.position_m, placement.orientation_xyzw)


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


def _sample_pose(brick_class: int, rng: np.random.Generator) -> tuple[str, int]:
    pose = "standing" if brick_class in STANDING_ONLY_CLASSES else POSES[int(rng.integers(len(POSES)))]
    side_sign = 1 if rng.random() < 0.5 else -1
    return pose, side_sign


def sample_assignment3(
    map_spec: MapSpec,
    area_radius_m: float,
    rng: np.random.Generator,
    min_gap_m: float = MIN_GAP_M,
    clearance_m: float = CLEARANCE_M,
) -> list[BrickPlacement]:
    """Bricks for an assignment 3 world (before the physics settles them).

    Args:
        map_spec: the map; bricks go in its areas.
        area_radius_m: radius of every area, metres.
        rng: the run's world stream.
        min_gap_m: least distance between two footprints, metres.
        clearance_m: height of each brick's lowest point above the ground, metres.

    Returns:
        The bricks, area by area (0-3 each), with their pose recorded.

    Raises:
        ValueError: when an area is too small to hold its bricks after many attempts.
    """
    out: list[BrickPlacement] = []
    for area, centre in enumerate(map_spec.areas_xy, start=1):
        count = int(rng.integers(0, MAX_BRICKS_PER_AREA + 1))
        specs = []
        for _ in range(count):
            cls = int(rng.integers(NUM_CLASSES))
            pose, side_sign = _sample_pose(cls, rng)
            colour = BRIGHT_COLOURS[int(rng.integers(len(BRIGHT_COLOURS)))]
            specs.append((cls, pose, side_sign, colour))
        out.extend(_place_area(area, centre, area_radius_m, specs, rng, min_gap_m, clearance_m))
    return out


def _footprint_bounds(cls: int, R_pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Corners (min, max) of the footprint in the yaw-free frame, relative to the brick origin."""
    local = _box_corners(cls) @ R_pose.T
    return local[:, :2].min(axis=0), local[:, :2].max(axis=0)


def _place_area(area, centre, area_radius_m, specs, rng, min_gap_m, clearance_m) -> list[BrickPlacement]:
    """Rejection sampling of the bricks of one area; the whole area starts again when one fails."""
    cx, cy = float(centre[0]), float(centre[1])
    for cls, pose, side_sign, _ in specs:
        lo, hi = _footprint_bounds(cls, pose_rotation(pose, side_sign))
        if math.hypot(*(hi - lo)) / 2.0 > area_radius_m:
            raise ValueError(f"area {area}: a {pose} brick of class {cls} cannot fit in radius {area_radius_m} m")
    for _ in range(MAX_AREA_ATTEMPTS):
        placed: list[tuple[BrickPlacement, np.ndarray]] = []
        for cls, pose, side_sign, colour in specs:
            got = _place_one(area, (cx, cy), area_radius_m, cls, pose, side_sign, colour, placed, rng, min_gap_m)
            if got is None:
                break
            placed.append(got)
        else:
            return [lift_to_clearance(p, clearance_m) for p, _ in placed]
    raise ValueError(f"area {area}: cannot fit {len(specs)} bricks in radius {area_radius_m} m")


def _place_one(area, centre, area_radius_m, cls, pose, side_sign, colour, placed, rng, min_gap_m):
    R_pose = pose_rotation(pose, side_sign)
    lo, hi = _footprint_bounds(cls, R_pose)
    offset_xy = (lo + hi) / 2.0  # footprint centre relative to the origin, before yaw
    half_min = float((hi - lo).min()) / 2.0
    reach_m = area_radius_m - half_min
    if reach_m <= 0.0:
        return None
    for _ in range(MAX_BRICK_ATTEMPTS):
        yaw = float(rng.uniform(-math.pi, math.pi))
        r = reach_m * math.sqrt(float(rng.random()))
        a = 2.0 * math.pi * float(rng.random())
        fx, fy = centre[0] + r * math.cos(a), centre[1] + r * math.sin(a)
        c, s = math.cos(yaw), math.sin(yaw)
        ox = fx - (c * offset_xy[0] - s * offset_xy[1])
        oy = fy - (s * offset_xy[0] + c * offset_xy[1])
        R = rot_z(yaw) @ R_pose
        q = tuple(float(v) for v in matrix_to_quat(R))
        poly = footprint_polygon(cls, (ox, oy, 0.0), q)
        if not polygon_inside_circle(poly, centre, area_radius_m):
            continue
        if any(polygon_gap(poly, other) < min_gap_m for _, other in placed):
            continue
        placement = BrickPlacement(cls, area, (float(ox), float(oy), 0.0), q, pose, colour)
        return placement, poly
    return None


def lift_to_clearance(p: BrickPlacement, clearance_m: float) -> BrickPlacement:
    """The placement raised so that its lowest point is ``clearance_m`` above the ground."""
    lowest = float((_box_corners(p.brick_class) @ quat_to_matrix(p.orientation_xyzw).T)[:, 2].min())
    x, y, _ = p.position_m
    return dataclasses.replace(p, position_m=(x, y, clearance_m - lowest))
