"""Worlds that could be real: solids that do not interpenetrate, areas not overfull, numbers in range."""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from legocli.catalog import NUM_CLASSES, brick
from legocli.config import MAPS_DIR, Config
from legocli.errors import MapFormatError, WorldFormatError
from legocli.formats.mapfile import COORDINATE_LIMIT_M, parse_map
from legocli.formats.world import BrickPlacement, WorldSpec, check_world, world_from_dict, world_to_json
from legocli.formats.world_checks import (
    OVERLAP_TOLERANCE_M,
    area_capacity,
    brick_box,
    brick_solid,
    first_overlap,
    max_reach_m,
    min_footprint_m2,
)
from legocli.geometry.solids import (
    Box,
    box_penetration_depth_m,
    convex_penetration_depth_m,
    solid_from_triangles,
)
from legocli.geometry.transforms import matrix_to_quat, quat_to_matrix, rot_x, rot_y, rot_z
from legocli.mission.sampling import pose_rotation, sample_assignment3
from legocli.mission.seeds import WORLD_STREAM, child_rng
from legocli.mission.worldgen import settle
from legocli.planning.graph import distance_weight

MAP_TEXT = (MAPS_DIR / "assignment3.txt").read_text(encoding="utf-8")
MAP = parse_map(MAP_TEXT)
CX, CY = MAP.areas_xy[0]
UP = (0.0, 0.0, 0.0, 1.0)
RED = (0.9, 0.1, 0.1, 1.0)


def _world(bricks) -> WorldSpec:
    return WorldSpec(3, None, "maps/assignment3.txt", MAP_TEXT, 0.15, True, tuple(bricks))


def _standing(cls: int, dx: float = 0.0, dy: float = 0.0, yaw: float = 0.0, area: int = 1) -> BrickPlacement:
    cx, cy = MAP.areas_xy[area - 1]
    q = tuple(float(v) for v in matrix_to_quat(rot_z(yaw)))
    return BrickPlacement(cls, area, (cx + dx, cy + dy, 0.0), q, "standing", RED)


def _refusal(bricks) -> str:
    with pytest.raises(WorldFormatError) as info:
        world_to_json(_world(bricks), "w.json")
    assert info.value.path == "w.json" and info.value.line is None
    return info.value.message


# --- geometry ------------------------------------------------------------------------------


def _box(centre, R=None, half=(0.5, 0.5, 0.5)) -> Box:
    R = np.eye(3) if R is None else R
    return Box(np.asarray(centre, dtype=float), np.asarray(R, dtype=float), np.asarray(half, dtype=float))


def test_box_depth_known_answers():
    assert box_penetration_depth_m(_box((0, 0, 0)), _box((0.3, 0, 0))) == pytest.approx(0.7)
    assert box_penetration_depth_m(_box((0, 0, 0)), _box((1.0, 0, 0))) == pytest.approx(0.0)
    assert box_penetration_depth_m(_box((0, 0, 0)), _box((1.5, 0.2, 0))) == pytest.approx(-0.5)
    # A unit cube turned 45 degrees about z reaches sqrt(2)/2 along x.
    turned = _box((1.2, 0, 0), rot_z(math.pi / 4))
    assert box_penetration_depth_m(_box((0, 0, 0)), turned) == pytest.approx(0.5 + math.sqrt(0.5) - 1.2)
    # Edge against edge: the cube turned about z and about x meets the other along a cross-product axis.
    tilted = _box((0, 0, 0), rot_x(math.pi / 4) @ rot_z(math.pi / 4))
    assert box_penetration_depth_m(_box((0, 0, 0)), tilted) > 0.9


def _box_solid(box: Box):
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    triangles = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    v = (corners * box.half_extents_m) @ box.R_world_box.T + box.centre_m
    return solid_from_triangles(v, np.array(triangles))


UNIT_QUATS = st.tuples(*[st.floats(-1, 1)] * 4).filter(lambda q: sum(v * v for v in q) > 0.1)


@settings(max_examples=200, deadline=None, derandomize=True, database=None)
@given(
    st.tuples(*[st.floats(-0.2, 0.2)] * 3),
    UNIT_QUATS,
    UNIT_QUATS,
    st.tuples(*[st.floats(0.01, 0.1)] * 3),
    st.tuples(*[st.floats(0.01, 0.1)] * 3),
)
def test_hull_depth_of_boxes_is_the_box_depth(offset, qa, qb, half_a, half_b):
    a = _box((0, 0, 0), quat_to_matrix(np.asarray(qa) / np.linalg.norm(qa)), half_a)
    b = _box(offset, quat_to_matrix(np.asarray(qb) / np.linalg.norm(qb)), half_b)
    expected = box_penetration_depth_m(a, b)
    got = convex_penetration_depth_m(_box_solid(a), _box_solid(b))
    if expected > 0 or got > 0:  # when apart, both are only lower bounds of the distance
        assert got == pytest.approx(expected, abs=1e-9)


