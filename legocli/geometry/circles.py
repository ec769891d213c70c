"""Planar circles and segments: tangent points, true point-to-segment distance, clearance tests.

All points are ``(x, y)`` in one planar frame (the world frame in legocli), metres; the functions
take anything indexable and return plain tuples of floats. They never return NaN for finite input:
the degenerate cases (a point inside or on a circle, a segment of zero length, a point at a
circle's centre) each have a documented value.

The tangent construction is the classical one (e.g. Weisstein, "Tangent Line", MathWorld): from a
point ``P`` at distance ``d > r`` from the centre ``C``, the two tangent points lie on the circle at
angles ``phi +/- acos(r / d)`` about ``C``, where ``phi`` is the direction from ``C`` to ``P``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

Point = tuple[float, float]
"""A planar point ``(x, y)``, metres."""

_EPS_M = 1e-12


def _xy(p: Sequence[float]) -> Point:
    return (float(p[0]), float(p[1]))


def distance(a_xy: Sequence[float], b_xy: Sequence[float]) -> float:
    """Euclidean distance between two points, metres."""
    return math.hypot(float(b_xy[0]) - float(a_xy[0]), float(b_xy[1]) - float(a_xy[1]))


def polyline_length(points_xy: Sequence[Sequence[float]]) -> float:
    """Sum of the lengths of the straight pieces joining consecutive points, metres (0 for < 2 points)."""
    return sum(distance(a, b) for a, b in zip(points_xy, points_xy[1:], strict=False))


def point_on_circle(centre_xy: Sequence[float], radius_m: float, angle_rad: float) -> Point:
    """The point of a circle at polar angle ``angle_rad`` (from +x, counter-clockwise) about its centre."""
    cx, cy = _xy(centre_xy)
    return (cx + radius_m * math.cos(angle_rad), cy + radius_m * math.sin(angle_rad))


def nearest_point_on_circle(point_xy: Sequence[float], centre_xy: Sequence[float], radius_m: float) -> Point:
    """The point of a circle nearest to ``point_xy`` (radial projection).

    At the centre itself every point of the circle is nearest; the one on the +x side is returned.
    """
    px, py = _xy(point_xy)
    cx, cy = _xy(centre_xy)
    d = math.hypot(px - cx, py - cy)
    angle = math.atan2(py - cy, px - cx) if d > _EPS_M else 0.0
    return point_on_circle(centre_xy, radius_m, angle)


def tangent_points(point_xy: Sequence[float], centre_xy: Sequence[float], radius_m: float) -> tuple[Point, Point]:
    """The two points where the lines through ``point_xy`` touch a circle.

    Args:
        point_xy: the external point ``P``, metres.
        centre_xy: the circle's centre ``C``, metres.
        radius_m: the circle's radius ``r`` (>= 0), metres.

    Returns:
        ``(T1, T2)``: ``T1`` at polar angle ``phi + acos(r/d)`` about ``C`` (counter-clockwise of
        the direction ``C -> P``), ``T2`` at ``phi - acos(r/d)``. For ``P`` on the circle both are
        ``P``. For ``P`` strictly inside there is no tangent line; both are the point of the circle
        nearest to ``P`` (the limit of the tangent points as ``P`` approaches the circle from
        outside, so the value is continuous), and for ``P`` at the centre, the circle's +x point.
        The original took ``acos`` of ``r/d > 1`` here and drove to NaN.
    """
    px, py = _xy(point_xy)
    cx, cy = _xy(centre_xy)
    d = math.hypot(px - cx, py - cy)
    if d <= radius_m:
        p = nearest_point_on_circle(point_xy, centre_xy, radius_m)
        return (p, p)
    phi = math.atan2(py - cy, px - cx)
    beta = math.acos(radius_m / d)
    return (point_on_circle(centre_xy, radius_m, phi + beta), point_on_circle(centre_xy, radius_m, phi - beta))


def closest_point_on_segment(point_xy: Sequence[float], a_xy: Sequence[float], b_xy: Sequence[float]) -> Point:
    """The point of segment ``a``-``b`` nearest to ``point_xy`` (``a`` when the segment has zero length)."""
    px, py = _xy(point_xy)
    ax, ay = _xy(a_xy)
    bx, by = _xy(b_xy)
    ux, uy = bx - ax, by - ay
    length_sq = ux * ux + uy * uy
    if length_sq <= _EPS_M * _EPS_M:
        return (ax, ay)
    # Clamping the projection parameter to [0, 1] is what makes this the distance to the segment,
    # not to the infinite line (the line test is the original's false positive when driving away).
    t = min(1.0, max(0.0, ((px - ax) * ux + (py - ay) * uy) / length_sq))
    return (ax + t * ux, ay + t * uy)


def point_segment_distance(point_xy: Sequence[float], a_xy: Sequence[float], b_xy: Sequence[float]) -> float:
    """True distance from a point to the segment ``a``-``b`` (not to its line), metres."""
    return distance(point_xy, closest_point_on_segment(point_xy, a_xy, b_xy))


def segment_intersects_circle(
    a_xy: Sequence[float], b_xy: Sequence[float], centre_xy: Sequence[float], radius_m: float
) -> bool:
    """True when the segment ``a``-``b`` enters the open disc of the circle.

    A segment that only touches the circle (distance exactly ``radius_m``) does not intersect it,
    so a path along a tangent counts as clear.
    """
    return point_segment_distance(centre_xy, a_xy, b_xy) < radius_m


def line_intersection(
    p_xy: Sequence[float], u_xy: Sequence[float], q_xy: Sequence[float], v_xy: Sequence[float]
) -> Point | None:
    """Intersection of the lines ``p + s u`` and ``q + t v``, or None when they are (nearly) parallel."""
    px, py = _xy(p_xy)
    ux, uy = _xy(u_xy)
    qx, qy = _xy(q_xy)
    vx, vy = _xy(v_xy)
    cross = ux * vy - uy * vx
    scale = math.hypot(ux, uy) * math.hypot(vx, vy)
    if scale <= _EPS_M or abs(cross) <= 1e-9 * scale:
        return None
    s = ((qx - px) * vy - (qy - py) * vx) / cross
    return (px + s * ux, py + s * uy)


def tangent_intersection_point(
    a_xy: Sequence[float], b_xy: Sequence[float], centre_xy: Sequence[float], radius_m: float, side: int
) -> Point | None:
    """Apex of the shortest one-corner path from ``a`` to ``b`` around a circle on one side.

    The lines from ``a`` and from ``b`` tangent to the circle on the same side of the line
    ``a -> b`` meet at a point ``S``; the path ``a -> S -> b`` touches the circle and goes round it.

    Args:
        a_xy: start, outside the circle, metres.
        b_xy: end, outside the circle, metres.
        centre_xy: circle centre, metres.
        radius_m: circle radius, metres.
        side: +1 for ``S`` on the left of the directed line ``a -> b`` (the path keeps the circle
            on its right), -1 for ``S`` on the right.

    Returns:
        ``S``, or None when ``a`` or ``b`` is inside the circle, or the two tangent lines do not
        meet ahead of both points (the circle too wide for one corner).
    """
    if side not in (1, -1):
        raise ValueError(f"side must be +1 or -1, got {side}")
    ax, ay = _xy(a_xy)
    bx, by = _xy(b_xy)
    if distance(a_xy, centre_xy) <= radius_m or distance(b_xy, centre_xy) <= radius_m:
        return None
    # Left of a->b is where the cross product (b - a) x (p - a) is positive.
    dx, dy = bx - ax, by - ay

    def on_side(p: Point) -> bool:
        return side * (dx * (p[1] - ay) - dy * (p[0] - ax)) >= 0.0

    ta = tangent_points(a_xy, centre_xy, radius_m)
    tb = tangent_points(b_xy, centre_xy, radius_m)
    # Each tangent point lies on the side its tangent line passes; pick the one on the wanted side.
    ta_side = max(ta, key=lambda p: side * (dx * (p[1] - ay) - dy * (p[0] - ax)))
    tb_side = max(tb, key=lambda p: side * (dx * (p[1] - ay) - dy * (p[0] - ax)))
    if not (on_side(ta_side) and on_side(tb_side)):
        return None
    s = line_intersection(a_xy, (ta_side[0] - ax, ta_side[1] - ay), b_xy, (tb_side[0] - bx, tb_side[1] - by))
    if s is None:
        return None
    # S must lie ahead of a along its tangent and ahead of b along its own, else the lines met behind.
    ahead_a = (s[0] - ax) * (ta_side[0] - ax) + (s[1] - ay) * (ta_side[1] - ay) > 0.0
    ahead_b = (s[0] - bx) * (tb_side[0] - bx) + (s[1] - by) * (tb_side[1] - by) > 0.0
    return s if ahead_a and ahead_b else None
