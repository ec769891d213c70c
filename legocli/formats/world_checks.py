"""Checks that a world file describes a real world: bricks that do not interpenetrate, areas not overfull.

Two bricks interpenetrate when their solids overlap by more than :data:`OVERLAP_TOLERANCE_M`
(the penetration depth of :mod:`legocli.geometry.solids`). A brick's solid is the shape the
physics collides with: the convex hull of its body and stud tops (:mod:`legocli.assets.brick_mesh`),
in its pose. Its bounding box (the catalogue's footprint and height) holds it, so the boxes are
compared first and the hulls only where boxes overlap. For standing bricks on the ground this is the
overlap of their footprints; for lying, upside-down or tipped ones, of their solids in 3-D (a brick
leaning on another is allowed). Duplicate bricks (the same pose twice) overlap by their whole size.

Capacity of an area: bricks rest side by side on the ground, so their footprints (the ground
projections of their boxes) do not overlap. A brick's origin lies within ``r + s`` of its area's
centre (``r`` the area radius, ``s`` the loader's slack :data:`AREA_SLACK_M`) and no point of its
box is farther than ``e`` from its origin (:func:`max_reach_m`, 0.087 m for X1_Y4_Z2), so every
footprint lies in the disc of radius ``r + s + e``; and a box's ground projection is never smaller
than its smallest face (``a``, :func:`min_footprint_m2`, 0.031 x 0.031 m for X1_Y1_Z2). At most
``floor(pi (r + s + e)^2 / a)`` bricks fit: 370 for the default radius of 0.15 m.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import cache
from typing import Any

import numpy as np

from legocli.assets.brick_mesh import collision_points_m
from legocli.assets.hull import convex_hull
from legocli.catalog import BRICKS, brick
from legocli.geometry.solids import (
    Box,
    ConvexSolid,
    box_penetration_depths_m,
    convex_penetration_depth_m,
    solid_from_triangles,
)
from legocli.geometry.transforms import quat_to_matrix

AREA_SLACK_M = 0.1
"""How far beyond its area's radius a brick's origin may lie, metres: a brick dropped near the rim
can tip over or slide while it settles."""
OVERLAP_TOLERANCE_M = 0.003
"""Deepest overlap of two bricks' solids a world may hold, metres. Resting bricks touch, and the
physics lets a brick tipped against another sink into it: among 8000 generated worlds settled by
physics (seeds 0-7999), the deepest is 2.2 mm between the hulls (seed 3442; Bullet itself reports
1.3 mm for seed 961's 1.8 mm, the rest being the hulls' edges that its 1 mm collision margin
rounds off). Their bounding boxes overlap by up to 6.7 mm (seed 2391: a brick leaning into a
fillet's cove), which is why the hulls decide."""


def max_reach_m() -> float:
    """Farthest any point of any brick's box lies from its origin (the bottom face's centre), metres."""
    return max(math.sqrt((b.size_x_m / 2) ** 2 + (b.size_y_m / 2) ** 2 + b.height_m**2) for b in BRICKS)


def min_footprint_m2() -> float:
    """The smallest face of any brick's box, square metres: no pose covers less ground than that."""
    return min(min(b.size_x_m * b.size_y_m, b.size_x_m * b.height_m, b.size_y_m * b.height_m) for b in BRICKS)


def area_capacity(area_radius_m: float) -> int:
    """The most bricks an area of this radius can hold side by side (see the module docstring).

    Args:
        area_radius_m: the area's radius, metres (finite, positive).
    """
    reach_m = area_radius_m + AREA_SLACK_M + max_reach_m()
    return math.floor(math.pi * reach_m**2 / min_footprint_m2())


def brick_box(brick_class: int, position_m: Sequence[float], orientation_xyzw: Sequence[float]) -> Box:
    """The bounding box of a brick in its pose.

    Args:
        brick_class: class index 0-10.
        position_m: the brick frame's origin (centre of the bottom face), world frame, metres.
        orientation_xyzw: unit quaternion of the brick frame, xyzw.
    """
    b = brick(brick_class)
    R = quat_to_matrix(orientation_xyzw)
    centre = np.asarray(position_m, dtype=float) + R[:, 2] * (b.height_m / 2.0)
    return Box(centre, R, np.array(b.size_m) / 2.0)


@cache
def _class_solid(brick_class: int) -> ConvexSolid:
    """The collision hull of a class in the brick frame (computed once: a few tens of ms)."""
    hull = convex_hull(collision_points_m(brick(brick_class)))
    return solid_from_triangles(hull.vertices_m, hull.triangles)


def brick_solid(brick_class: int, position_m: Sequence[float], orientation_xyzw: Sequence[float]) -> ConvexSolid:
    """The collision hull of a brick in its pose (arguments as :func:`brick_box`)."""
    return _class_solid(brick_class).moved(quat_to_matrix(orientation_xyzw), np.asarray(position_m, dtype=float))


def first_overlap(placements: Sequence[Any], tolerance_m: float = OVERLAP_TOLERANCE_M) -> tuple[int, int, float] | None:
    """The first pair of bricks (in index order) whose solids overlap by more than ``tolerance_m``.

    Pairs whose bounding spheres are apart are skipped, and pairs whose boxes overlap less than the
    tolerance need no hull, so thousands of bricks are checked in a fraction of a second.

    Args:
        placements: objects with ``brick_class``, ``position_m`` and ``orientation_xyzw``.
        tolerance_m: the deepest overlap allowed, metres.

    Returns:
        ``(i, j, depth_m)`` with ``i < j``, or None when no two bricks overlap that deeply.
    """
    if len(placements) < 2:
        return None
    boxes = [brick_box(p.brick_class, p.position_m, p.orientation_xyzw) for p in placements]
    centres = np.array([b.centre_m for b in boxes])
    rotations = np.array([b.R_world_box for b in boxes])
    halves = np.array([b.half_extents_m for b in boxes])
    radii = np.linalg.norm(halves, axis=1)
    for i in range(len(boxes) - 1):
        gaps = np.linalg.norm(centres[i + 1 :] - centres[i], axis=1) - radii[i + 1 :] - radii[i]
        near = np.flatnonzero(gaps < tolerance_m) + i + 1
        if len(near) == 0:
            continue
        deep = near[box_penetration_depths_m(boxes[i], centres[near], rotations[near], halves[near]) > tolerance_m]
        a = placements[i]
        for j in deep.tolist():
            b = placements[j]
            depth = convex_penetration_depth_m(
                brick_solid(a.brick_class, a.position_m, a.orientation_xyzw),
                brick_solid(b.brick_class, b.position_m, b.orientation_xyzw),
            )
            if depth > tolerance_m:
                return (i, j, depth)
    return None


def capacity_reason(area_radius_m: float) -> str:
    """Why an area of this radius holds at most :func:`area_capacity` bricks, for messages."""
    return f"the most that fit side by side in an area of radius {area_radius_m:g} m"


def _label(p: Any) -> str:
    return f"{brick(p.brick_class).name} ({p.pose}, area {p.area})"


def physical_problem(placements: Sequence[Any], area_radius_m: float) -> tuple[str, str] | None:
    """What makes a world's bricks impossible: an area holding more than fit, or two that interpenetrate.

    Args:
        placements: the bricks (:class:`~legocli.formats.world.BrickPlacement`, already valid
            one by one).
        area_radius_m: the world's area radius, metres.

    Returns:
        ``(where, message)``: the JSON path of the offending brick(s) and what was expected; None
        for a world that could be real.
    """
    capacity = area_capacity(area_radius_m)
    counts: dict[int, int] = {}
    for p in placements:
        counts[p.area] = counts.get(p.area, 0) + 1
    for area, count in sorted(counts.items()):
        if count > capacity:
            return (
                "bricks",
                f"expected at most {capacity} bricks in area {area} ({capacity_reason(area_radius_m)}), got {count}",
            )
    overlap = first_overlap(placements)
    if overlap is None:
        return None
    i, j, depth_m = overlap
    a, b = placements[i], placements[j]
    twice = (a.brick_class, a.position_m, a.orientation_xyzw) == (b.brick_class, b.position_m, b.orientation_xyzw)
    return (
        f"bricks[{i}] and bricks[{j}]",
        f"expected bricks that do not interpenetrate (by at most {1000 * OVERLAP_TOLERANCE_M:g} mm), got "
        f"{_label(a)} and {_label(b)} overlapping by {1000 * depth_m:.1f} mm"
        + (" (the same brick twice)" if twice else ""),
    )
