"""Node-to-node driving plan of assignment 3 (report section 2.0.3, "Following the trajectory").

The robot never drives to a node itself: around each node of the path there is a stop circle
(radius ``stop_distance_m``, 0.9 m: the upper camera then looks at the node's centre). From where
it is, the robot drives straight to one of the two tangent points ``P1``, ``P2`` of that circle, so
the straight segment only touches the circle. At an intermediate node it takes the tangent point
nearer to the node after it; at the last node both tangent points are equally far from the robot
(tangent lengths from one point are equal), so "the closest" of the report cannot separate them
and the one that needs the smaller first turn from the robot's heading is taken. At a node where
the robot must stop (the destination, an area to explore on the way) it turns to face the centre.

Dangerous situation (report): a straight segment passes so close to an area that may still hold
bricks that the base would sweep them. The test here is the true distance from the area centre to
the *segment* (the original used the infinite line, so it also fired when driving straight away
from an area): dangerous when it is below ``area radius + half the base width + margin``. The
report checks only the first area of the path, having observed that the tangent choice keeps the
later segments clear. The tangent segments are offset from the map's edges by up to the stop
radius, so on maps other than the report's they can pass over other areas; the default scope
(``"all"``) therefore checks every segment against every area that may hold bricks, and also
requires every corner where the base turns on the spot to keep ``area radius + half the base
diagonal + margin`` from those areas. ``danger_scope="first_area"`` reproduces the report.

Safe intermediate position: when a segment is dangerous, a corner ``S`` is inserted. Candidates
are the apexes of the shortest one-corner detours on both sides of each blocking area (the meeting
points of the tangent lines, :func:`~legocli.geometry.circles.tangent_intersection_point`) and a
ring of points around it; the shortest candidate whose two segments and whose corner are clear is
taken (the original's two safe points were always equidistant, so choosing the nearer decided
nothing, and neither was checked to clear the area).

The plan is pure and cheap: re-plan from the estimated pose at every stop, so that the route
starts where the robot is, not where an earlier plan said it would be.
"""

from __future__ import annotations

import math
from collections.abc import Collection, Mapping, Sequence
from dataclasses import dataclass

from legocli.geometry.angles import angle_diff
from legocli.geometry.circles import (
    Point,
    distance,
    point_on_circle,
    point_segment_distance,
    polyline_length,
    tangent_intersection_point,
    tangent_points,
)

DANGER_SCOPES = ("all", "first_area")
"""``all``: every segment against every hazard, corners included; ``first_area``: the report's rule."""

_RING_STEP_RAD = math.radians(5.0)
_RING_RADIUS_FACTORS = (1.0, 1.1, 1.25, 1.5, 2.0, 3.0)
# Candidates are built this much outside the clearance so the clear test, strict on the far side,
# accepts them despite rounding.
_CLEARANCE_EPS_M = 1e-6


@dataclass(frozen=True)
class RouteParams:
    """Sizes and rules of the driving plan.

    Attributes:
        stop_distance_m: radius of the stop circle around a node (``BaseConfig.stop_distance_m``).
        base_length_m: length of the base's footprint (the box of ``urdf/robot.urdf``), metres.
        base_width_m: width of the base's footprint, metres.
        margin_m: extra clearance kept from a hazard's disc, metres.
        danger_scope: one of :data:`DANGER_SCOPES`.
    """

    stop_distance_m: float = 0.9
    base_length_m: float = 0.90
    base_width_m: float = 0.58
    margin_m: float = 0.05
    danger_scope: str = "all"

    def __post_init__(self) -> None:
        if self.danger_scope not in DANGER_SCOPES:
            raise ValueError(f"danger_scope must be one of {DANGER_SCOPES}, got {self.danger_scope!r}")
        if min(self.stop_distance_m, self.base_length_m, self.base_width_m) <= 0 or self.margin_m < 0:
            raise ValueError("stop distance and base sizes must be positive, the margin non-negative")

    @property
    def half_width_m(self) -> float:
        """Half the base width: how far the body reaches sideways of the driven segment, metres."""
        return self.base_width_m / 2.0

    @property
    def half_diagonal_m(self) -> float:
        """Half the footprint's diagonal: the radius the body sweeps turning on the spot, metres."""
        return math.hypot(self.base_length_m / 2.0, self.base_width_m / 2.0)


