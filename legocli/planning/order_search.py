"""Exact search of the order of pick-ups, deliveries and explorations on the map graph.

The work is a set of tasks, each done from the robot's current node and ending at a known node:

* a known brick: go to its area, pick it, go to its basket (optionally exploring one unvisited
  area between the pick and the drop, since the gripper holds only one brick at a time);
* an unvisited area: go there and explore it; when ``expect_unknown`` is set, it also holds one
  expected brick of unknown class, picked on the first visit or on a later one. Its basket is
  unknown, so that task ends at a virtual node ``R`` whose distance to every node is the mean
  over the baskets (the expected cost of the next move when the class is uniform).

The least total cost is a dynamic programme over subsets of tasks (Held and Karp, "A dynamic
programming approach to sequencing problems", J. SIAM 10, 1962): ``J[mask, loc]`` is the least
cost of the tasks in ``mask`` from node ``loc``; a task may run when its bits are all in ``mask``
and its prerequisites are not. O(2^B * T * V) for B task bits, T task variants and V nodes; at
most 12 known bricks (16 bits with four unexplored areas) keep it to milliseconds.
Without unvisited areas the result is the exact optimum of the full-knowledge problem.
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
        kind: ``brick`` (a known brick), ``visit`` (explore an area), ``visit_unknown`` (explore
            an area and take its expected brick), ``unknown`` (take an explored area's expected
            brick later), ``deliver`` (drop the carried brick).
        brick: index of the known brick (``brick``), else None.
        area_node: the area explored or visited (``visit*``, ``unknown``, a ``brick`` via an
            area), else None.
    """

    kind: str
    brick: int | None
    area_node: int | None


@dataclass(frozen=True)
class SearchResult:
    """Least cost and the first step of an optimal order.

    Attributes:
        cost: least total cost (graph weight units; an expectation when unknown bricks are modelled).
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
    basket_nodes: Sequence[int] = (),
    expect_unknown: bool = False,
) -> SearchResult:
    """The least-cost order of all the work from ``node``.

    Args:
        d: all-pairs shortest path costs (V, V); unreachable pairs at least :data:`UNREACHABLE`.
        node: the robot's node.
        bricks: ``(area node, basket node)`` of each known brick still to pick and deliver.
        unvisited: nodes of the areas still to explore.
        carried_basket: basket node of the brick in the gripper (delivered before any pick), or None.
        basket_nodes: every basket node (the classes an unknown brick may have); needed when
            ``expect_unknown``.
        expect_unknown: model one brick of unknown class in each unvisited area.

    Returns:
        The optimum and its first task. With a brick carried, the first task is ``deliver`` or a
        ``visit`` of an area on the way to its basket.
    """
    d = np.minimum(np.asarray(d, dtype=float), UNREACHABLE)
    num_nodes = d.shape[0]
    virtual = num_nodes
    # Rows of the extended matrix are where a task starts; the virtual row is the mean basket.
    d_from = np.vstack([d, d[list(basket_nodes)].mean(axis=0) if len(basket_nodes) else np.full(num_nodes, 0.0)])
    n, m = len(bricks), len(unvisited)
    brick_bit = [1 << j for j in range(n)]
    visit_bit = [1 << (n + i) for i in range(m)]
    unknown_bit = [1 << (n + m + i) for i in range(m)] if expect_unknown else []
    num_bits = n + m + len(unknown_bit)

    tasks: list[Task] = []
    bits: list[int] = []
    requires: list[int] = []
    ends: list[int] = []
    costs: list[np.ndarray] = []

    def add(task: Task, task_bits: int, require: int, end: int, cost: np.ndarray) -> None:
        tasks.append(task)
        bits.append(task_bits)
        requires.append(require)
        ends.append(end)
        costs.append(cost)

    for j, (area, basket) in enumerate(bricks):
        add(Task("brick", j, None), brick_bit[j], 0, basket, d_from[:, area] + d[area, basket])
        for i, u in enumerate(unvisited):
            cost = d_from[:, area] + d[area, u] + d[u, basket]
            add(Task("brick", j, u), brick_bit[j] | visit_bit[i], 0, basket, cost)
    for i, u in enumerate(unvisited):
        add(Task("visit", None, u), visit_bit[i], 0, u, d_from[:, u].copy())
        if expect_unknown:
            to_basket = float(d[u, list(basket_nodes)].mean())
            add(Task("visit_unknown", None, u), visit_bit[i] | unknown_bit[i], 0, virtual, d_from[:, u] + to_basket)
            add(Task("unknown", None, u), unknown_bit[i], visit_bit[i], virtual, d_from[:, u] + to_basket)

    full = (1 << num_bits) - 1
    J = np.zeros((full + 1, num_nodes + 1))
    if tasks:
        bits_a = np.array(bits, dtype=np.int64)
        req_a = np.array(requires, dtype=np.int64)
        ends_a = np.array(ends, dtype=np.int64)
        cost_a = np.minimum(np.stack(costs), UNREACHABLE)
        for mask in range(1, full + 1):
            sel = np.flatnonzero(((bits_a & mask) == bits_a) & ((req_a & mask) == 0))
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
        if requires[k] & full:
            continue
        cost = float(costs[k][node] + J[full ^ bits[k], ends[k]])
        if best.first is None or cost < best.cost:
            best = SearchResult(cost, task)
    return best
