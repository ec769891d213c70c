"""Top-view templates, their placement fit and ray-cast views (perception/templates, match, posefit, verify)."""

import dataclasses
import math

import numpy as np
import pytest

from legocli.catalog import BRICKS, brick
from legocli.geometry.transforms import rot_x, rot_y, rot_z
from legocli.perception.fitting.footprint import candidate_boxes
from legocli.perception.fitting.match import BrickSamples, Placement, surface_chi2
from legocli.perception.fitting.posefit import fit_placement
from legocli.perception.fitting.template_cache import all_templates
from legocli.perception.fitting.templates import CELL_M, pose_of_rotation, rest_rotation, template
from legocli.perception.fitting.verify import cast_heights

SPACING_M = 0.002


def _tilt_deg(R):
    return math.degrees(math.acos(np.clip(R[2, 2], -1.0, 1.0)))


def test_pose_labels_follow_the_brick_z_axis():
    assert pose_of_rotation(np.eye(3)) == "standing"
    assert pose_of_rotation(rot_z(1.0) @ rot_y(math.pi / 2)) == "lying"
    assert pose_of_rotation(rot_x(math.pi)) == "upside_down"
    # Upside down and tipped onto the slope (52 deg off vertical) is still upside down.
    assert pose_of_rotation(rot_x(math.radians(128.3))) == "upside_down"
    assert pose_of_rotation(rot_x(math.radians(100.0))) == "lying"


def test_upside_down_bricks_tip_only_where_the_studs_cannot_hold_them():
    for b in BRICKS:
        R = rest_rotation(b, "upside_down")
        if b.slope in ("chamfer", "fillet"):
            # Onto the hull face from the studs' rim to the lip (physics: 128.3 deg, 145.3 deg).
            expected = 145.2 if b.studs_y == 3 else 128.3
            assert _tilt_deg(R) == pytest.approx(expected, abs=0.5), b.name
        else:
            np.testing.assert_allclose(R, rot_x(math.pi), atol=1e-12)
        assert pose_of_rotation(R) == "upside_down"


def test_every_class_has_its_resting_orientations():
    templates = all_templates()
    # Standing, upside down and lying for all 11; lying on the other face too for the 3 one-sided slopes.
    assert len(templates) == 36
    for t in templates:
        assert t.size_long_m >= t.size_short_m
        assert t.heights.top_m.max() == pytest.approx(t.top_m, abs=5e-4)  # a tipped top is a corner
        flat = t.rest == "standing" or (t.rest == "upside_down" and t.brick.slope not in ("chamfer", "fillet"))
        assert t.rectangular == flat, (t.brick.name, t.rest)


@pytest.mark.parametrize(
    "index, rest, long_m, short_m, top_m",
    [
        (2, "standing", 0.063, 0.031, 0.057),
        (2, "lying_px", 0.063, 0.057, 0.031),  # the studs stick out of a long side
        (0, "lying_px", 0.057, 0.031, 0.031),  # a 1x1 lying: its height is the long side
        (9, "lying_px", 0.063, 0.057, 0.063),
        (7, "upside_down", 0.127, 0.031, 0.038),
    ],
)
def test_template_boxes_follow_the_catalogue(index, rest, long_m, short_m, top_m):
    t = template(index, rest)
    assert (t.size_long_m, t.size_short_m, t.top_m) == pytest.approx((long_m, short_m, top_m), abs=2e-4)
    # The template frame is centred on the silhouette box.
    cells = np.argwhere(t.heights.top_m > 0)
    uv = np.asarray(t.heights.origin_uv_m) + cells * CELL_M
    assert (uv.min(axis=0) + uv.max(axis=0)) / 2 == pytest.approx([0.0, 0.0], abs=CELL_M)


def test_a_lying_brick_touches_its_stud_side_only_at_the_studs():
    t = template(1, "lying_px")  # X1_Y2_Z1: 2 studs along the 63 mm side
    stud_side = [spans for spans in t.spans_m.values() if len(spans) == 2]
    assert len(stud_side) == 1
    (a, b), (c, d) = stud_side[0]
    assert b - a == pytest.approx(0.019, abs=0.0015) and d - c == pytest.approx(0.019, abs=0.0015)
    assert (a + b) / 2 == pytest.approx(-0.016, abs=0.001) and (c + d) / 2 == pytest.approx(0.016, abs=0.001)


