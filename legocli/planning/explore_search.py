"""Expectimax over what the unexplored areas hold: the next step that minimises the expected route.

Before every area is explored the robot does not know how many bricks an unexplored area holds,
only the assignment's rule: 0 to 3, each as likely (``count_prior``). This search weighs every
outcome of every exploration instead of planning for one guessed world:

* a **decision** node picks the next step from what is known: pick a known brick, drive to an
  unexplored area and look at it, pick a brick of an area explored earlier in the plan
  (``unknown``), or, with a brick in the gripper, deliver it or first explore an unexplored area;
* a **chance** node follows every step that looks at an unexplored area: each possible count,
  weighted by ``count_prior``, each area independently.

The mission also explores the unvisited areas its path passes through. The search does not need
to model that: stopping at an area on a shortest path costs nothing extra, so "stop and look on
the way" is already among the steps it weighs, at the same price.

A brick of an area that is only explored in the plan has a class not yet known. Its basket is the
virtual node ``R`` whose distance to every node is the mean over the baskets: the expected length
of that delivery when every class is as likely (classes are drawn with replacement). A variant
that branched over the eleven baskets instead, at each such pick, measured worse on the shipped
map: 1.181 against 1.160 times the oracle over the same 300 worlds, and five times slower.

The value of a state is the least expected graph cost of all the remaining work, found by
recursion with memoisation over the state ``(node, known bricks left as a bitmask, per unexplored
area NOT_EXPLORED or the unseen-class bricks left there, carried basket)``. With the four areas of
the assignment that is about 5 000 states at the start of a mission and up to about 30 000 (nine
known bricks, one area unexplored), at most a few tenths of a second in pure Python. (Cutting a
branch whose first drive alone costs more than the best found does not help: shortest-path
distances obey the triangle inequality, so that would only happen on a tie.) Once every area is
explored there is nothing left to weigh: :func:`legocli.planning.order_search.search_order` then
gives the exact optimum much faster, and :mod:`legocli.planning.strategy` uses it.

Measured with ``benchmarks/bench_routes.py`` (seeds 0-999 per map), the mean of route over oracle
against the model this replaced (one expected brick of unknown class in each unexplored area):
shipped map 1.147 (was 1.158), ring 1.131 (1.136), corridor 1.053 (1.065), cluster 1.055 (1.060).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cache
from typing import NamedTuple

import numpy as np

from legocli.planning.order_search import UNREACHABLE, SearchResult, Task

UNIFORM_0_TO_3 = (0.25, 0.25, 0.25, 0.25)
"""Probability of 0, 1, 2 and 3 bricks in an area: the assignment's rule (report section 2.0.3)."""

NOT_EXPLORED = -1
"""In a search state, an unexplored area's entry; an explored one holds its unseen-class bricks left."""
EMPTY_GRIPPER = -2
"""In a search state, the carried basket when nothing is carried."""
TIE_TOLERANCE = 1e-9
"""Relative margin by which a later first step must be cheaper to win: equal routes summed in a
different order differ in the last bits, and a different numpy build must not flip the choice."""


class _Step(NamedTuple):
    """One step from a search state and the state it leads to."""

    drive: float  # graph cost of driving to the step's node
    task: Task
    node: int  # where the step ends
    left: int  # bit j set: known brick j still to pick
    status: tuple[int, ...]  # per unexplored area: NOT_EXPLORED, or unseen-class bricks left there
    looked_at: int | None  # index of the area this step explores (a chance node follows), or None
    carry: int  # basket node of the brick in the gripper (the virtual basket too), or EMPTY_GRIPPER


