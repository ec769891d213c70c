"""A strategy run on the graph alone: perfect perception and grasping, no simulator.

It follows each :class:`~legocli.planning.strategy.Decision` as the mission loop does (explore the
areas the path passes, then act at the target) and adds up the graph cost of the paths. Used to
compare strategies with the oracle quickly, and to test that a strategy always terminates.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

from legocli.errors import PlanningError
from legocli.planning.graph import Graph
from legocli.planning.strategy import Decision, NodeRoles, StrategyState, check_decision, decide


@dataclass(frozen=True)
class DryRun:
    """Outcome of a dry run.

    Attributes:
        route_cost: graph cost of every path driven (metres = cost / 100).
        decisions: the decisions taken, in order (the final ``done`` included).
        delivered: ``(area, class)`` of each brick delivered, in order.
        explored: areas in the order they were explored.
    """

    route_cost: int
    decisions: tuple
    delivered: tuple[tuple[int, int], ...]
    explored: tuple[int, ...]

    @property
    def route_length_m(self) -> float:
        """Route length in metres (graph cost / 100)."""
        return self.route_cost / 100.0


def dry_run(
    strategy: str | Callable[[Graph, StrategyState, NodeRoles], Decision],
    graph: Graph,
    bricks_by_area: Mapping[int, Sequence[int]],
    roles: NodeRoles | None = None,
    max_decisions: int = 200,
    initial_state: StrategyState | None = None,
) -> DryRun:
    """Run a strategy to the end on a known world.

    Args:
        strategy: a name of :data:`~legocli.planning.strategy.STRATEGIES`, or a strategy callable
            ``(graph, state, roles) -> Decision``; every decision is checked as the mission checks it.
        graph: the map graph.
        bricks_by_area: the true classes in each area (1-based numbers); missing areas are empty.
        roles: node layout; the report's when None.
        max_decisions: guard against a strategy that never finishes.
        initial_state: where to begin (e.g. with every area already explored); by default at the
            start node, nothing known, nothing carried.

    Raises:
        PlanningError: when the strategy does not finish within ``max_decisions`` decisions, or
            asks for something impossible (see :func:`~legocli.planning.strategy.check_decision`).
    """
    roles = roles or NodeRoles.report_layout()
    state = initial_state or StrategyState(node=roles.start_node)
    cost = 0
    decisions = []
    delivered: list[tuple[int, int]] = []
    explored: list[int] = []
    carried_from: int | None = None
    for _ in range(max_decisions):
        decision = decide(strategy, graph, state, roles) if isinstance(strategy, str) else strategy(graph, state, roles)
        check_decision(graph, roles, state, decision)
        decisions.append(decision)
        if decision.action == "done":
            return DryRun(cost, tuple(decisions), tuple(delivered), tuple(explored))
        cost += decision.path_cost
        for area in decision.explore:
            state = state.explored(area, bricks_by_area.get(area, ()))
            explored.append(area)
        state = state.moved_to(decision.target)
        if decision.action == "pick":
            state = state.picked(decision.area, decision.brick_class)
            carried_from = decision.area
        elif decision.action == "deliver":
            delivered.append((carried_from, decision.brick_class))
            state = state.delivered()
    raise PlanningError(f"strategy {strategy!r} did not finish within {max_decisions} decisions")
