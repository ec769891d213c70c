"""Random bricks of assignment 3 (legocli.mission.sampling): counts, poses, footprints, determinism."""

from __future__ import annotations

import itertools
import math
from collections import Counter

import numpy as np
import pytest

from legocli.catalog import BRIGHT_COLOURS, brick
from legocli.config import MAPS_DIR
from legocli.formats.mapfile import format_map, load_map
from legocli.formats.world import POSES, WorldSpec, parse_world, world_to_json
from legocli.geometry.polygons import polygon_gap, polygon_inside_circle
from legocli.geometry.transforms import matrix_to_quat, quat_to_matrix
from legocli.mission.sampling import (
    CLEARANCE_M,
    MIN_GAP_M,
    STANDING_ONLY_CLASSES,
    footprint_polygon,
    placement_footprint,
    pose_rotation,
    sample_assignment3,
)

MAP = load_map(MAPS_DIR / "assignment3.txt")
RADIUS_M = 0.15


def _lowest_z(p) -> float:
    b = brick(p.brick_class)
    corners = np.array(
        [[sx * b.size_x_m / 2, sy * b.size_y_m / 2, z] for sx in (-1, 1) for sy in (-1, 1) for z in (0.0, b.height_m)]
    )
    return float((corners @ quat_to_matrix(p.orientation_xyzw).T)[:, 2].min() + p.position_m[2])


@pytest.fixture(scope="module")
def many_worlds():
    return [sample_assignment3(MAP, RADIUS_M, np.random.default_rng(seed)) for seed in range(300)]


def test_counts_classes_colours_and_poses(many_worlds):
    per_area = Counter()
    poses = Counter()
    for bricks in many_worlds:
        counts = Counter(b.area for b in bricks)
        assert all(0 <= counts[a] <= 3 for a in range(1, 5))
        per_area.update(counts[a] for a in range(1, 5))
        for b in bricks:
            assert 0 <= b.brick_class <= 10
            assert b.pose in POSES
            assert b.colour_rgba in BRIGHT_COLOURS
            if b.brick_class in STANDING_ONLY_CLASSES:
                assert b.pose == "standing"
            poses[b.pose] += 1
    assert set(per_area) == {0, 1, 2, 3}  # every count occurs
    assert all(poses[p] > 100 for p in POSES)


def test_footprints_inside_the_area_and_apart(many_worlds):
    for bricks in many_worlds:
        polys = [placement_footprint(b) for b in bricks]
        for b, poly in zip(bricks, polys, strict=True):
            assert polygon_inside_circle(poly, MAP.areas_xy[b.area - 1], RADIUS_M + 1e-9)
        for (b1, p1), (b2, p2) in itertools.combinations(zip(bricks, polys, strict=True), 2):
            if b1.area == b2.area:
                assert polygon_gap(p1, p2) >= MIN_GAP_M - 1e-9


def test_lowest_point_is_3_mm_above_the_ground(many_worlds):
    for bricks in many_worlds[:50]:
        for b in bricks:
            assert _lowest_z(b) == pytest.approx(CLEARANCE_M, abs=1e-9)
            assert math.isclose(sum(q * q for q in b.orientation_xyzw), 1.0, abs_tol=1e-9)


def test_pose_axes(many_worlds):
    for bricks in many_worlds[:50]:
        for b in bricks:
            R = quat_to_matrix(b.orientation_xyzw)
            x_axis, y_axis, z_axis = R[:, 0], R[:, 1], R[:, 2]
            assert abs(y_axis[2]) == pytest.approx(0.0, abs=1e-9)  # the long axis stays horizontal
            if b.pose == "standing":
                assert z_axis[2] == pytest.approx(1.0)
            elif b.pose == "upside_down":
                assert z_axis[2] == pytest.approx(-1.0)
            else:  # lying on a long side face: the short axis x points straight up or down
                assert abs(x_axis[2]) == pytest.approx(1.0)
                assert z_axis[2] == pytest.approx(0.0, abs=1e-9)


def test_lying_footprint_is_height_by_length():
    b = brick(8)
    for sign in (1, -1):
        R = pose_rotation("lying", sign)
        poly = footprint_polygon(8, (0.0, 0.0, 0.0), tuple(matrix_to_quat(R)))
        span = poly.max(axis=0) - poly.min(axis=0)
        assert span == pytest.approx((b.height_m, b.size_y_m))
    with pytest.raises(ValueError):
        pose_rotation("floating")


def test_same_generator_state_same_bricks():
    a = sample_assignment3(MAP, RADIUS_M, np.random.default_rng(7))
    b = sample_assignment3(MAP, RADIUS_M, np.random.default_rng(7))
    c = sample_assignment3(MAP, RADIUS_M, np.random.default_rng(8))
    assert a == b
    assert a != c


def test_sampled_world_is_a_valid_world_file():
    bricks = sample_assignment3(MAP, RADIUS_M, np.random.default_rng(3))
    text = format_map(MAP)
    world = WorldSpec(3, 3, "maps/assignment3.txt", text, RADIUS_M, False, tuple(bricks))
    again = parse_world(world_to_json(world))
    assert len(again.bricks) == len(bricks)
    assert [b.pose for b in again.bricks] == [b.pose for b in bricks]


def test_an_area_too_small_raises():
    # Seed 0 puts at least one brick in some area; none fits in a 2 cm radius.
    assert sample_assignment3(MAP, RADIUS_M, np.random.default_rng(0))
    with pytest.raises(ValueError, match="cannot fit"):
        sample_assignment3(MAP, 0.02, np.random.default_rng(0))