def test_hull_lies_inside_the_box_of_every_class():
    for cls in range(NUM_CLASSES):
        q = tuple(float(v) for v in matrix_to_quat(rot_y(0.3) @ rot_x(-0.7)))
        solid = brick_solid(cls, (0.1, -0.2, 0.05), q)
        box = brick_box(cls, (0.1, -0.2, 0.05), q)
        local = (solid.vertices_m - box.centre_m) @ box.R_world_box
        assert np.all(np.abs(local) <= box.half_extents_m + 1e-9)


def test_distance_weight_refuses_overflow():
    assert distance_weight((0, 0), (3, 4)) == 500
    with pytest.raises(ValueError):
        distance_weight((-1e308, -1e308), (1e308, 1e308))
    corner = COORDINATE_LIMIT_M
    assert distance_weight((-corner, -corner), (corner, corner)) == round(100 * 2 * corner * math.sqrt(2))


# --- capacity ------------------------------------------------------------------------------


def test_capacity_from_the_catalogue():
    assert min_footprint_m2() == pytest.approx(0.031 * 0.031)
    assert max_reach_m() == pytest.approx(math.sqrt(0.0155**2 + 0.0635**2 + 0.057**2))
    assert area_capacity(0.15) == 370
    assert area_capacity(0.05) < area_capacity(0.15) < area_capacity(0.5)


