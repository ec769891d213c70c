"""Weighted undirected graph of the map (start, areas, baskets) and Dijkstra's shortest paths.

The edge weight is the report's (section 2.0.3): the Euclidean distance between the two nodes in
metres, times 100, rounded to an integer (so, in effect, centimetres). Integer weights make path
costs exact, so equal-cost routes compare equal and ties are broken deterministically by node index.

Dijkstra's algorithm with a binary heap and lazy deletion (E. W. Dijkstra, "A note on two problems
in connexion with graphs", Numerische Mathematik 1, 1959); O((V + E) log V).
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Iterable, Sequence

from legocli.errors import PlanningError


def distance_weight(a_xy: Sequence[float], b_xy: Sequence[float]) -> int:
    """Integer weight of the edge between two points: round(100 * distance).

    Halves round up (as C++ ``std::round`` does for the non-negative distances of the original),
    not to even as Python's :func:`round` would.

    Args:
        a_xy: first point (x, y), metres.
        b_xy: second point (x, y), metres.

    Returns:
        The weight, in hundredths of a metre.

    Raises:
        ValueError: when the distance is not finite (a coordinate is NaN or infinite, or the points
            are so far apart that the distance overflows); the map parser refuses such maps first,
            with the line (coordinates within ``mapfile.COORDINATE_LIMIT_M``).
    """
    distance_m = math.hypot(b_xy[0] - a_xy[0], b_xy[1] - a_xy[1])
    if not math.isfinite(100.0 * distance_m):
        raise ValueError(f"distance between {tuple(a_xy)} and {tuple(b_xy)} is not finite")
    return math.floor(100.0 * distance_m + 0.5)


class Graph:
    """An undirected graph on nodes ``0 .. num_nodes - 1`` with non-negative integer edge weights.

    Args:
        num_nodes: number of nodes.
        weighted_edges: ``(i, j, weight)`` triples; each unordered pair at most once, no self-loops.

    Raises:
        ValueError: for a node index out of range, a self-loop, a repeated pair or a negative or
            non-integer weight (the map parser reports these to the user first, with line numbers).
    """

    def __init__(self, num_nodes: int, weighted_edges: Iterable[tuple[int, int, int]]) -> None:
        if num_nodes < 0:
            raise ValueError(f"num_nodes must be >= 0, got {num_nodes}")
        self._num_nodes = int(num_nodes)
        self._adjacency: list[dict[int, int]] = [{} for _ in range(self._num_nodes)]
        edges: list[tuple[int, int, int]] = []
        for i, j, weight in weighted_edges:
            for node in (i, j):
                if not (isinstance(node, int) and 0 <= node < self._num_nodes):
                    raise ValueError(f"edge ({i}, {j}): node {node!r} is not in 0..{self._num_nodes - 1}")
            if i == j:
                raise ValueError(f"edge ({i}, {j}) is a self-loop")
            if not isinstance(weight, int) or isinstance(weight, bool) or weight < 0:
                raise ValueError(f"edge ({i}, {j}): weight must be a non-negative int, got {weight!r}")
            if j in self._adjacency[i]:
                raise ValueError(f"edge ({i}, {j}) is given twice")
            self._adjacency[i][j] = weight
            self._adjacency[j][i] = weight
            edges.append((i, j, weight))
        self._edges = tuple(edges)

    @classmethod
    def from_positions(cls, nodes_xy: Sequence[Sequence[float]], edges: Iterable[tuple[int, int]]) -> Graph:
        """The graph whose edge weights are :func:`distance_weight` of the node positions.

        Args:
            nodes_xy: position (x, y) of each node, metres.
            edges: ``(i, j)`` node pairs.
        """
        nodes = [tuple(p) for p in nodes_xy]
        triples = []
        for i, j in edges:
            if not (0 <= i < len(nodes) and 0 <= j < len(nodes)):
                raise ValueError(f"edge ({i}, {j}): node index is not in 0..{len(nodes) - 1}")
            triples.append((i, j, distance_weight(nodes[i], nodes[j])))
        return cls(len(nodes), triples)

    @property
    def num_nodes(self) -> int:
        """Number of nodes."""
        return self._num_nodes

    @property
    def edges(self) -> tuple[tuple[int, int, int], ...]:
        """The ``(i, j, weight)`` triples, in the order given."""
        return self._edges

    def neighbours(self, node: int) -> tuple[tuple[int, int], ...]:
        """``(neighbour, weight)`` pairs of ``node``, sorted by neighbour index."""
        self._check_node(node)
        return tuple(sorted(self._adjacency[node].items()))

    def weight(self, i: int, j: int) -> int:
        """Weight of edge ``i``-``j``.

        Raises:
            PlanningError: when there is no such edge.
        """
        self._check_node(i)
        self._check_node(j)
        try:
            return self._adjacency[i][j]
        except KeyError:
            raise PlanningError(f"no edge between nodes {i} and {j}") from None

    def has_edge(self, i: int, j: int) -> bool:
        """True when nodes ``i`` and ``j`` are joined by an edge."""
        return 0 <= i < self._num_nodes and j in self._adjacency[i]

    def _check_node(self, node: int) -> None:
        if not (isinstance(node, int) and 0 <= node < self._num_nodes):
            raise PlanningError(f"node {node!r} is not in the graph (nodes 0..{self._num_nodes - 1})")


def dijkstra(graph: Graph, source: int) -> tuple[dict[int, int], dict[int, int]]:
    """Shortest path costs from ``source`` to every node it can reach.

    Args:
        graph: the graph.
        source: start node.

    Returns:
        ``(dist, prev)``: ``dist[n]`` is the cost of the cheapest path from ``source`` to ``n``, for
        reachable nodes only (``dist[source] == 0``); ``prev[n]`` is the node before ``n`` on that
        path, for reachable nodes other than ``source``. Among equal-cost paths the one found first
        is kept; nodes are settled in (cost, index) order, so the result is deterministic.

    Raises:
        PlanningError: when ``source`` is not a node of the graph.
    """
    graph._check_node(source)
    dist: dict[int, int] = {source: 0}
    prev: dict[int, int] = {}
    settled: set[int] = set()
    heap: list[tuple[int, int]] = [(0, source)]
    while heap:
        cost, node = heapq.heappop(heap)
        if node in settled:
            continue  # a stale entry: the node was reached more cheaply before
        settled.add(node)
        for neighbour, weight in graph.neighbours(node):
            candidate = cost + weight
            if neighbour not in dist or candidate < dist[neighbour]:
                dist[neighbour] = candidate
                prev[neighbour] = node
                heapq.heappush(heap, (candidate, neighbour))
    return dist, prev


def reachable(graph: Graph, source: int) -> frozenset[int]:
    """The nodes connected to ``source`` (``source`` included), by breadth-first search."""
    graph._check_node(source)
    seen = {source}
    frontier = [source]
    while frontier:
        node = frontier.pop()
        for neighbour, _ in graph.neighbours(node):
            if neighbour not in seen:
                seen.add(neighbour)
                frontier.append(neighbour)
    return frozenset(seen)


def shortest_path(graph: Graph, a: int, b: int) -> list[int]:
    """The cheapest path from node ``a`` to node ``b``.

    Returns:
        The nodes from ``a`` to ``b``, both included (``[a]`` when ``a == b``).

    Raises:
        PlanningError: when ``a`` or ``b`` is not a node, or ``b`` cannot be reached from ``a``.
    """
    graph._check_node(b)
    _, prev = dijkstra(graph, a)
    if b != a and b not in prev:
        raise PlanningError(f"node {b} cannot be reached from node {a}")
    path = [b]
    while path[-1] != a:
        path.append(prev[path[-1]])
    path.reverse()
    return path


def path_weight(graph: Graph, path: Sequence[int]) -> int:
    """Total weight of consecutive edges along ``path``.

    Raises:
        PlanningError: when two consecutive nodes are not joined by an edge.
    """
    return sum(graph.weight(i, j) for i, j in zip(path, path[1:], strict=False))
