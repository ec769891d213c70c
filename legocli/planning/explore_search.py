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

A brick of an area that is only explored in the plan has a class not yet seen. Its basket is the
virtual node ``R`` whose distance to every node is the mean over the baskets: the expected length
of that delivery when every class is as likely. (A prototype that branched over the eleven
baskets instead, at each such pick, measured worse on the shipped map, 1.181 against 1.160 times
the oracle over 300 worlds, and five times slower.)

The value of a state is the least expected graph cost of all the remaining work, found by
recursion with memoisation over ``(node, known bricks left, what each unexplored area is known to
hold, carried basket)``. With the four areas of the assignment this is a few thousand states per
decision, milliseconds to a few tenths of a second in pure Python. Once every area is explored
there is nothing left to weigh; :func:`legocli.planning.order_search.search_order` then gives the
exact optimum much faster, and :mod:`legocli.planning.strategy` uses it.

Measured with ``benchmarks/bench_routes.py`` (1000 random worlds per map), the mean of route over
oracle against planning for one expected brick in each unexplored area: shipped map 1.147 (was
1.158), ring 1.131 (1.136), corridor 1.053 (1.065), cluster 1.054 (1.060).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cache

import numpy as np

from legocli.planning.order_search import UNREACHABLE, SearchResult, Task

UNIFORM_0_TO_3 = (0.25, 0.25, 0.25, 0.25)
"""Probability of 0, 1, 2 and 3 bricks in an area: the assignment's rule (report section 2.0.3)."""

_NOT_EXPLORED = -1
_NOTHING = -1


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
        basket_nodes: every basket node (where a brick of a class not yet seen may go).
        count_prior: probability of each brick count ``0 .. len - 1`` in an unexplored area.

    Returns:
        The expected cost (graph weight units) and the first step: ``deliver``, ``brick`` (pick
        the known brick ``brick`` at its area) or ``visit`` (drive to ``area_node`` and explore
        it, with the carried brick, if any, still in the gripper); ``first`` is None when there
        is nothing left to do.
    """
    num_nodes = int(d.shape[0])
    virtual = num_nodes
    d = np.minimum(np.asarray(d, dtype=float), UNREACHABLE)
    to_virtual = d[list(basket_nodes)].mean(axis=0) if len(basket_nodes) else np.zeros(num_nodes)
    dist = np.zeros((num_nodes + 1, num_nodes + 1))
    dist[:num_nodes, :num_nodes] = d
    dist[virtual, :num_nodes] = to_virtual
    dist[:num_nodes, virtual] = to_virtual
    cost = dist.tolist()  # plain floats: the recursion indexes them millions of times
    areas = list(unexplored)
    counts = [(c, float(p)) for c, p in enumerate(count_prior) if p > 0]

    def steps(at: int, left: int, status: tuple[int, ...], carry: int):
        """(cost of the drive, step, node reached, bricks left, status, area looked at, carried)."""
        if carry != _NOTHING:
            yield cost[at][carry], Task("deliver", None, None), carry, left, status, None, _NOTHING
            for i, area in enumerate(areas):
                if status[i] == _NOT_EXPLORED:
                    yield cost[at][area], Task("visit", None, area), area, left, status, i, carry
            return
        for j, (area, basket) in enumerate(bricks):
            if left >> j & 1:
                yield cost[at][area], Task("brick", j, None), area, left & ~(1 << j), status, None, basket
        for i, area in enumerate(areas):
            if status[i] == _NOT_EXPLORED:
                yield cost[at][area], Task("visit", None, area), area, left, status, i, _NOTHING
            elif status[i] > 0:
                fewer = status[:i] + (status[i] - 1,) + status[i + 1 :]
                yield cost[at][area], Task("unknown", None, area), area, left, fewer, None, virtual

    def expected(drive: float, at: int, left: int, status: tuple[int, ...], looked: int | None, carry: int) -> float:
        if looked is None:
            return drive + value(at, left, status, carry)
        before, after = status[:looked], status[looked + 1 :]
        return drive + sum(p * value(at, left, before + (c,) + after, carry) for c, p in counts)

    @cache
    def value(at: int, left: int, status: tuple[int, ...], carry: int) -> float:
        best = None
        # Values are never negative, so once a drive alone costs more than the best, stop.
        for drive, _, *rest in sorted(steps(at, left, status, carry), key=lambda s: s[0]):
            if best is not None and drive >= best:
                break
            v = expected(drive, *rest)
            if best is None or v < best:
                best = v
        return 0.0 if best is None else best

    carry = _NOTHING if carried_basket is None else carried_basket
    start = (node, (1 << len(bricks)) - 1, (_NOT_EXPLORED,) * len(areas), carry)
    result = SearchResult(0.0, None)
    for drive, task, *rest in steps(*start):
        v = expected(drive, *rest)
        if result.first is None or v < result.cost:  # strict: the first step listed wins ties
            result = SearchResult(v, task)
    return result
