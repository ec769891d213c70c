"""Strategies of assignment 3 (legocli.planning.strategy) on hand-made graphs and the shipped map."""

from __future__ import annotations

import itertools
from collections import Counter

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from legocli.config import MAPS_DIR
from legocli.errors import PlanningError
from legocli.formats.mapfile import load_map
from legocli.planning.dry_run import dry_run
from legocli.planning.graph import Graph
from legocli.planning.order_search import search_order
from legocli.planning.strategy import (
    NodeRoles,
    StrategyState,
    decide,
    distance_matrix,
    explore_all_bound_cost,
    greedy_decision,
    oracle_route_cost,
    oracle_route_length_m,
    plan_decision,
)

# Hand-made map: start 0, areas 1 and 2, baskets of class 0 (node 3) and class 1 (node 4).
#
#   3 --200-- 1 --250-- 2 --100-- 4
#             |        /          |
#            100   300            |
#             |   /               |
#             0 ------------------+  (no edge 0-4; 3-4 is 500 over the top)
ROLES = NodeRoles(0, (1, 2), (3, 4))
SMALL = Graph(5, [(0, 1, 100), (0, 2, 300), (1, 3, 200), (2, 4, 100), (1, 2, 250), (3, 4, 500)])
SHIPPED = load_map(MAPS_DIR / "assignment3.txt")


def _world(rng: np.random.Generator) -> dict[int, list[int]]:
    return {a: [int(c) for c in rng.integers(0, 11, size=rng.integers(0, 4))] for a in range(1, 5)}


def _brute_force(d: np.ndarray, node: int, bricks: list[tuple[int, int]], carried: int | None = None) -> int:
    best = None
    for order in set(itertools.permutations(bricks)):
        loc, cost = node, 0
        if carried is not None:
            cost, loc = d[node, carried], carried
        for area, basket in order:
            cost += d[loc, area] + d[area, basket]
            loc = basket
        best = cost if best is None else min(best, cost)
    return int(best if best is not None else (d[node, carried] if carried is not None else 0))


def test_greedy_explores_the_closest_area_first():
    dec = greedy_decision(SMALL, StrategyState(node=0), ROLES)
    assert (dec.action, dec.target, dec.path, dec.explore, dec.area) == ("explore", 1, (0, 1), (1,), 1)
    assert dec.path_cost == 100


def test_greedy_never_returns_to_an_empty_area():
    # Area 1 is the closest but known empty: the original could select it forever.
    state = StrategyState(node=1, visited=frozenset({1}), remaining={1: ()})
    dec = greedy_decision(SMALL, state, ROLES)
    assert (dec.action, dec.target, dec.path) == ("explore", 2, (1, 2))
    empty = StrategyState(node=2, visited=frozenset({1, 2}), remaining={})
    assert greedy_decision(SMALL, empty, ROLES).action == "done"
    run = dry_run("greedy", SMALL, {1: [], 2: [1]}, ROLES)
    assert run.delivered == ((2, 1),)
    assert run.explored == (1, 2)
    assert run.route_cost == 100 + 250 + 100  # 0-1 explore, 1-2 explore and pick, 2-4 deliver


def test_greedy_picks_the_brick_with_the_closest_basket():
    state = StrategyState(node=1, visited=frozenset({1}), remaining={1: (1, 0)})
    dec = greedy_decision(SMALL, state, ROLES)
    assert (dec.action, dec.target, dec.path, dec.brick_class) == ("pick", 1, (1,), 0)


def test_greedy_delivers_and_explores_the_areas_on_the_way():
    state = StrategyState(node=1, visited=frozenset({1}), remaining={1: ()}, carried_class=1)
    dec = greedy_decision(SMALL, state, ROLES)
    assert (dec.action, dec.target, dec.path, dec.explore, dec.brick_class) == ("deliver", 4, (1, 2, 4), (2,), 1)
    assert dec.path_cost == 350


def test_greedy_goes_to_a_known_brick_before_an_unknown_farther_area():
    state = StrategyState(node=4, visited=frozenset({1}), remaining={1: (0,)})
    # From basket 4: area 2 (unknown) costs 100, area 1 (one brick) 350: the closest wins.
    assert greedy_decision(SMALL, state, ROLES).target == 2
    state = StrategyState(node=3, visited=frozenset({1}), remaining={1: (0,)})
    assert greedy_decision(SMALL, state, ROLES).action == "pick"


