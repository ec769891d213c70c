"""Known answers and properties of legocli.geometry.circles and legocli.geometry.polygons."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from legocli.geometry.circles import (
    closest_point_on_segment,
    distance,
    line_intersection,
    nearest_point_on_circle,
    point_segment_distance,
    polyline_length,
    segment_intersects_circle,
    tangent_intersection_point,
    tangent_points,
)
from legocli.geometry.polygons import (
    convex_hull,
    polygon_gap,
    polygon_inside_circle,
    polygons_overlap,
    rectangle,
)

coord = st.floats(-10.0, 10.0, allow_nan=False, allow_infinity=False)
radius = st.floats(0.0, 5.0, allow_nan=False, allow_infinity=False)
point = st.tuples(coord, coord)


def test_tangent_points_known_answer():
    # From (2, 0) to the unit circle: the tangent points are at +/- 60 degrees about the centre.
    t1, t2 = tangent_points((2.0, 0.0), (0.0, 0.0), 1.0)
    assert t1 == pytest.approx((0.5, math.sqrt(3) / 2))
    assert t2 == pytest.approx((0.5, -math.sqrt(3) / 2))


def test_tangent_points_of_an_offset_circle():
    # Circle (1, 1) radius 0.9, point 3 m above it: symmetric about the vertical through the centre.
    t1, t2 = tangent_points((1.0, 4.0), (1.0, 1.0), 0.9)
    assert t1[1] == pytest.approx(t2[1])
    assert t1[0] - 1.0 == pytest.approx(-(t2[0] - 1.0))
    beta = math.acos(0.9 / 3.0)
    assert t1 == pytest.approx((1.0 + 0.9 * math.cos(math.pi / 2 + beta), 1.0 + 0.9 * math.sin(math.pi / 2 + beta)))


def test_tangent_points_on_the_circle_are_the_point():
    t1, t2 = tangent_points((0.0, -0.9), (0.0, 0.0), 0.9)
    assert t1 == pytest.approx((0.0, -0.9))
    assert t2 == pytest.approx((0.0, -0.9))


@pytest.mark.parametrize("p", [(0.3, 0.4), (0.0, -0.1), (1e-13, 0.0)])
def test_tangent_points_inside_give_the_nearest_circle_point_not_nan(p):
    # The original took acos(r / d) with r / d > 1 here.
    t1, t2 = tangent_points(p, (0.0, 0.0), 0.9)
    assert all(math.isfinite(v) for v in (*t1, *t2))
    assert t1 == t2
    assert distance(t1, (0.0, 0.0)) == pytest.approx(0.9)
    assert t1 == pytest.approx(nearest_point_on_circle(p, (0.0, 0.0), 0.9))


def test_tangent_points_at_the_centre():
    assert tangent_points((2.0, 3.0), (2.0, 3.0), 0.5) == ((2.5, 3.0), (2.5, 3.0))


def test_point_segment_distance_is_to_the_segment_not_the_line():
    # Driving straight away from an area: the line passes through the centre, the segment does not.
    assert point_segment_distance((0.0, 0.0), (0.0, -0.9), (0.0, -3.0)) == pytest.approx(0.9)
    assert point_segment_distance((0.0, 0.0), (-1.0, 0.5), (1.0, 0.5)) == pytest.approx(0.5)
    assert point_segment_distance((3.0, 4.0), (1.0, 1.0), (1.0, 1.0)) == pytest.approx(math.hypot(2, 3))
    assert closest_point_on_segment((5.0, 1.0), (0.0, 0.0), (2.0, 0.0)) == (2.0, 0.0)


def test_segment_intersects_circle_touching_is_clear():
    assert not segment_intersects_circle((-1.0, 1.0), (1.0, 1.0), (0.0, 0.0), 1.0)
    assert segment_intersects_circle((-1.0, 0.99), (1.0, 0.99), (0.0, 0.0), 1.0)
    assert not segment_intersects_circle((0.0, 1.5), (0.0, 5.0), (0.0, 0.0), 1.0)


def test_line_intersection():
    assert line_intersection((0, 0), (1, 0), (1, -1), (0, 1)) == pytest.approx((1.0, 0.0))
    assert line_intersection((0, 0), (1, 1), (0, 1), (2, 2)) is None


def test_tangent_intersection_point_known_answer():
    # From (-2, 0) the tangent to the unit circle rises at 30 degrees; by symmetry the apex is on x = 0.
    s = tangent_intersection_point((-2.0, 0.0), (2.0, 0.0), (0.0, 0.0), 1.0, side=1)
    assert s == pytest.approx((0.0, 2.0 / math.sqrt(3)))
    s = tangent_intersection_point((-2.0, 0.0), (2.0, 0.0), (0.0, 0.0), 1.0, side=-1)
    assert s == pytest.approx((0.0, -2.0 / math.sqrt(3)))
    assert tangent_intersection_point((0.5, 0.0), (2.0, 0.0), (0.0, 0.0), 1.0, side=1) is None
    with pytest.raises(ValueError):
        tangent_intersection_point((-2.0, 0.0), (2.0, 0.0), (0.0, 0.0), 1.0, side=0)


def test_polyline_length():
    assert polyline_length([(0, 0), (3, 4), (3, 0)]) == pytest.approx(9.0)
    assert polyline_length([(1, 1)]) == 0.0


@settings(max_examples=300, deadline=None)
@given(point, point, radius)
def test_tangent_points_are_on_the_circle_and_tangent(p, c, r):
    t1, t2 = tangent_points(p, c, r)
    for t in (t1, t2):
        assert all(math.isfinite(v) for v in t)
        assert distance(t, c) == pytest.approx(r, abs=1e-9)
        if distance(p, c) > r + 1e-6:
            # The radius to a tangent point is perpendicular to the tangent line.
            dot = (t[0] - c[0]) * (t[0] - p[0]) + (t[1] - c[1]) * (t[1] - p[1])
            assert dot == pytest.approx(0.0, abs=1e-7 * max(1.0, distance(p, c) ** 2))


@settings(max_examples=300, deadline=None)
@given(point, point, point)
def test_point_segment_distance_is_the_minimum_over_the_segment(p, a, b):
    d = point_segment_distance(p, a, b)
    assert d <= min(distance(p, a), distance(p, b)) + 1e-12
    samples = [(a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])) for t in np.linspace(0.0, 1.0, 201)]
    sampled = min(distance(p, s) for s in samples)
    assert d <= sampled + 1e-9
    assert d >= sampled - distance(a, b) / 200.0 - 1e-9


@settings(max_examples=200, deadline=None)
@given(point, point, point, st.floats(0.1, 3.0), st.sampled_from([1, -1]))
def test_tangent_apex_path_goes_round_the_circle(a, b, c, r, side):
    s = tangent_intersection_point(a, b, c, r, side)
    if s is None:
        return
    assert point_segment_distance(c, a, s) >= r - 1e-6
    assert point_segment_distance(c, s, b) >= r - 1e-6
    cross = (b[0] - a[0]) * (s[1] - a[1]) - (b[1] - a[1]) * (s[0] - a[0])
    assert side * cross >= -1e-9


def test_rectangle_and_hull():
    r = rectangle((1.0, 2.0), 0.2, 0.1, math.pi / 2)
    assert r.min(axis=0) == pytest.approx((0.95, 1.9))
    assert r.max(axis=0) == pytest.approx((1.05, 2.1))
    hull = convex_hull(np.vstack([r, [[1.0, 2.0]]]))
    assert len(hull) == 4


def test_polygon_gap_known_answers():
    a = rectangle((0.0, 0.0), 0.1, 0.1, 0.0)
    assert polygon_gap(a, rectangle((0.2, 0.0), 0.1, 0.1, 0.0)) == pytest.approx(0.1)
    assert polygon_gap(a, rectangle((0.2, 0.2), 0.1, 0.1, 0.0)) == pytest.approx(math.hypot(0.1, 0.1))
    assert polygon_gap(a, rectangle((0.05, 0.0), 0.1, 0.1, 0.3)) == 0.0
    # A diamond whose corner points at the square's side: the gap is corner to side.
    diamond = rectangle((0.05 + 0.02 + 0.05 * math.sqrt(2), 0.0), 0.1, 0.1, math.pi / 4)
    assert polygon_gap(a, diamond) == pytest.approx(0.02)
    assert polygons_overlap(a, a)


@settings(max_examples=200, deadline=None)
@given(point, point, st.floats(-math.pi, math.pi), st.floats(-math.pi, math.pi))
def test_polygon_gap_is_symmetric_and_below_centre_distance(c1, c2, y1, y2):
    a = rectangle(c1, 0.4, 0.1, y1)
    b = rectangle(c2, 0.2, 0.3, y2)
    g = polygon_gap(a, b)
    assert g == pytest.approx(polygon_gap(b, a), abs=1e-12)
    assert g <= distance(c1, c2) + 1e-12
    assert (g == 0.0) == polygons_overlap(a, b)


def test_polygon_inside_circle():
    assert polygon_inside_circle(rectangle((0.0, 0.0), 0.2, 0.2, 0.0), (0.0, 0.0), math.hypot(0.1, 0.1) + 1e-12)
    assert not polygon_inside_circle(rectangle((0.05, 0.0), 0.2, 0.2, 0.0), (0.0, 0.0), 0.15)
