"""The contract between the mission and a route strategy: what the robot knows, what it may decide.

A strategy is any callable ``strategy(graph, state, roles) -> Decision``:

* ``graph`` (:class:`~legocli.planning.graph.Graph`): the map's route graph, nodes numbered as in
  map.txt, edge weights ``round(100 * distance)``;
* ``state`` (:class:`StrategyState`): the node the robot is at, the areas explored, the classes of
  the bricks known to be left in each, the class of the brick carried;
* ``roles`` (:class:`NodeRoles`): which node is the start, each area, each basket.

It returns a :class:`Decision`, best built with :func:`make_decision`, which fills in the path
(the shortest one), the unvisited areas on it (explored on the way) and its cost, and checks the
decision. The mission checks every decision again (:func:`check_decision`) and re-decides after
every step; a decision that is invalid, or that changes nothing, ends the mission with a
:class:`~legocli.errors.PlanningError` recorded as its failure.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from legocli.errors import PlanningError
from legocli.planning.graph import Graph, path_weight, shortest_path

ACTIONS = ("explore", "pick", "deliver", "done")
"""What a :class:`Decision` asks for at its target."""


@dataclass(frozen=True)
class NodeRoles:
    """Which graph node is the start, each area and each basket.

    Attributes:
        start_node: node of the start position.
        area_nodes: node of area ``k`` (1-based) at index ``k - 1``.
        basket_nodes: node of the basket of class ``c`` at index ``c``.
    """

    start_node: int
    area_nodes: tuple[int, ...]
    basket_nodes: tuple[int, ...]

    @classmethod
    def report_layout(cls, num_areas: int = 4, num_classes: int = 11) -> NodeRoles:
        """The map.txt layout: start 0, areas 1..num_areas, then one basket per class."""
        return cls(0, tuple(range(1, num_areas + 1)), tuple(range(num_areas + 1, num_areas + 1 + num_classes)))

    @property
    def areas(self) -> tuple[int, ...]:
        """Area numbers, 1-based."""
        return tuple(range(1, len(self.area_nodes) + 1))

    def area_node(self, area: int) -> int:
        """Node of area ``area`` (1-based)."""
        if not 1 <= area <= len(self.area_nodes):
            raise PlanningError(f"area must be 1-{len(self.area_nodes)}, got {area}")
        return self.area_nodes[area - 1]

    def area_of_node(self, node: int) -> int | None:
        """Area number of a node, or None when the node is not an area."""
        return self.area_nodes.index(node) + 1 if node in self.area_nodes else None

    def basket_node(self, brick_class: int) -> int:
        """Node of the basket of class ``brick_class``."""
        if not 0 <= brick_class < len(self.basket_nodes):
            raise PlanningError(f"brick class must be 0-{len(self.basket_nodes) - 1}, got {brick_class!r}")
        return self.basket_nodes[brick_class]


@dataclass(frozen=True)
class StrategyState:
    """What the robot knows when it decides.

    Attributes:
        node: graph node the robot is at (the last node it stopped at).
        visited: areas (1-based numbers) explored so far.
        remaining: for each visited area, the classes of the bricks seen there and not yet picked;
            a visited area missing from the mapping has none left.
        carried_class: class of the brick in the gripper, or None.
    """

    node: int
    visited: frozenset[int] = frozenset()
    remaining: Mapping[int, tuple[int, ...]] = field(default_factory=dict)
    carried_class: int | None = None

    def count(self, area: int) -> int | None:
        """Bricks known to be left in an area, or None when it has not been explored."""
        if area not in self.visited:
            return None
        return len(self.remaining.get(area, ()))

    def moved_to(self, node: int) -> StrategyState:
        """The state after the robot stopped at ``node``."""
        return dataclasses.replace(self, node=node)

    def explored(self, area: int, classes: Sequence[int]) -> StrategyState:
        """The state after exploring ``area`` and seeing bricks of ``classes`` there."""
        remaining = dict(self.remaining)
        remaining[area] = tuple(sorted(int(c) for c in classes))
        return dataclasses.replace(self, visited=self.visited | {area}, remaining=remaining)

    def picked(self, area: int, brick_class: int) -> StrategyState:
        """The state after picking a brick of ``brick_class`` in ``area``.

        Raises:
            PlanningError: when the gripper is not empty or no such brick is known there.
        """
        if self.carried_class is not None:
            raise PlanningError(f"cannot pick: already carrying a brick of class {self.carried_class}")
        left = list(self.remaining.get(area, ()))
        if brick_class not in left:
            raise PlanningError(f"no brick of class {brick_class} is known in area {area}")
        left.remove(brick_class)
        remaining = dict(self.remaining)
        remaining[area] = tuple(left)
        return dataclasses.replace(self, remaining=remaining, carried_class=int(brick_class))

    def delivered(self) -> StrategyState:
        """The state after dropping the carried brick in its basket."""
        return dataclasses.replace(self, carried_class=None)

    def gave_up(self, area: int, brick_class: int) -> StrategyState:
        """The state after giving up on a brick (e.g. a failed grasp): it is no longer counted."""
        left = list(self.remaining.get(area, ()))
        if brick_class in left:
            left.remove(brick_class)
        remaining = dict(self.remaining)
        remaining[area] = tuple(left)
        return dataclasses.replace(self, remaining=remaining)


@dataclass(frozen=True)
class Decision:
    """Where to go next and what to do there.

    Attributes:
        action: one of :data:`ACTIONS`. ``explore``: look at the target area; ``pick``: pick a brick
            of ``brick_class`` at the target area; ``deliver``: drop the carried brick at the target
            basket; ``done``: nothing left to do (target is the current node, path has one node).
        target: the node to go to.
        path: graph nodes from the current node to the target, both included.
        explore: unvisited areas (numbers) on the path, in path order, to explore when passing them
            (the target too when the action is ``explore``).
        area: area number of the target, or None when it is not an area.
        brick_class: the class to pick (``pick``) or the one carried (``deliver``), else None.
        path_cost: graph cost of ``path`` (sum of weights; metres = cost / 100).
    """

    action: str
    target: int
    path: tuple[int, ...]
    explore: tuple[int, ...]
    area: int | None
    brick_class: int | None
    path_cost: int


def check_state(state: StrategyState, graph: Graph, roles: NodeRoles) -> None:
    """Refuse a state that does not fit the graph and its roles.

    Raises:
        PlanningError: for a node outside the graph, an unknown area or class, or bricks listed for
            an area not explored.
    """
    if not 0 <= state.node < graph.num_nodes:
        raise PlanningError(f"node {state.node!r} is not in the graph")
    for area in set(state.visited) | set(state.remaining):
        roles.area_node(area)
    for area, classes in state.remaining.items():
        for c in classes:
            roles.basket_node(c)
        if classes and area not in state.visited:
            raise PlanningError(f"bricks are listed for area {area}, which has not been explored")
    if state.carried_class is not None:
        # An unknown class must never point to a basket that does not exist (the original's bug).
        roles.basket_node(state.carried_class)


def _unvisited_on(path: Sequence[int], roles: NodeRoles, state: StrategyState) -> tuple[int, ...]:
    explore: list[int] = []
    for node in path:
        area = roles.area_of_node(node)
        if area is not None and area not in state.visited and area not in explore:
            explore.append(area)
    return tuple(explore)


def make_decision(
    graph: Graph,
    roles: NodeRoles,
    state: StrategyState,
    action: str,
    target: int,
    brick_class: int | None = None,
) -> Decision:
    """A valid decision: do ``action`` at node ``target``, going there by the shortest path.

    The path runs from the current node to ``target``; ``explore`` lists the unvisited areas on it
    in path order (the target's too); the cost is the path's graph cost.

    Args:
        graph: the route graph.
        roles: which node is what.
        state: what the robot knows now.
        action: one of :data:`ACTIONS`. ``explore``: an unvisited area's node; ``pick``: the node of
            an explored area where a brick of ``brick_class`` is known; ``deliver``: the basket
            node of the carried brick's class (``brick_class`` that class, or None for it);
            ``done``: the current node (``state.node``).
        target: the node to go to.
        brick_class: the class to pick (``pick``) or the one carried (``deliver``), else None.

    Raises:
        PlanningError: when the decision would not be valid (see :func:`check_decision`).
    """
    if action == "deliver" and brick_class is None:
        brick_class = state.carried_class
    if not _is_node(target, graph):
        raise PlanningError(f"{action}: target {target!r} is not a node of the graph (0..{graph.num_nodes - 1})")
    if action == "done":
        path: tuple[int, ...] = (int(target),)
    else:
        path = tuple(shortest_path(graph, state.node, int(target)))
    decision = Decision(
        action,
        int(target),
        path,
        () if action == "done" else _unvisited_on(path, roles, state),
        roles.area_of_node(target),
        brick_class,
        path_weight(graph, path),
    )
    check_decision(graph, roles, state, decision)
    return decision


def _is_node(value: object, graph: Graph) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and 0 <= value < graph.num_nodes


def check_decision(graph: Graph, roles: NodeRoles, state: StrategyState, decision: object) -> None:
    """Refuse a decision the mission cannot follow, or that would make no progress.

    Raises:
        PlanningError: saying what is wrong: not a :class:`Decision`; an unknown action or node; a
            path that does not run from the current node to the target along edges of the graph,
            or a cost or ``explore`` list that is not the path's; exploring an area explored
            already; picking from an area not explored, a class not known there, or with a brick
            in the gripper; delivering with nothing carried, or to another basket than the
            carried class's; ``done`` away from the current node.
    """
    if not isinstance(decision, Decision):
        raise PlanningError(f"expected a Decision, got {type(decision).__name__} {decision!r}"[:200])
    d = decision
    if d.action not in ACTIONS:
        raise PlanningError(f"unknown action {d.action!r}; expected one of {', '.join(ACTIONS)}")
    if not _is_node(d.target, graph):
        raise PlanningError(f"{d.action}: target {d.target!r} is not a node of the graph (0..{graph.num_nodes - 1})")
    if d.action == "done" and (d.target != state.node or d.brick_class is not None):
        raise PlanningError(f"done: target must be the current node {state.node}, with no brick class")
    path = tuple(d.path)
    if not path or any(not _is_node(n, graph) for n in path):
        raise PlanningError(f"{d.action}: path {path!r} holds a node that is not in the graph")
    if path[0] != state.node or path[-1] != d.target:
        raise PlanningError(f"{d.action}: path {list(path)} must run from node {state.node} to the target {d.target}")
    cost = path_weight(graph, path)  # PlanningError when two nodes are not joined by an edge
    if d.path_cost != cost:
        raise PlanningError(f"{d.action}: path cost {d.path_cost!r} is not the path's {cost}")
    expected = () if d.action == "done" else _unvisited_on(path, roles, state)
    if tuple(d.explore) != expected:
        raise PlanningError(
            f"{d.action}: explore {list(d.explore)} must list the unvisited areas on the path, {list(expected)}"
        )
    area = roles.area_of_node(d.target)
    if d.area != area:
        raise PlanningError(f"{d.action}: area {d.area!r} is not the target's ({area})")
    if d.action == "explore":
        if area is None:
            raise PlanningError(f"explore: target node {d.target} is not an area")
        if area in state.visited:
            raise PlanningError(f"explore: area {area} is explored already (no progress)")
    elif d.action == "pick":
        if area is None:
            raise PlanningError(f"pick: target node {d.target} is not an area")
        if area not in state.visited:
            raise PlanningError(f"pick: area {area} has not been explored")
        if state.carried_class is not None:
            raise PlanningError(f"pick: already carrying a brick of class {state.carried_class}")
        if d.brick_class not in state.remaining.get(area, ()):
            raise PlanningError(f"pick: no brick of class {d.brick_class!r} is known in area {area}")
    elif d.action == "deliver":
        if state.carried_class is None:
            raise PlanningError("deliver: no brick is carried")
        basket = roles.basket_node(state.carried_class)
        if d.brick_class != state.carried_class or d.target != basket:
            raise PlanningError(
                f"deliver: the carried brick of class {state.carried_class} goes to its basket, node {basket}"
            )