def test_plan_knows_better_than_greedy_on_a_small_case():
    # Both areas known, one brick of class 0 (basket node 3) in each. Greedy takes the closest area
    # first: 0-1 (100), 1-3 (200), 3-1-2 (450), 2-1-3 (450) = 1200. Starting with the far area
    # ends next to the near one: 0-2 (300), 2-1-3 (450), 3-1 (200), 1-3 (200) = 1150.
    state = StrategyState(node=0, visited=frozenset({1, 2}), remaining={1: (0,), 2: (0,)})
    greedy = dry_run("greedy", SMALL, {}, ROLES, initial_state=state)
    plan = dry_run("plan", SMALL, {}, ROLES, initial_state=state)
    assert (greedy.route_cost, plan.route_cost) == (1200, 1150)
    assert plan.decisions[0].target == 2
    assert plan.route_cost == _brute_force(distance_matrix(SMALL), 0, [(1, 3), (2, 3)])


def test_plan_with_a_carried_brick_delivers_first():
    state = StrategyState(node=1, visited=frozenset({1, 2}), remaining={2: (1,)}, carried_class=0)
    dec = plan_decision(SMALL, state, ROLES)
    assert (dec.action, dec.target, dec.brick_class) == ("deliver", 3, 0)


def test_plan_finishes_when_nothing_is_left():
    state = StrategyState(node=3, visited=frozenset({1, 2}), remaining={})
    assert plan_decision(SMALL, state, ROLES).action == "done"


def test_search_order_matches_brute_force_with_a_carried_brick():
    d = distance_matrix(SHIPPED.graph())
    bricks = [(1, 5), (2, 12), (3, 9), (1, 15)]
    result = search_order(d, 2, bricks, carried_basket=7)
    assert round(result.cost) == _brute_force(d, 2, bricks, carried=7)
    assert result.first.kind == "deliver"


@pytest.mark.parametrize("seed", range(8))
def test_full_knowledge_plan_equals_brute_force_and_beats_greedy(seed):
    rng = np.random.default_rng(seed)
    graph = SHIPPED.graph()
    world = {a: [int(c) for c in rng.integers(0, 11, size=rng.integers(0, 3))] for a in range(1, 5)}
    known = StrategyState(node=0, visited=frozenset(range(1, 5)), remaining={a: tuple(c) for a, c in world.items()})
    plan = dry_run("plan", graph, world, initial_state=known).route_cost
    greedy = dry_run("greedy", graph, world, initial_state=known).route_cost
    roles = NodeRoles.report_layout()
    bricks = [(roles.area_node(a), roles.basket_node(c)) for a in world for c in world[a]]
    assert plan == _brute_force(distance_matrix(graph), 0, bricks)
    assert plan == oracle_route_cost(graph, world)
    assert plan <= greedy


@pytest.mark.parametrize("seed", range(6))
def test_plan_is_never_worse_than_greedy_with_full_knowledge_on_random_graphs(seed):
    rng = np.random.default_rng(100 + seed)
    pts = rng.uniform(-5.0, 5.0, size=(16, 2))
    # A random connected graph: a spanning path plus random extra edges, weights from the positions.
    order = rng.permutation(16)
    edges = {tuple(sorted((int(a), int(b)))) for a, b in zip(order, order[1:], strict=False)}
    edges |= {tuple(sorted(map(int, rng.choice(16, 2, replace=False)))) for _ in range(14)}
    graph = Graph.from_positions(pts, sorted(edges))
    world = _world(rng)
    known = StrategyState(node=0, visited=frozenset(range(1, 5)), remaining={a: tuple(c) for a, c in world.items()})
    plan = dry_run("plan", graph, world, initial_state=known).route_cost
    assert plan <= dry_run("greedy", graph, world, initial_state=known).route_cost
    assert plan == oracle_route_cost(graph, world)


