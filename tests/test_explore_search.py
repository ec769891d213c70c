"""The expectimax of legocli.planning.explore_search: known answers and self-consistency."""

from __future__ import annotations

import itertools

import pytest

from legocli.planning.dry_run import dry_run
from legocli.planning.explore_search import explore_search
from legocli.planning.graph import Graph
from legocli.planning.strategy import NodeRoles, distance_matrix


def _search(graph: Graph, node: int, unexplored, carried, baskets, prior, bricks=()):
    return explore_search(distance_matrix(graph), node, list(bricks), unexplored, carried, baskets, prior)


def test_one_area_on_a_line_known_answer():
    # 0 --100-- area 1 --200-- basket 2. After driving there (100), c >= 1 bricks cost
    # 200 + 400 (c - 1) (deliver, then back and forth), no brick costs nothing.
    line = Graph(3, [(0, 1, 100), (1, 2, 200)])
    half = _search(line, 0, [1], None, [2], (0.5, 0.5))
    assert half.first.kind == "visit" and half.first.area_node == 1
    assert half.cost == pytest.approx(100 + 0.5 * 200)
    uniform = _search(line, 0, [1], None, [2], (0.25, 0.25, 0.25, 0.25))
    assert uniform.cost == pytest.approx(100 + (0 + 200 + 600 + 1000) / 4)


@pytest.mark.parametrize(
    ("prior", "kind", "cost"),
    [
        # Always empty: look first (600, then 600 to the basket: 200 more than the direct 1000), never
        # come back; delivering first would cost 1000 + 600.
        ((1.0,), "visit", 1200),
        # Always one brick: it cannot be picked while carrying, so deliver first (1000), then look and
        # pick (600) and deliver it (600).
        ((0.0, 1.0), "deliver", 2200),
        # Either, equally likely: looking first costs 1200 + 0.5 * 1200 = 1800, delivering first 1000 + 600 + 300.
        ((0.5, 0.5), "visit", 1800),
    ],
)
def test_a_carried_brick_detours_to_look_only_when_the_counts_make_it_worth_it(prior, kind, cost):
    # Robot at 0 with a brick for basket 2; unexplored area 1 off the direct road 0-2.
    triangle = Graph(3, [(0, 2, 1000), (0, 1, 600), (1, 2, 600)])
    result = _search(triangle, 0, [1], 2, [2], prior)
    assert result.first.kind == kind
    assert result.cost == pytest.approx(cost)


def test_a_known_brick_is_weighed_against_looking():
    # Known brick at area 1 for basket 3, unexplored area 2 beyond the basket: 0-1-3-2 in a line.
    # Pick, deliver, look (300); a brick there costs 100 more (2 -> 3).
    line = Graph(4, [(0, 1, 100), (1, 3, 100), (3, 2, 100)])
    result = _search(line, 0, [2], None, [3], (0.5, 0.5), bricks=[(1, 3)])
    assert result.first.kind == "brick" and result.first.brick == 0
    assert result.cost == pytest.approx(300 + 0.5 * 100)


def test_the_expected_cost_is_what_following_the_plan_costs_on_average():
    # With one basket the search's model of the world is exact, so its expected cost at the start
    # must equal the mean, over all 4^3 equally likely worlds, of the route the plan strategy
    # drives in each. Paths pass through areas here (0 -> basket 4 goes through area 1): the mission
    # explores them on the way, which the search does not model, and that must cost nothing.
    xy = [(0, 0), (1, 0), (3, 0), (1, 1.2), (2, 0)]
    graph = Graph.from_positions(xy, [(0, 1), (1, 4), (4, 2), (1, 3), (3, 4), (0, 3)])
    roles = NodeRoles(0, (1, 2, 3), (4,))
    expected = _search(graph, 0, [1, 2, 3], None, [4], (0.25,) * 4).cost
    routes = [
        dry_run("plan", graph, {a + 1: [0] * n for a, n in enumerate(counts)}, roles).route_cost
        for counts in itertools.product(range(4), repeat=3)
    ]
    assert expected == pytest.approx(sum(routes) / len(routes), rel=1e-12)


def test_nothing_to_do():
    line = Graph(2, [(0, 1, 100)])
    assert _search(line, 0, [], None, [1], (1.0,)).first is None


def test_a_brick_of_unknown_class_goes_to_the_mean_basket():
    # 0 --100-- area 1, whose one brick (always one) goes to basket 2 (100 away) or 3 (300 away):
    # 100 + (100 + 300) / 2, the mean over the baskets, not the nearest or the farthest.
    fork = Graph(4, [(0, 1, 100), (1, 2, 100), (1, 3, 300)])
    result = _search(fork, 0, [1], None, [2, 3], (0.0, 1.0))
    assert result.first.kind == "visit"
    assert result.cost == pytest.approx(300)


def test_equal_routes_go_to_the_first_area_listed():
    # Two areas at the same distance, the same expected work: the first listed is chosen, whatever
    # the order.
    star = Graph(4, [(0, 1, 100), (0, 2, 100), (0, 3, 100)])
    assert _search(star, 0, [1, 2], None, [3], (0.5, 0.5)).first.area_node == 1
    assert _search(star, 0, [2, 1], None, [3], (0.5, 0.5)).first.area_node == 2