def test_a_full_grid_of_the_smallest_bricks_fits_the_capacity():
    """Standing 1x1 bricks edge to edge on a 31 mm grid, every origin within the loader's reach:
    a real packing, so it must not exceed the bound."""
    side = brick(0).size_x_m
    reach = 0.15 + 0.1
    n = int(reach // side)
    cells = [(i * side, j * side) for i in range(-n, n + 1) for j in range(-n, n + 1)]
    inside = [(x, y) for x, y in cells if math.hypot(x, y) <= reach]
    assert len(inside) <= area_capacity(0.15)
    bricks = [BrickPlacement(0, 1, (CX + x, CY + y, 0.0), UP, "standing", RED) for x, y in inside]
    t0 = time.perf_counter()
    check_world(_world(bricks))  # touching footprints: no overlap
    assert time.perf_counter() - t0 < 10.0


# --- the loader ----------------------------------------------------------------------------


def test_four_hundred_copies_of_one_brick_refused_at_once():
    t0 = time.perf_counter()
    message = _refusal([_standing(9)] * 400)
    assert time.perf_counter() - t0 < 5.0
    assert message == (
        "bricks: expected at most 370 bricks in area 1 (the most that fit side by side in an area of "
        "radius 0.15 m), got 400"
    )


def test_too_many_bricks_in_all_refused_before_reading_them():
    t0 = time.perf_counter()
    data = {**_dict([_standing(9)]), "bricks": [{"not": "read"}] * 2_000_000}
    with pytest.raises(WorldFormatError, match=r"bricks: expected at most 1480 bricks \(370 per area"):
        world_from_dict(data, "w.json")
    assert time.perf_counter() - t0 < 1.0


def _dict(bricks) -> dict:
    import json

    return json.loads(world_to_json(_world(bricks)))


def test_most_of_a_footprint_overlapping_refused():
    message = _refusal([_standing(9), _standing(9, dx=0.01)])
    assert message == (
        "bricks[0] and bricks[1]: expected bricks that do not interpenetrate (by at most 3 mm), got "
        "X2_Y2_Z2 (standing, area 1) and X2_Y2_Z2 (standing, area 1) overlapping by 53.0 mm"
    )


def test_duplicate_brick_refused_as_the_same_brick_twice():
    message = _refusal([_standing(3), _standing(5, dx=0.08), _standing(3)])
    assert message.startswith("bricks[0] and bricks[2]:")
    assert message.endswith("(the same brick twice)")


def test_rotated_footprints_and_lying_boxes():
    # Two 1x4 bricks crossing at right angles at their middles.
    assert "bricks[0] and bricks[1]" in _refusal([_standing(8), _standing(8, yaw=math.pi / 2)])
    # Side by side with a 2 mm gap, turned: fine.
    gap = brick(8).size_x_m + 0.002
    c, s = math.cos(0.4), math.sin(0.4)
    check_world(_world([_standing(8, yaw=0.4), _standing(8, dx=gap * c, dy=gap * s, yaw=0.4)]))
    # A lying brick's box reaches its height sideways from its origin.
    R = pose_rotation("lying", 1)
    q = tuple(float(v) for v in matrix_to_quat(R))
    lying = BrickPlacement(8, 1, (CX, CY, brick(8).size_x_m / 2), q, "lying", RED)
    x_far_side = brick(8).height_m  # rot_y(+90) takes the brick's z to world +x
    assert "overlapping" in _refusal([lying, _standing(0, dx=x_far_side - 0.005)])
    check_world(_world([lying, _standing(0, dx=x_far_side + brick(0).size_x_m / 2 + 0.001)]))
    # One brick resting on top of another does not interpenetrate it.
    on_top = BrickPlacement(9, 1, (CX, CY, brick(9).height_m), UP, "standing", RED)
    check_world(_world([_standing(9), on_top]))


def test_touching_within_the_tolerance_is_allowed():
    width = brick(9).size_x_m
    check_world(_world([_standing(9), _standing(9, dx=width - OVERLAP_TOLERANCE_M * 0.9)]))
    assert "overlapping by" in _refusal([_standing(9), _standing(9, dx=width - OVERLAP_TOLERANCE_M * 1.1)])


def test_bricks_of_two_areas_are_checked_against_each_other():
    # The corridor-like case of two areas' bricks meeting (here: a brick of area 2 placed in area 1's slack).
    spec = _world([_standing(9), dataclasses.replace(_standing(9, dx=0.02), area=1)])
    assert first_overlap(spec.bricks) is not None


@pytest.mark.parametrize(
    ("line", "text", "fragment"),
    [
        (1, "1e308 1e308", "for the start, got '1e308'"),
        (1, "1000.0001 0", "for the start, got '1000.0001'"),
        (3, "0 -1e5", "for area 2, got '-1e5'"),
        (16, "3 1e300", "for the basket of class 10"),
    ],
)
def test_map_coordinates_out_of_range(line, text, fragment):
    lines = MAP_TEXT.splitlines()
    lines[line - 1] = text
    with pytest.raises(MapFormatError) as info:
        parse_map("\n".join(lines) + "\n", "m.txt")
    assert info.value.line == line
    assert "expected coordinates within 1000 m of the origin (|x|, |y| <= 1000)" in info.value.message
    assert fragment in info.value.message


def test_map_at_the_limits_is_fine():
    lines = MAP_TEXT.splitlines()
    lines[0] = "-1000 1000"
    spec = parse_map("\n".join(lines) + "\n", "m.txt")
    assert max(spec.edge_weights) > 100_000


@pytest.mark.parametrize("value", [1e308, -1000.5, 2e3])
def test_world_coordinates_out_of_range(value):
    data = _dict([_standing(9)])
    data["bricks"][0]["position"][2] = value
    with pytest.raises(WorldFormatError, match=r"bricks\[0\]\.position\[2\]: expected a coordinate within 1000 m"):
        world_from_dict(data, "w.json")


@pytest.mark.parametrize("radius", [0.5000001, 1e300, 7.0])
def test_area_radius_out_of_range(radius):
    data = {**_dict([]), "area_radius_m": radius}
    with pytest.raises(WorldFormatError, match="area_radius_m: expected a radius above 0 and at most 0.5 m"):
        world_from_dict(data, "w.json")


# --- generated worlds pass -----------------------------------------------------------------


def test_sampled_worlds_pass_over_many_seeds():
    for seed in range(400):
        bricks = sample_assignment3(MAP, 0.15, child_rng(seed, WORLD_STREAM))
        check_world(_world(bricks), f"seed {seed}")


@pytest.mark.parametrize("seed", [961, 1236, 2391, 3442, 4848, 6326, 0, 1])
def test_settled_worlds_pass(seed):
    """The deepest contacts among 8000 settled worlds (bricks tipped against each other): seed 3442,
    2.2 mm between the hulls; 961, 1236 and 4848 about 1.8-1.9 mm; 2391 and 6326, whose boxes overlap
    by 6.7 and 4.3 mm (a brick leaning into a fillet's cove), so that only the hulls tell them apart."""
    bricks = settle(sample_assignment3(MAP, 0.15, child_rng(seed, WORLD_STREAM)), Config())
    check_world(_world(bricks), f"seed {seed}")
    boxes = [brick_box(b.brick_class, b.position_m, b.orientation_xyzw) for b in bricks]
    deepest_box = max(
        (box_penetration_depth_m(boxes[i], boxes[j]) for i in range(len(boxes)) for j in range(i)), default=-1.0
    )
    if seed in (2391, 6326):
        assert deepest_box > OVERLAP_TOLERANCE_M