@dataclass(frozen=True)
class Hazard:
    """A disc the base must not sweep: an area that may still hold bricks (or a basket).

    Attributes:
        node: graph node of the area.
        centre_xy: centre, metres, world frame.
        radius_m: radius of the disc holding the objects (the area radius), metres.
    """

    node: int
    centre_xy: Point
    radius_m: float

    def drive_clearance_m(self, params: RouteParams) -> float:
        """Smallest allowed distance from the centre to a driven segment, metres."""
        return self.radius_m + params.half_width_m + params.margin_m

    def turn_clearance_m(self, params: RouteParams) -> float:
        """Smallest allowed distance from the centre to a point where the base turns, metres."""
        return self.radius_m + params.half_diagonal_m + params.margin_m


@dataclass(frozen=True)
class Waypoint:
    """A pose the turn-drive-turn driver goes to: turn towards it, drive straight, turn to ``yaw_rad``.

    Attributes:
        x_m: position x, metres, world frame.
        y_m: position y, metres.
        yaw_rad: final heading: facing the node's centre at a stop, else the next segment's direction.
        node: the node whose stop circle this point is on, or None for a safe intermediate position.
        stop: True when the robot stops here facing the node (to look, pick or drop).
    """

    x_m: float
    y_m: float
    yaw_rad: float
    node: int | None
    stop: bool

    @property
    def xy(self) -> Point:
        """Position (x, y), metres."""
        return (self.x_m, self.y_m)


@dataclass(frozen=True)
class RoutePlan:
    """The waypoints from a pose along a node path.

    Attributes:
        start_xy: where the plan starts, metres.
        waypoints: the poses to drive to, in order.
        safe_points: how many safe intermediate positions were inserted.
        clear: False when some segment or corner could not be made clear (it is then kept as is).
    """

    start_xy: Point
    waypoints: tuple[Waypoint, ...]
    safe_points: int
    clear: bool

    @property
    def length_m(self) -> float:
        """Length of the driven polyline from the start through every waypoint, metres."""
        return polyline_length([self.start_xy, *(w.xy for w in self.waypoints)])


def is_dangerous(a_xy: Sequence[float], b_xy: Sequence[float], hazard: Hazard, params: RouteParams) -> bool:
    """True when driving straight from ``a`` to ``b`` would sweep the hazard's disc.

    The true distance from the hazard's centre to the segment is below its drive clearance
    (area radius + half the base width + margin).
    """
    return point_segment_distance(hazard.centre_xy, a_xy, b_xy) < hazard.drive_clearance_m(params)


def corner_is_clear(point_xy: Sequence[float], hazards: Sequence[Hazard], params: RouteParams) -> bool:
    """True when the base can turn on the spot at ``point_xy`` without sweeping any hazard."""
    return all(distance(point_xy, h.centre_xy) >= h.turn_clearance_m(params) for h in hazards)


def hazards_for_areas(
    area_nodes: Sequence[int],
    nodes_xy: Sequence[Sequence[float]],
    area_radius_m: float,
    brick_counts: Mapping[int, int | None],
) -> tuple[Hazard, ...]:
    """The areas that may still hold bricks: count unknown (None, or absent) or at least one.

    Args:
        area_nodes: graph nodes of the areas.
        nodes_xy: position of every node, metres.
        area_radius_m: radius of every area, metres.
        brick_counts: known number of bricks left per area node.
    """
    out = []
    for node in area_nodes:
        count = brick_counts.get(node)
        if count is None or count > 0:
            x, y = nodes_xy[node][0], nodes_xy[node][1]
            out.append(Hazard(node, (float(x), float(y)), float(area_radius_m)))
    return tuple(out)


