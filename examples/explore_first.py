"""A route strategy of your own, for assignment 3: explore every area first, then fetch bricks.

Run it with::

    legocli run --assignment 3 --strategy examples/explore_first.py:explore_first
    legocli sweep --assignment 3 --seeds 10 --strategy examples/explore_first.py:explore_first

It is written only against the documented contract (README, "Your own strategy"): a callable
``(graph, state, roles) -> Decision`` that builds its decision with ``make_decision``. Without a
brick in the gripper it goes to the nearest unexplored area (graph cost); once every area it can
reach is explored, it fetches the brick with the shortest trip there and on to its basket; with a
brick, it delivers it. The mission explores every unexplored area a path passes on its own.
"""

from __future__ import annotations

from legocli.planning.graph import Graph, dijkstra
from legocli.planning.strategy import Decision, NodeRoles, StrategyState, make_decision


def explore_first(graph: Graph, state: StrategyState, roles: NodeRoles) -> Decision:
    """The next step: deliver what is carried, else explore the nearest unexplored area, else
    pick the brick with the cheapest round trip; ``done`` when nothing is left."""
    if state.carried_class is not None:
        basket = roles.basket_node(state.carried_class)
        return make_decision(graph, roles, state, "deliver", basket, state.carried_class)
    cost_from_here, _ = dijkstra(graph, state.node)  # node -> graph cost, reachable nodes only
    unexplored = [a for a in roles.areas if a not in state.visited and roles.area_node(a) in cost_from_here]
    if unexplored:
        nearest = min(unexplored, key=lambda a: (cost_from_here[roles.area_node(a)], a))
        return make_decision(graph, roles, state, "explore", roles.area_node(nearest))
    trips = []
    for area, classes in sorted(state.remaining.items()):
        area_node = roles.area_node(area)
        if area_node not in cost_from_here:
            continue
        cost_from_area, _ = dijkstra(graph, area_node)
        for brick_class in sorted(set(classes)):
            basket = roles.basket_node(brick_class)
            if basket in cost_from_area:
                trips.append((cost_from_here[area_node] + cost_from_area[basket], area, brick_class))
    if not trips:
        return make_decision(graph, roles, state, "done", state.node)
    _, area, brick_class = min(trips)
    return make_decision(graph, roles, state, "pick", roles.area_node(area), brick_class)
