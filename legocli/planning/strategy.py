"""Route strategies of assignment 3: which node to go to next, and what to do there.

``greedy`` is the report's Algorithm 1 (section 2.0.3). Without a brick in the gripper: go to the
closest area (Dijkstra cost on the map graph) that holds at least one brick or an unknown number;
with a brick: go to the basket of its class, exploring every unvisited area the path passes. An
area explored and found empty (or emptied) has a known count of 0 and is never chosen again (the
original could select such an area forever).

``plan`` goes beyond the report: it takes the step that minimises the expected route on the graph,
one brick carried at a time. While some area is unexplored, an expectimax search weighs every
count (0-3, each as likely) that each unexplored area may hold
(:mod:`legocli.planning.explore_search`); once every area is explored, the exact optimum
order of the known work (:mod:`legocli.planning.order_search`). The decision is redone after
every step. (Measured with ``benchmarks/bench_routes.py``: planning as if unvisited areas were
empty is worse than greedy, because it explores late and then has to come back; planning for one
expected brick of unknown class in each, the model before this one, is better than greedy, and the
expectimax better still.)

:func:`oracle_route_length_m` is the optimum given the true bricks of every area (scoring only).

Route lengths here are graph costs: the sum of the edge weights ``round(100 * distance)`` of the
node paths, divided by 100, in metres. They do not depend on the robot's pose or on the stop
circles, so strategies and the oracle are compared on one additive measure; the driven polyline
(:attr:`legocli.planning.route.RoutePlan.length_m`) is shorter by the stop radii and longer by
detours, and is what the odometry of a run reports.

A strategy is any callable ``(graph, state, roles) -> Decision``; the contract (:class:`StrategyState`,
:class:`NodeRoles`, :class:`Decision`, :func:`make_decision`, :func:`check_decision`) is defined in
:mod:`legocli.planning.decisions` and importable from here. Users' strategies plug in with
``--strategy FILE.py:NAME`` or ``package.module:NAME`` (:mod:`legocli.mission.strategies`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from functools import lru_cache
from typing import Protocol

import numpy as np

from legocli.errors import PlanningError
from legocli.planning.decisions import (
    ACTIONS,
    Decision,
    NodeRoles,
    StrategyState,
    check_decision,
    check_state,
    make_decision,
)
from legocli.planning.explore_search import UNIFORM_0_TO_3, explore_search
from legocli.planning.graph import Graph, dijkstra
from legocli.planning.order_search import UNREACHABLE, search_order

__all__ = [
    "ACTIONS",
    "MAX_PLAN_BRICKS",
    "STRATEGIES",
    "Decision",
    "NodeRoles",
    "StrategyState",
    "check_decision",
    "decide",
    "distance_matrix",
    "explore_all_bound_cost",
    "greedy_decision",
    "make_decision",
    "oracle_route_cost",
    "oracle_route_length_m",
    "plan_decision",
]

STRATEGIES = ("greedy", "plan")
"""Names accepted by :func:`decide` (the built-in strategies of ``--strategy``)."""
MAX_PLAN_BRICKS = 12
"""Most known bricks the exact search accepts (4 areas with at most 3 each)."""


class HasGraph(Protocol):
    """Anything with a route graph, e.g. :class:`legocli.formats.mapfile.MapSpec`."""

    def graph(self) -> Graph: ...


def greedy_decision(graph: Graph, state: StrategyState, roles: NodeRoles | None = None) -> Decision:
    """The report's Algorithm 1 (section 2.0.3).

    Without a brick: the closest area (Dijkstra cost; ties: lower area number) whose count is
    unknown (``explore``) or at least one (``pick``; the brick whose basket is closest, ties: lower
    class). With a brick: ``deliver`` at its basket, exploring the unvisited areas on the path.
    ``done`` when nothing is carried and every area is known to be empty. Areas that cannot be
    reached from the current node are never chosen.

    Raises:
        PlanningError: for an inconsistent state or an unreachable basket.
    """
    roles = roles or NodeRoles.report_layout()
    check_state(state, graph, roles)
    if state.carried_class is not None:
        return make_decision(
            graph, roles, state, "deliver", roles.basket_node(state.carried_class), state.carried_class
        )
    dist, _ = dijkstra(graph, state.node)
    candidates = [
        a for a in roles.areas if roles.area_node(a) in dist and (state.count(a) is None or state.count(a) > 0)
    ]
    if not candidates:
        return make_decision(graph, roles, state, "done", state.node)
    area = min(candidates, key=lambda a: (dist[roles.area_node(a)], a))
    node = roles.area_node(area)
    if state.count(area) is None:
        return make_decision(graph, roles, state, "explore", node, None)
    from_area, _ = dijkstra(graph, node)
    classes = sorted(set(state.remaining[area]))
    cls = min(classes, key=lambda c: (from_area.get(roles.basket_node(c), UNREACHABLE), c))
    return make_decision(graph, roles, state, "pick", node, cls)


@lru_cache(maxsize=32)
def _distance_matrix_cached(num_nodes: int, edges: tuple[tuple[int, int, int], ...]) -> np.ndarray:
    graph = Graph(num_nodes, edges)
    d = np.full((num_nodes, num_nodes), UNREACHABLE)
    for source in range(num_nodes):
        for node, cost in dijkstra(graph, source)[0].items():
            d[source, node] = cost
    d.setflags(write=False)
    return d


def distance_matrix(graph: Graph) -> np.ndarray:
    """All-pairs shortest path costs (num_nodes, num_nodes) as floats; unreachable pairs are
    :data:`~legocli.planning.order_search.UNREACHABLE` (read-only, cached per graph)."""
    return _distance_matrix_cached(graph.num_nodes, graph.edges)


def _graph_of(map_or_graph: Graph | HasGraph) -> Graph:
    return map_or_graph if isinstance(map_or_graph, Graph) else map_or_graph.graph()


def plan_decision(
    graph: Graph,
    state: StrategyState,
    roles: NodeRoles | None = None,
    count_prior: Sequence[float] = UNIFORM_0_TO_3,
) -> Decision:
    """The first step of the least expected route (see the module docstring).

    While some area is unexplored, :func:`legocli.planning.explore_search.explore_search` weighs
    every count it may hold (``count_prior``); once all are explored, the exact order of the known
    work (:func:`legocli.planning.order_search.search_order`). The caller re-decides after every
    step, so the plan always uses what is known.

    Raises:
        PlanningError: for an inconsistent state or more than :data:`MAX_PLAN_BRICKS` known bricks.
    """
    roles = roles or NodeRoles.report_layout()
    check_state(state, graph, roles)
    d = distance_matrix(graph)
    known = [(a, c) for a in sorted(state.remaining) for c in state.remaining[a]]
    if len(known) > MAX_PLAN_BRICKS:
        raise PlanningError(f"the exact search takes at most {MAX_PLAN_BRICKS} bricks, got {len(known)}")
    reach = d[state.node] < UNREACHABLE
    unvisited = [roles.area_node(a) for a in roles.areas if a not in state.visited and reach[roles.area_node(a)]]
    bricks = [(roles.area_node(a), roles.basket_node(c)) for a, c in known]
    carried = None if state.carried_class is None else roles.basket_node(state.carried_class)
    if unvisited:
        first = explore_search(d, state.node, bricks, unvisited, carried, roles.basket_nodes, count_prior).first
    else:
        first = search_order(d, state.node, bricks, carried_basket=carried).first
    if first is None:
        return make_decision(graph, roles, state, "done", state.node)
    if first.kind == "deliver":
        return make_decision(graph, roles, state, "deliver", carried, state.carried_class)
    if first.kind == "visit":
        return make_decision(graph, roles, state, "explore", first.area_node, None)
    if first.kind != "brick":  # "unknown" steps only ever follow an exploration inside the search
        raise PlanningError(f"the search returned a first step of kind {first.kind!r}")
    area, cls = known[first.brick]
    return make_decision(graph, roles, state, "pick", roles.area_node(area), cls)


def decide(strategy: str, graph: Graph, state: StrategyState, roles: NodeRoles | None = None) -> Decision:
    """The decision of the named strategy (one of :data:`STRATEGIES`).

    Raises:
        PlanningError: for an unknown strategy name or an inconsistent state.
    """
    if strategy == "greedy":
        return greedy_decision(graph, state, roles)
    if strategy == "plan":
        return plan_decision(graph, state, roles)
    raise PlanningError(f"unknown strategy {strategy!r}; expected one of {', '.join(STRATEGIES)}")


def oracle_route_cost(
    map_or_graph: Graph | HasGraph,
    bricks_by_area: Mapping[int, Sequence[int]],
    roles: NodeRoles | None = None,
) -> int:
    """Least graph cost of picking every brick and delivering it, knowing them all (scoring only).

    Starts at the start node with an empty gripper; visits only areas that hold bricks; ends at
    the last basket.

    Args:
        map_or_graph: the map (anything with ``graph()``) or its graph.
        bricks_by_area: area number (1-based) -> classes of its bricks (areas may be missing).
        roles: node layout; the report's when None.

    Raises:
        PlanningError: for more than :data:`MAX_PLAN_BRICKS` bricks or an unknown area or class.
    """
    return _full_knowledge_cost(map_or_graph, bricks_by_area, roles, visit_empty_areas=False)


def _full_knowledge_cost(
    map_or_graph: Graph | HasGraph,
    bricks_by_area: Mapping[int, Sequence[int]],
    roles: NodeRoles | None,
    visit_empty_areas: bool,
) -> int:
    """The exact search from the start knowing every brick, optionally also visiting the empty areas."""
    roles = roles or NodeRoles.report_layout()
    graph = _graph_of(map_or_graph)
    bricks = [(roles.area_node(a), roles.basket_node(c)) for a in sorted(bricks_by_area) for c in bricks_by_area[a]]
    if len(bricks) > MAX_PLAN_BRICKS:
        raise PlanningError(f"the exact search takes at most {MAX_PLAN_BRICKS} bricks, got {len(bricks)}")
    empty = [roles.area_node(a) for a in roles.areas if not bricks_by_area.get(a)] if visit_empty_areas else []
    cost = search_order(distance_matrix(graph), roles.start_node, bricks, empty).cost
    if cost >= UNREACHABLE:
        raise PlanningError("some area, or some brick's basket, cannot be reached from the start")
    return round(cost)


def explore_all_bound_cost(
    map_or_graph: Graph | HasGraph,
    bricks_by_area: Mapping[int, Sequence[int]],
    roles: NodeRoles | None = None,
) -> int:
    """Least graph cost of the work knowing the bricks, but visiting every area (benchmarks only).

    A strategy learns what an area holds only by going there, so it must visit every area, the
    empty ones too, which the oracle skips. This is the oracle's search with a visit of each empty
    area added: no strategy that explores can do better, however it orders its work.

    Raises:
        PlanningError: as :func:`oracle_route_cost`.
    """
    return _full_knowledge_cost(map_or_graph, bricks_by_area, roles, visit_empty_areas=True)


def oracle_route_length_m(
    map_or_graph: Graph | HasGraph,
    bricks_by_area: Mapping[int, Sequence[int]],
    roles: NodeRoles | None = None,
) -> float:
    """:func:`oracle_route_cost` in metres (graph cost / 100)."""
    return oracle_route_cost(map_or_graph, bricks_by_area, roles) / 100.0