def safe_intermediate_position(
    a_xy: Sequence[float],
    b_xy: Sequence[float],
    hazards: Sequence[Hazard],
    params: RouteParams,
) -> Point | None:
    """The shortest corner ``S`` such that ``a -> S -> b`` clears every hazard.

    Candidates: for each hazard the segment ``a -> b`` is dangerous for, the apexes of the
    shortest detours round its drive clearance on both sides and a ring of points at 1-3 times its
    turn clearance every 5 degrees. A candidate is valid when neither segment is dangerous for any
    hazard and the base can turn at ``S``; the valid one with the smallest ``|aS| + |Sb|`` wins
    (ties: the first built, so the result is deterministic).

    Returns:
        ``S``, or None when no candidate is valid.
    """
    blocking = [h for h in hazards if is_dangerous(a_xy, b_xy, h, params)]
    candidates: list[Point] = []
    for h in blocking:
        for side in (1, -1):
            apex = tangent_intersection_point(
                a_xy, b_xy, h.centre_xy, h.drive_clearance_m(params) + _CLEARANCE_EPS_M, side
            )
            if apex is not None:
                candidates.append(apex)
        base_radius = h.turn_clearance_m(params) + _CLEARANCE_EPS_M
        steps = round(2.0 * math.pi / _RING_STEP_RAD)
        for factor in _RING_RADIUS_FACTORS:
            candidates.extend(
                point_on_circle(h.centre_xy, base_radius * factor, k * _RING_STEP_RAD) for k in range(steps)
            )
    best: Point | None = None
    best_length = math.inf
    for s in candidates:
        length = distance(a_xy, s) + distance(s, b_xy)
        if length >= best_length:
            continue
        if not corner_is_clear(s, hazards, params):
            continue
        if any(is_dangerous(a_xy, s, h, params) or is_dangerous(s, b_xy, h, params) for h in hazards):
            continue
        best, best_length = s, length
    return best


def _heading(a: Sequence[float], b: Sequence[float], fallback_rad: float) -> float:
    dx, dy = b[0] - a[0], b[1] - a[1]
    return math.atan2(dy, dx) if math.hypot(dx, dy) > 1e-9 else fallback_rad


def plan_route(
    pose: tuple[float, float, float],
    path: Sequence[int],
    nodes_xy: Sequence[Sequence[float]],
    hazards: Sequence[Hazard] = (),
    params: RouteParams | None = None,
    stop_nodes: Collection[int] = (),
    stop_distances_m: Mapping[int, float] | None = None,
) -> RoutePlan:
    """Waypoints from the robot's pose along a path of graph nodes (report section 2.0.3).

    Args:
        pose: the robot's estimated pose (x, y, yaw), metres and radians, world frame.
        path: graph nodes; ``path[0]`` is the node the robot is at (on its stop circle, or the start
            node itself), the robot then passes ``path[1:]`` in order. A one-node path means "go to
            the stop pose of ``path[0]``" (usually no move, only the turn to face it).
        nodes_xy: position of every node, metres.
        hazards: discs that may still hold bricks (see :func:`hazards_for_areas`).
        params: sizes and rules; the defaults when None.
        stop_nodes: nodes of the path where the robot must stop facing the node (areas to explore
            on the way); the last node is always a stop.
        stop_distances_m: per-node stop-circle radius (e.g. baskets), else ``params.stop_distance_m``.

    Returns:
        The plan. Its ``clear`` is False when a segment or corner could not be cleared; the
        preferred tangent point is then kept, so the caller can decide (log, or re-route).

    Raises:
        ValueError: for an empty path.
    """
    if not path:
        raise ValueError("the path must hold at least the node the robot is at")
    params = params or RouteParams()
    radii = stop_distances_m or {}
    legs = list(path[1:]) if len(path) > 1 else [path[0]]
    stops = set(stop_nodes) | {legs[-1]}
    x0, y0, heading = float(pose[0]), float(pose[1]), float(pose[2])
    pos: Point = (x0, y0)
    raw: list[tuple[Point, int | None, bool]] = []
    safe_count = 0
    all_clear = True
    for k, node in enumerate(legs):
        checked = _checked_hazards(hazards, path[0], params, first_segment=(k == 0))
        centre = (float(nodes_xy[node][0]), float(nodes_xy[node][1]))
        t1, t2 = tangent_points(pos, centre, radii.get(node, params.stop_distance_m))
        if k + 1 < len(legs):
            following = nodes_xy[legs[k + 1]]
            ordered = sorted((t1, t2), key=lambda t: distance(t, following))
        else:
            ordered = sorted((t1, t2), key=lambda t: abs(angle_diff(_heading(pos, t, heading), heading)))
        chosen, corner = _choose_leg(pos, ordered, node, checked, params, prefer_shortest=k + 1 == len(legs))
        if chosen is None:
            chosen, all_clear = ordered[0], False
        if corner is not None:
            raw.append((corner, None, False))
            safe_count += 1
            heading = _heading(pos, corner, heading)
            pos = corner
        stop = node in stops
        raw.append((chosen, node, stop))
        heading = _heading(chosen, centre, heading) if stop else _heading(pos, chosen, heading)
        pos = chosen
    return RoutePlan((x0, y0), _with_headings(raw, nodes_xy, float(pose[2])), safe_count, all_clear)