def explore_search(
    d: np.ndarray,
    node: int,
    bricks: Sequence[tuple[int, int]],
    unexplored: Sequence[int],
    carried_basket: int | None,
    basket_nodes: Sequence[int],
    count_prior: Sequence[float] = UNIFORM_0_TO_3,
) -> SearchResult:
    """The first step of the policy with the least expected route, and that expectation.

    Args:
        d: all-pairs shortest path costs (V, V); unreachable pairs at least :data:`UNREACHABLE`.
        node: the robot's node.
        bricks: ``(area node, basket node)`` of each known brick still to pick and deliver.
        unexplored: nodes of the areas not explored yet (reachable ones).
        carried_basket: basket node of the brick in the gripper, or None.
        basket_nodes: every basket node (where a brick of a class not yet known may go).
        count_prior: probability of each brick count ``0 .. len - 1`` in an unexplored area.

    Returns:
        The expected cost (graph weight units) and the first step: ``deliver``, ``brick`` (pick
        the known brick ``brick`` at its area) or ``visit`` (drive to ``area_node`` and explore
        it, with the carried brick, if any, still in the gripper); ``first`` is None when there
        is nothing left to do. Steps are listed deliver, known bricks, then areas, each in the
        order given; of equal routes (within :data:`TIE_TOLERANCE`) the first listed wins.
    """
    num_nodes = int(d.shape[0])
    virtual = num_nodes
    d = np.minimum(np.asarray(d, dtype=float), UNREACHABLE)
    to_virtual = d[list(basket_nodes)].mean(axis=0) if len(basket_nodes) else np.zeros(num_nodes)
    dist = np.zeros((num_nodes + 1, num_nodes + 1))
    dist[:num_nodes, :num_nodes] = d
    dist[virtual, :num_nodes] = to_virtual
    dist[:num_nodes, virtual] = to_virtual
    cost = dist.tolist()  # plain floats: the recursion indexes them hundreds of thousands of times
    areas = list(unexplored)
    counts = [(c, float(p)) for c, p in enumerate(count_prior) if p > 0]

    def steps(at: int, left: int, status: tuple[int, ...], carry: int):
        if carry != EMPTY_GRIPPER:
            yield _Step(cost[at][carry], Task("deliver", None, None), carry, left, status, None, EMPTY_GRIPPER)
            for i, area in enumerate(areas):
                if status[i] == NOT_EXPLORED:
                    yield _Step(cost[at][area], Task("visit", None, area), area, left, status, i, carry)
            return
        for j, (area, basket) in enumerate(bricks):
            if left >> j & 1:
                yield _Step(cost[at][area], Task("brick", j, None), area, left & ~(1 << j), status, None, basket)
        for i, area in enumerate(areas):
            if status[i] == NOT_EXPLORED:
                yield _Step(cost[at][area], Task("visit", None, area), area, left, status, i, EMPTY_GRIPPER)
            elif status[i] > 0:
                fewer = status[:i] + (status[i] - 1,) + status[i + 1 :]
                yield _Step(cost[at][area], Task("unknown", None, area), area, left, fewer, None, virtual)

    def expected(step: _Step) -> float:
        """The step's drive plus the expected value of what follows (a chance node if it explores)."""
        if step.looked_at is None:
            return step.drive + value(step.node, step.left, step.status, step.carry)
        before, after = step.status[: step.looked_at], step.status[step.looked_at + 1 :]
        return step.drive + sum(p * value(step.node, step.left, before + (c,) + after, step.carry) for c, p in counts)

    @cache
    def value(at: int, left: int, status: tuple[int, ...], carry: int) -> float:
        """Least expected cost of all the remaining work from this state (0 when there is none)."""
        return min((expected(step) for step in steps(at, left, status, carry)), default=0.0)

    carry = EMPTY_GRIPPER if carried_basket is None else carried_basket
    result = SearchResult(0.0, None)
    for step in steps(node, (1 << len(bricks)) - 1, (NOT_EXPLORED,) * len(areas), carry):
        v = expected(step)
        if result.first is None or v < result.cost - TIE_TOLERANCE * max(1.0, result.cost):
            result = SearchResult(v, step.task)
    return result