def _samples_of(placement, missed_at_top=False):
    """Pixel-like samples of a placed template on a 2 mm grid: hits with heights, and the misses around."""
    n = 60
    i, j = np.meshgrid(np.arange(-n, n), np.arange(-n, n))
    grid = np.column_stack([i.ravel() + 0.37, j.ravel() + 0.61]) * SPACING_M + placement.centre_xy_m
    t = placement.template
    iu, iv, on = t.heights.cells(placement.to_local(grid))
    h = np.where(on, t.heights.top_m[iu, iv], 0.0)
    hit = h > 0.004
    near = np.zeros_like(hit)
    hit_xy = grid[hit]
    for k in np.nonzero(~hit)[0]:
        near[k] = np.min(np.hypot(*(hit_xy - grid[k]).T)) < 1.5 * SPACING_M
    missed = grid[near]
    return BrickSamples(
        xy_m=hit_xy,
        height_m=h[hit],
        missed_xy_m=missed,
        missed_at_top=np.full(missed.shape[0], missed_at_top),
        spacing_m=SPACING_M,
        floor_z_m=0.0,
        ray_origin_m=np.array([0.0, 0.0, 3.0]),
        ray_directions=np.zeros((0, 3)),
        ray_height_m=np.zeros(0),
    )


@pytest.mark.parametrize("index, rest", [(2, "lying_px"), (3, "lying_mx"), (6, "upside_down"), (4, "lying_px")])
def test_a_placement_fit_recovers_the_pose_of_a_sampled_template(index, rest):
    truth = Placement(template(index, rest), (0.31, -0.42), 0.9)
    # Upside down only the misses at the top's height count; the synthetic misses are valid at any.
    samples = _samples_of(truth, missed_at_top=rest == "upside_down")
    assert surface_chi2(truth, samples) == pytest.approx(0.0, abs=0.05)
    start = dataclasses.replace(truth, yaw_rad=truth.yaw_rad + math.radians(3.0))
    start = dataclasses.replace(start, centre_xy_m=start.to_world((0.0015, -0.001)))
    assert surface_chi2(start, samples) > surface_chi2(truth, samples)
    fitted = fit_placement(start, samples)
    assert math.degrees(abs(fitted.yaw_rad - truth.yaw_rad)) < 0.5
    assert math.dist(fitted.brick_centre_xy_m(), truth.brick_centre_xy_m()) < 0.001


def test_surface_misfit_sees_a_wrong_height():
    truth = Placement(template(2, "standing"), (0.0, 0.0), 0.2)
    samples = _samples_of(truth)
    lower = dataclasses.replace(samples, height_m=samples.height_m - 0.019)
    assert surface_chi2(truth, lower) > 50 * max(surface_chi2(truth, samples), 0.1)


def test_rays_cast_at_a_placed_brick_meet_its_studs_body_and_the_floor():
    b = brick(0)  # X1_Y1_Z2: one stud in the middle of a 31 mm square
    placement = Placement(template(0, "standing"), (0.2, 0.1), 0.3)
    origin = np.array([0.2, 0.1, 3.0])
    targets = np.array([[0.2, 0.1, 0.0], [0.2 + 0.013, 0.1, 0.0], [0.2, 0.1 + 0.05, 0.0]])
    samples = dataclasses.replace(_samples_of(placement), ray_origin_m=origin, ray_directions=(targets - origin) / 3.0)
    np.testing.assert_allclose(cast_heights(placement, samples), [b.height_m, b.body_height_m, 0.0], atol=1e-6)


def test_candidate_boxes_start_with_the_minimum_area_one():
    rng = np.random.default_rng(0)
    yaw = 0.4
    local = rng.uniform([-0.03, -0.015], [0.03, 0.015], size=(800, 2))
    c, s = math.cos(yaw), math.sin(yaw)
    xy = local @ np.array([[c, s], [-s, c]]) + [1.0, 2.0]
    boxes = candidate_boxes(xy, SPACING_M)
    first = boxes[0]
    assert abs(math.degrees((first.yaw_rad - yaw + math.pi / 2) % math.pi - math.pi / 2)) < 2.0
    assert first.centre_xy_m == pytest.approx((1.0, 2.0), abs=0.002)
    directions = [b.yaw_rad % (math.pi / 2) for b in boxes]
    assert len(set(np.round(directions, 3))) == len(boxes)