def _checked_hazards(hazards: Sequence[Hazard], first_node: int, params: RouteParams, first_segment: bool):
    if params.danger_scope == "all":
        return tuple(hazards)
    # The report: only the area the path starts from, and only for the first move.
    return tuple(h for h in hazards if h.node == first_node) if first_segment else ()


def _choose_leg(
    pos: Point,
    ordered: Sequence[Point],
    node: int,
    hazards: Sequence[Hazard],
    params: RouteParams,
    prefer_shortest: bool,
) -> tuple[Point | None, Point | None]:
    """The tangent point to drive to, and a safe corner before it when needed (None when not).

    A clear tangent point is taken in preference order. When both need a corner, an intermediate
    leg keeps the preference (it decides how the next leg starts); the last leg, whose order is only
    a tie-break on the first turn, takes the shorter detour.
    """
    check_corners = params.danger_scope == "all"
    # The robot stops on its own node's circle by design, so that node's hazard is not checked there.
    others = [h for h in hazards if h.node != node]

    def corner_ok(p: Point) -> bool:
        return not check_corners or corner_is_clear(p, others, params)

    for t in ordered:
        if corner_ok(t) and not any(is_dangerous(pos, t, h, params) for h in hazards):
            return t, None
    detours = []
    for t in ordered:
        if not corner_ok(t):
            continue
        corner = safe_intermediate_position(pos, t, hazards, params)
        if corner is not None:
            detours.append((t, corner))
    if not detours:
        return None, None
    if prefer_shortest:
        return min(detours, key=lambda d: distance(pos, d[1]) + distance(d[1], d[0]))
    return detours[0]


def _with_headings(raw: list[tuple[Point, int | None, bool]], nodes_xy, start_yaw_rad: float) -> tuple[Waypoint, ...]:
    out = []
    for i, (p, node, stop) in enumerate(raw):
        if stop and node is not None:
            yaw = _heading(p, nodes_xy[node], start_yaw_rad if i == 0 else out[-1].yaw_rad)
        elif i + 1 < len(raw):
            yaw = _heading(p, raw[i + 1][0], start_yaw_rad if i == 0 else out[-1].yaw_rad)
        else:
            yaw = start_yaw_rad if i == 0 else out[-1].yaw_rad
        out.append(Waypoint(p[0], p[1], yaw, node, stop))
    return tuple(out)