def test_oracle_is_a_lower_bound_and_plan_beats_greedy_on_average():
    graph = SHIPPED.graph()
    rng = np.random.default_rng(2024)
    greedy, plan, oracle = [], [], []
    for _ in range(80):
        world = _world(rng)
        g = dry_run("greedy", graph, world).route_cost
        p = dry_run("plan", graph, world).route_cost
        o = oracle_route_cost(SHIPPED, world)
        assert o <= min(g, p)
        greedy.append(g)
        plan.append(p)
        oracle.append(o)
    assert np.mean(plan) < np.mean(greedy)
    assert np.mean(plan) <= 1.15 * np.mean(oracle)


def test_the_explore_everything_bound_lies_between_the_oracle_and_every_strategy():
    graph = SHIPPED.graph()
    rng = np.random.default_rng(7)
    for _ in range(40):
        world = _world(rng)
        bound = explore_all_bound_cost(SHIPPED, world)
        assert oracle_route_cost(SHIPPED, world) <= bound
        assert bound <= min(dry_run(name, graph, world).route_cost for name in ("greedy", "plan"))
    # Every area holding a brick: visiting them all costs the oracle nothing more.
    full = {1: [0], 2: [3], 3: [7], 4: [10]}
    assert explore_all_bound_cost(SHIPPED, full) == oracle_route_cost(SHIPPED, full)
    # One brick of class 1 in area 1 of the small map, area 2 empty: 0 -> 1 -> 2 -> 4 passes area 2.
    assert explore_all_bound_cost(SMALL, {1: [1]}, ROLES) == oracle_route_cost(SMALL, {1: [1]}, ROLES) == 450


def test_oracle_known_answer():
    # One brick of class 1 in area 1: 0 -> 1 (100) -> 2 -> 4 (350).
    assert oracle_route_cost(SMALL, {1: [1]}, ROLES) == 450
    assert oracle_route_length_m(SMALL, {1: [1]}, ROLES) == pytest.approx(4.5)
    assert oracle_route_cost(SMALL, {}, ROLES) == 0
    # Shipped map: a brick of class 0 in area 4 (node 4 -> basket node 5 has an edge).
    d = distance_matrix(SHIPPED.graph())
    assert oracle_route_cost(SHIPPED, {4: [0]}) == d[0, 4] + d[4, 5]


@settings(max_examples=25, deadline=None)
@given(st.lists(st.lists(st.integers(0, 10), max_size=3), min_size=4, max_size=4), st.sampled_from(["greedy", "plan"]))
def test_every_strategy_finishes_and_delivers_every_brick(per_area, strategy):
    world = {a + 1: classes for a, classes in enumerate(per_area)}
    run = dry_run(strategy, SHIPPED.graph(), world)
    assert Counter(run.delivered) == Counter((a, c) for a, cs in world.items() for c in cs)
    assert sorted(run.explored) == [1, 2, 3, 4]
    assert run.decisions[-1].action == "done"


def test_state_transitions():
    s = StrategyState(node=0).explored(2, [5, 1])
    assert s.count(2) == 2 and s.count(1) is None
    s = s.moved_to(2).picked(2, 5)
    assert s.carried_class == 5 and s.remaining[2] == (1,)
    with pytest.raises(PlanningError):
        s.picked(2, 1)
    s = s.delivered().gave_up(2, 1)
    assert s.count(2) == 0 and s.carried_class is None
    with pytest.raises(PlanningError):
        s.picked(2, 1)


def test_inconsistent_states_are_typed_errors():
    with pytest.raises(PlanningError, match="unknown strategy"):
        decide("random", SMALL, StrategyState(node=0), ROLES)
    with pytest.raises(PlanningError, match="brick class"):
        greedy_decision(SMALL, StrategyState(node=0, carried_class=2), ROLES)
    with pytest.raises(PlanningError, match="not been explored"):
        plan_decision(SMALL, StrategyState(node=0, remaining={1: (0,)}), ROLES)
    with pytest.raises(PlanningError):
        greedy_decision(SMALL, StrategyState(node=9), ROLES)
    too_many = StrategyState(node=0, visited=frozenset({1, 2}), remaining={1: (0,) * 7, 2: (1,) * 6})
    with pytest.raises(PlanningError, match="at most 12"):
        plan_decision(SMALL, too_many, ROLES)
