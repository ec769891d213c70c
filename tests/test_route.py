"""The node-to-node driving plan (legocli.planning.route) and the custom maps it drives on."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from legocli.config import MAPS_DIR, BaseConfig
from legocli.formats.mapfile import NUM_AREAS, NUM_NODES, load_map
from legocli.geometry.circles import distance, point_segment_distance
from legocli.planning.graph import shortest_path
from legocli.planning.route import (
    Hazard,
    RouteParams,
    corner_is_clear,
    hazards_for_areas,
    is_dangerous,
    plan_route,
    safe_intermediate_position,
)

PARAMS = RouteParams()
AREA = Hazard(node=1, centre_xy=(0.0, 0.0), radius_m=0.15)
CUSTOM_MAPS = ("custom_ring.txt", "custom_corridor.txt", "custom_cluster.txt")


def test_params_match_the_robot():
    assert PARAMS.stop_distance_m == BaseConfig().stop_distance_m
    assert PARAMS.half_width_m == pytest.approx(0.29)
    assert PARAMS.half_diagonal_m == pytest.approx(math.hypot(0.45, 0.29))
    assert AREA.drive_clearance_m(PARAMS) == pytest.approx(0.15 + 0.29 + 0.05)
    with pytest.raises(ValueError):
        RouteParams(danger_scope="some")


def test_driving_straight_away_from_an_area_is_not_dangerous():
    # The original's false positive: the line through the stop point and the centre meets the area,
    # the segment that leaves it does not.
    assert not is_dangerous((0.0, -0.9), (0.0, -4.0), AREA, PARAMS)
    assert not is_dangerous((0.0, -0.9), (3.0, -2.0), AREA, PARAMS)


def test_driving_across_an_area_is_dangerous():
    assert is_dangerous((0.0, -0.9), (0.0, 3.0), AREA, PARAMS)
    assert is_dangerous((0.0, -0.9), (0.5, 3.0), AREA, PARAMS)


def test_danger_threshold_is_the_true_distance():
    clearance = AREA.drive_clearance_m(PARAMS)
    assert is_dangerous((-2.0, clearance - 1e-4), (2.0, clearance - 1e-4), AREA, PARAMS)
    assert not is_dangerous((-2.0, clearance + 1e-4), (2.0, clearance + 1e-4), AREA, PARAMS)
    # A short segment whose line would pass close but which ends before the area.
    assert not is_dangerous((-3.0, 0.0), (-clearance - 1e-4, 0.0), AREA, PARAMS)


def test_safe_point_clears_the_area_and_takes_the_shorter_side():
    a, b = (0.0, -0.9), (1.0, 3.0)
    s = safe_intermediate_position(a, b, [AREA], PARAMS)
    assert s is not None
    assert not is_dangerous(a, s, AREA, PARAMS)
    assert not is_dangerous(s, b, AREA, PARAMS)
    assert corner_is_clear(s, [AREA], PARAMS)
    # The goal is to the east: going round on the east is shorter than the mirror image on the west,
    # which the original's always-equidistant pair could not tell apart.
    assert s[0] > 0.0
    mirror = (-s[0], s[1])
    assert distance(a, s) + distance(s, b) < distance(a, mirror) + distance(mirror, b)


def test_safe_point_also_clears_other_areas():
    other = Hazard(2, (1.0, 0.2), 0.15)
    s = safe_intermediate_position((0.0, -0.9), (0.0, 3.0), [AREA, other], PARAMS)
    assert s is not None
    for h in (AREA, other):
        assert not is_dangerous((0.0, -0.9), s, h, PARAMS)
        assert not is_dangerous(s, (0.0, 3.0), h, PARAMS)
    assert s[0] < 0.0  # the east side is blocked by the other area


def test_route_is_tangent_and_prefers_the_point_nearer_the_next_node():
    nodes = [(0.0, 0.0), (3.0, 0.0), (3.0, 3.0)]
    plan = plan_route((0.0, 0.0, 0.0), [0, 1, 2], nodes)
    w1, w2 = plan.waypoints
    assert (w1.node, w1.stop, w2.node, w2.stop) == (1, False, 2, True)
    assert distance(w1.xy, nodes[1]) == pytest.approx(0.9)
    # Tangent: the radius to the waypoint is perpendicular to the segment that reached it.
    dot = (w1.x_m - 3.0) * (w1.x_m - 0.0) + (w1.y_m - 0.0) * (w1.y_m - 0.0)
    assert dot == pytest.approx(0.0, abs=1e-9)
    assert w1.y_m > 0.0  # of P1 (y > 0) and P2 (y < 0), P1 is nearer node 2
    assert w1.yaw_rad == pytest.approx(math.atan2(w2.y_m - w1.y_m, w2.x_m - w1.x_m))
    assert distance(w2.xy, nodes[2]) == pytest.approx(0.9)
    assert w2.yaw_rad == pytest.approx(math.atan2(3.0 - w2.y_m, 3.0 - w2.x_m))
    assert plan.clear and plan.safe_points == 0
    assert plan.length_m == pytest.approx(distance((0, 0), w1.xy) + distance(w1.xy, w2.xy))


def test_last_leg_takes_the_smaller_first_turn():
    nodes = [(0.0, 0.0), (4.0, 0.0)]
    facing_up = plan_route((0.0, 0.0, math.pi / 2), [0, 1], nodes).waypoints[-1]
    facing_down = plan_route((0.0, 0.0, -math.pi / 2), [0, 1], nodes).waypoints[-1]
    assert facing_up.y_m > 0.0 > facing_down.y_m


def test_explored_areas_on_the_way_are_stops():
    nodes = [(0.0, 0.0), (3.0, 0.0), (3.0, 3.0)]
    plan = plan_route((0.0, 0.0, 0.0), [0, 1, 2], nodes, stop_nodes={1})
    w1 = plan.waypoints[0]
    assert w1.stop
    assert w1.yaw_rad == pytest.approx(math.atan2(0.0 - w1.y_m, 3.0 - w1.x_m))


def test_dangerous_first_move_gets_a_safe_point():
    # At the stop pose south of area 1 facing it; the next node is beyond the area.
    nodes = [(0.0, -3.0), (0.0, 0.0), (1.0, 3.0)]
    hazards = [Hazard(1, (0.0, 0.0), 0.15)]
    for scope in ("all", "first_area"):
        plan = plan_route((0.0, -0.9, math.pi / 2), [1, 2], nodes, hazards, RouteParams(danger_scope=scope))
        assert plan.safe_points == 1 and plan.clear
        safe, goal = plan.waypoints
        assert safe.node is None and not safe.stop
        start = (0.0, -0.9)
        assert point_segment_distance((0.0, 0.0), start, safe.xy) >= hazards[0].drive_clearance_m(PARAMS)
        assert point_segment_distance((0.0, 0.0), safe.xy, goal.xy) >= hazards[0].drive_clearance_m(PARAMS)
        assert distance(safe.xy, (0.0, 0.0)) >= hazards[0].turn_clearance_m(PARAMS)


def test_no_safe_point_when_the_area_is_known_empty():
    nodes = [(0.0, -3.0), (0.0, 0.0), (1.0, 3.0)]
    hazards = hazards_for_areas([1], nodes, 0.15, {1: 0})
    assert hazards == ()
    plan = plan_route((0.0, -0.9, math.pi / 2), [1, 2], nodes, hazards)
    assert plan.safe_points == 0
    assert hazards_for_areas([1], nodes, 0.15, {1: None}) == hazards_for_areas([1], nodes, 0.15, {})


def test_report_scope_misses_a_later_area_that_all_scope_avoids():
    # Path 0 -> 1 -> 2; the leg to node 2 passes over area 3, which is not on the path.
    nodes = [(0.0, 0.0), (3.0, 0.0), (3.0, 6.0), (3.25, 3.0)]
    hazards = [Hazard(3, nodes[3], 0.15)]
    report = plan_route((0.0, 0.0, 0.0), [0, 1, 2], nodes, hazards, RouteParams(danger_scope="first_area"))
    every = plan_route((0.0, 0.0, 0.0), [0, 1, 2], nodes, hazards)
    last_leg = (report.waypoints[-2].xy, report.waypoints[-1].xy)
    assert is_dangerous(*last_leg, hazards[0], PARAMS)
    # Checking every area, the plan takes the other tangent point of node 2, which is clear.
    assert every.clear and every.safe_points == 0
    assert every.waypoints[-1].x_m < 3.0 < report.waypoints[-1].x_m
    pts = [every.start_xy, *(w.xy for w in every.waypoints)]
    assert all(not is_dangerous(a, b, hazards[0], PARAMS) for a, b in zip(pts, pts[1:], strict=False))


@pytest.mark.parametrize("pose", [(3.0, 0.0, 0.0), (3.2, 0.3, 1.0), (2.5, 0.0, 2.0)])
def test_no_nan_when_the_robot_is_inside_a_stop_circle(pose):
    nodes = [(0.0, 0.0), (3.0, 0.0), (6.0, 0.0)]
    for path in ([1], [1, 2], [0, 1]):
        plan = plan_route(pose, path, nodes, [Hazard(2, nodes[2], 0.15)])
        for w in plan.waypoints:
            assert all(math.isfinite(v) for v in (w.x_m, w.y_m, w.yaw_rad))
        assert math.isfinite(plan.length_m)


def test_one_node_path_stays_on_the_circle_and_faces_the_node():
    plan = plan_route((0.0, -0.9, 0.3), [1], [(0.0, -3.0), (0.0, 0.0)])
    (w,) = plan.waypoints
    assert w.xy == pytest.approx((0.0, -0.9))
    assert w.yaw_rad == pytest.approx(math.pi / 2)
    with pytest.raises(ValueError):
        plan_route((0.0, 0.0, 0.0), [], [(0.0, 0.0)])


def test_per_node_stop_distance():
    plan = plan_route((0.0, 0.0, 0.0), [0, 1], [(0.0, 0.0), (4.0, 0.0)], stop_distances_m={1: 0.75})
    assert distance(plan.waypoints[-1].xy, (4.0, 0.0)) == pytest.approx(0.75)


@settings(max_examples=60, deadline=None)
@given(
    st.floats(-math.pi, math.pi),
    st.floats(1.5, 4.0),
    st.floats(-math.pi, math.pi),
)
def test_safe_point_always_clears_when_found(angle_start, goal_dist, angle_goal):
    start = (0.9 * math.cos(angle_start), 0.9 * math.sin(angle_start))
    goal = (goal_dist * math.cos(angle_goal), goal_dist * math.sin(angle_goal))
    if not is_dangerous(start, goal, AREA, PARAMS):
        return
    s = safe_intermediate_position(start, goal, [AREA], PARAMS)
    assert s is not None
    assert not is_dangerous(start, s, AREA, PARAMS) and not is_dangerous(s, goal, AREA, PARAMS)
    assert corner_is_clear(s, [AREA], PARAMS)


@pytest.mark.parametrize("name", CUSTOM_MAPS)
def test_custom_map_edges_keep_away_from_other_areas(name):
    spec = load_map(MAPS_DIR / name)
    nodes = spec.nodes_xy
    for i, j in spec.edges:
        for area in range(1, NUM_AREAS + 1):
            if area not in (i, j):
                assert point_segment_distance(nodes[area], nodes[i], nodes[j]) >= 0.6, (name, i, j, area)


@pytest.mark.parametrize("name", ("assignment3.txt", *CUSTOM_MAPS))
def test_every_route_of_the_map_can_be_driven_clear(name):
    spec = load_map(MAPS_DIR / name)
    nodes, graph = spec.nodes_xy, spec.graph()
    hazards = hazards_for_areas(range(1, NUM_AREAS + 1), nodes, 0.15, {})
    for a in range(NUM_NODES):
        # Standing on a's stop circle facing it, or at the start node itself.
        yaw = 0.7 * a
        pose = (nodes[a][0] - 0.9 * math.cos(yaw), nodes[a][1] - 0.9 * math.sin(yaw), yaw) if a else (*nodes[0], 0.0)
        for b in range(1, NUM_NODES):
            if b != a:
                plan = plan_route(pose, shortest_path(graph, a, b), nodes, hazards)
                assert plan.clear, (name, a, b)


@settings(max_examples=60, deadline=None)
@given(
    st.tuples(st.floats(-6.0, 6.0), st.floats(-6.0, 6.0), st.floats(-math.pi, math.pi)),
    st.integers(0, NUM_NODES - 1),
    st.integers(1, NUM_NODES - 1),
)
def test_any_plan_is_finite_and_clear_when_it_says_so(pose, a, b):
    spec = load_map(MAPS_DIR / "assignment3.txt")
    nodes = spec.nodes_xy
    hazards = hazards_for_areas(range(1, NUM_AREAS + 1), nodes, 0.15, {})
    plan = plan_route(pose, shortest_path(spec.graph(), a, b), nodes, hazards)
    assert all(math.isfinite(v) for w in plan.waypoints for v in (w.x_m, w.y_m, w.yaw_rad))
    assert plan.waypoints[-1].node == b and plan.waypoints[-1].stop
    if plan.clear:
        pts = [plan.start_xy, *(w.xy for w in plan.waypoints)]
        for p, q in zip(pts, pts[1:], strict=False):
            assert not any(is_dangerous(p, q, h, PARAMS) for h in hazards)
        for w in plan.waypoints:
            assert corner_is_clear(w.xy, [h for h in hazards if h.node != w.node], PARAMS)
