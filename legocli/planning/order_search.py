"""Exact search of the order of pick-ups, deliveries and explorations on the map graph.

The work is a set of tasks, each done from the robot's current node and ending at a known node:

* a known brick: go to its area, pick it, go to its basket (optionally exploring one unvisited
  area between the pick and the drop, since the gripper holds only one brick at a time);
* an unvisited area: go there and explore it.

The least total cost is a dynamic programme over subsets of tasks (Held and Karp, "A dynamic
programming approach to sequencing problems", J. SIAM 10, 1962): ``J[mask, loc]`` is the least
cost of the tasks in ``mask`` from node ``loc``; a task may run when its bits are all in ``mask``.
O(2^B * T * V) for B task bits, T task variants and V nodes; at most 12 known bricks (16 bits with
four areas to visit) keep it to milliseconds. The result is the exact optimum when everything is
known; what unexplored areas may hold is weighed by :mod:`legocli.planning.explore_search`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

UNREACHABLE = float(np.iinfo(np.int64).max // 4)
"""Cost standing for "cannot be reached" (finite, so sums stay ordered)."""


@dataclass(frozen=True)
class Task:
    """One step of the search.

    Attributes:
        kind: ``brick`` (a known brick), ``visit`` (explore an area), ``deliver`` (drop the
            carried brick), ``unknown`` (in :mod:`~legocli.planning.explore_search`: pick a
            brick of an area explored earlier in the plan, of a class not seen yet).
        brick: index of the known brick (``brick``), else None.
        area_node: the area explored or visited (``visit``, ``unknown``, a ``brick`` via an
            area), else None.
    """

    kind: str
    brick: int | None
    area_node: int | None


@dataclass(frozen=True)
class SearchResult:
    """Least cost and the first step of an optimal order.

    Attributes:
        cost: least total cost (graph weight units; an expectation in
            :mod:`~legocli.planning.explore_search`).
        first: the first task, or None when there is nothing to do.
    """

    cost: float
    first: Task | None


def search_order(
    d: np.ndarray,
    node: int,
    bricks: Sequence[tuple[int, int]],
    unvisited: Sequence[int] = (),
    carried_basket: int | None = None,
) -> SearchResult:
    """The least-cost order of all the work from ``node``.

    Args:
        d: all-pairs shortest path costs (V, V); unreachable pairs at least :data:`UNREACHABLE`.
        node: the robot's node.
        bricks: ``(area node, basket node)`` of each known brick still to pick and deliver.
        unvisited: nodes of the areas still to explore.
        carried_basket: basket node of the brick in the gripper (delivered before any pick), or None.

    Returns:
        The optimum and its first task. With a brick carried, the first task is ``deliver`` or a
        ``visit`` of an area on the way to its basket.
    """
    d = np.minimum(np.asarray(d, dtype=float), UNREACHABLE)
    num_nodes = d.shape[0]
    n, m = len(bricks), len(unvisited)
    brick_bit = [1 << j for j in range(n)]
    visit_bit = [1 << (n + i) for i in range(m)]
    num_bits = n + m

    tasks: list[Task] = []
    bits: list[int] = []
    ends: list[int] = []
    costs: list[np.ndarray] = []

    def add(task: Task, task_bits: int, end: int, cost: np.ndarray) -> None:
        tasks.append(task)
        bits.append(task_bits)
        ends.append(end)
        costs.append(cost)

    for j, (area, basket) in enumerate(bricks):
        add(Task("brick", j, None), brick_bit[j], basket, d[:, area] + d[area, basket])
        for i, u in enumerate(unvisited):
            cost = d[:, area] + d[area, u] + d[u, basket]
            add(Task("brick", j, u), brick_bit[j] | visit_bit[i], basket, cost)
    for i, u in enumerate(unvisited):
        add(Task("visit", None, u), visit_bit[i], u, d[:, u].copy())

    full = (1 << num_bits) - 1
    J = np.zeros((full + 1, num_nodes))
    if tasks:
        bits_a = np.array(bits, dtype=np.int64)
        ends_a = np.array(ends, dtype=np.int64)
        cost_a = np.minimum(np.stack(costs), UNREACHABLE)
        for mask in range(1, full + 1):
            sel = np.flatnonzero((bits_a & mask) == bits_a)
            rest = J[mask ^ bits_a[sel], ends_a[sel]]
            J[mask] = np.minimum((cost_a[sel] + rest[:, None]).min(axis=0), UNREACHABLE)

    if carried_basket is not None:
        best = SearchResult(float(d[node, carried_basket] + J[full, carried_basket]), Task("deliver", None, None))
        for i, u in enumerate(unvisited):
            cost = float(d[node, u] + d[u, carried_basket] + J[full ^ visit_bit[i], carried_basket])
            if cost < best.cost:  # strict: direct delivery wins ties
                best = SearchResult(cost, Task("visit", None, u))
        return best
    best = SearchResult(0.0, None)
    for k, task in enumerate(tasks):
        cost = float(costs[k][node] + J[full ^ bits[k], ends[k]])
        if best.first is None or cost < best.cost:
            best = SearchResult(cost, task)
    return best
